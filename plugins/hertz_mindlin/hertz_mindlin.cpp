// Hertz normal force, Mindlin tangential spring with history and Coulomb limit,
// damping from the coefficient of restitution, optional rolling resistance.
// Formulas: docs/model.md ("hertz_mindlin").
#include <firn/contact_models.hpp>
#include <firn/plugin.hpp>

#include <cmath>
#include <vector>

namespace {

using namespace firn;

struct HertzMindlinCoefficients {
  double four_thirds_young, eight_shear;  // 4/3 E*, 8 G*
  double normal_damping;                  // 2 sqrt(5/6) |beta| sqrt(2 E*)
  double tangential_damping;              // 2 sqrt(5/6) |beta| sqrt(8 G*)
  double friction, rolling_friction;
};

struct HertzMindlinKernel : FrictionalKernel<HertzMindlinCoefficients> {
  // Tangential spring (3), rolling spring torque (3): both change sign when a re-sort makes the
  // pair's second particle its first (KernelContactLaw's default reverse_history).
  static constexpr int history_size = 6;
  using Coefficients = HertzMindlinCoefficients;

  template <int W>
  FIRN_KERNEL_INLINE void operator()(const ContactLanes<W>& c, double dt, ResultLanes<W>& out) const {
    using L = LaneOf<W>;
    const LaneRows<Coefficients, W> q(pairs, c.pair);
    const L root = lane_sqrt(c.radius_eff * c.overlap);
    const L kn = q(&Coefficients::four_thirds_young) * root;  // Fn = kn * overlap = 4/3 E* sqrt(R*) d^1.5
    const L st = q(&Coefficients::eight_shear) * root;        // St = 8 G* sqrt(R* d)
    // gamma = 2 sqrt(5/6) |beta| sqrt(S m*), S = 2 E* root or 8 G* root: one shared sqrt.
    const L root_m = lane_sqrt(root * c.mass_eff);
    const L vn = c.velocity.dot(c.normal);
    const L fn = kn * c.overlap - q(&Coefficients::normal_damping) * root_m * vn;
    apply_friction(c, dt, fn, vn, rolling_model, any_rolling,
                   {st, q(&Coefficients::tangential_damping) * root_m, kn, q(&Coefficients::friction),
                    q(&Coefficients::rolling_friction)},
                   out);
  }
};

class HertzMindlin final : public KernelContactLaw<HertzMindlinKernel> {
 public:
  std::string name() const override { return "hertz_mindlin"; }

  std::vector<OptionSpec> option_specs() const override {
    return {rolling_option_spec()};
  }

  void configure(const Options& options) override {
    check_options("contact law hertz_mindlin", options, option_specs());
    kernel_.configure_rolling(options);
  }

  void prepare(const MaterialTable& materials) override {
    kernel_.prepare_pairs(materials, [](const MaterialPair& p) {
      const double beta = restitution_beta(p.restitution);
      const double damping = 2.0 * std::sqrt(5.0 / 6.0) * std::abs(beta);
      return HertzMindlinCoefficients{4.0 / 3.0 * p.young_eff, 8.0 * p.shear_eff,
                                      damping * std::sqrt(2.0 * p.young_eff), damping * std::sqrt(8.0 * p.shear_eff),
                                      p.friction, p.rolling_friction};
    });
    young_eff_.clear();
    for (const MaterialPair& p : materials.pair_table()) young_eff_.push_back(p.young_eff);
  }

  double contact_duration(Index pair, double radius_eff, double mass_eff, double speed) const override {
    const double e = young_eff_.at(static_cast<std::size_t>(pair));
    return 2.868 * std::pow(mass_eff * mass_eff / (radius_eff * e * e * speed), 0.2);
  }

 private:
  std::vector<double> young_eff_;
};

}  // namespace

FIRN_PLUGIN(HertzMindlin, "hertz_mindlin",
            "Hertz normal, Mindlin tangential with history, Coulomb limit, restitution damping, rolling resistance")
