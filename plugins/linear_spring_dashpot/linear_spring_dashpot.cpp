// Linear normal and tangential springs with dashpots: cheaper and softer than
// Hertz-Mindlin, the speed end of the trade. Formulas: docs/model.md.
#include <firn/contact_models.hpp>
#include <firn/plugin.hpp>

#include <cmath>
#include <vector>

namespace {

using namespace firn;

struct LinearCoefficients {
  double stiffness_per_radius;  // kn = this * R*
  double damping;               // -2 beta (times sqrt(k m*))
  double friction, rolling_friction;
};

struct LinearKernel : FrictionalKernel<LinearCoefficients> {
  static constexpr int history_size = 6;  // as hertz_mindlin's: springs that change sign with the pair
  using Coefficients = LinearCoefficients;
  double tangential_ratio = 2.0 / 7.0;

  template <int W>
  FIRN_KERNEL_INLINE void operator()(const ContactLanes<W>& c, double dt, ResultLanes<W>& out) const {
    using L = LaneOf<W>;
    const LaneRows<Coefficients, W> q(pairs, c.pair);
    const L kn = q(&Coefficients::stiffness_per_radius) * c.radius_eff;
    const L kt = tangential_ratio * kn;
    const L damping = q(&Coefficients::damping);
    const L vn = c.velocity.dot(c.normal);
    const L fn = kn * c.overlap - damping * lane_sqrt(kn * c.mass_eff) * vn;
    apply_friction(c, dt, fn, vn, rolling_model, any_rolling,
                   {kt, damping * lane_sqrt(kt * c.mass_eff), kn, q(&Coefficients::friction),
                    q(&Coefficients::rolling_friction)},
                   out);
  }
};

class LinearSpringDashpot final : public KernelContactLaw<LinearKernel> {
 public:
  std::string name() const override { return "linear_spring_dashpot"; }

  std::vector<OptionSpec> option_specs() const override {
    return {{"reference_overlap", "number", "-", "0.01",
             "kn = 2 E* sqrt(R* d_ref) with d_ref = this x R*: Hertz's stiffness at that relative overlap"},
            {"tangential_ratio", "number", "-", "0.2857", "kt / kn (2/7 by default)"},
            rolling_option_spec()};
  }

  void configure(const Options& options) override {
    check_options("contact law linear_spring_dashpot", options, option_specs());
    reference_overlap_ = option_number(options, "reference_overlap", 0.01);
    kernel_.tangential_ratio = option_number(options, "tangential_ratio", 2.0 / 7.0);
    kernel_.configure_rolling(options);
    if (!(reference_overlap_ > 0.0 && reference_overlap_ < 1.0))
      throw Error("contact law linear_spring_dashpot: reference_overlap must be in (0, 1)");
    if (!(kernel_.tangential_ratio >= 0.0)) throw Error("contact law linear_spring_dashpot: tangential_ratio must be >= 0");
  }

  void prepare(const MaterialTable& materials) override {
    // For a linear spring the textbook beta gives exactly the asked restitution.
    kernel_.prepare_pairs(materials, [&](const MaterialPair& p) {
      return LinearCoefficients{2.0 * p.young_eff * std::sqrt(reference_overlap_),
                                -2.0 * restitution_beta(p.restitution), p.friction, p.rolling_friction};
    });
  }

  double contact_duration(Index pair, double radius_eff, double mass_eff, double) const override {
    const auto& q = kernel_.pairs.at(static_cast<std::size_t>(pair));
    const double kn = q.stiffness_per_radius * radius_eff;
    const double damping = q.damping * std::sqrt(kn * mass_eff);
    const double omega2 = kn / mass_eff - std::pow(damping / (2.0 * mass_eff), 2);
    return omega2 > 0 ? pi / std::sqrt(omega2) : pi * std::sqrt(mass_eff / kn);
  }

 private:
  double reference_overlap_ = 0.01;
};

}  // namespace

FIRN_PLUGIN(LinearSpringDashpot, "linear_spring_dashpot",
            "linear normal and tangential spring-dashpots with Coulomb limit and rolling resistance: the fast, soft law")
