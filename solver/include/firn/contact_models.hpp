#pragma once
// Pieces shared by the contact laws: the tangential spring with Coulomb limit,
// rolling resistance models and the restitution-to-damping mapping.
// Formulas and sources: docs/model.md.
#include <firn/contact.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace firn {

/// beta for a coefficient of restitution e: ln e / sqrt(ln^2 e + pi^2). Exact for a
/// linear spring-dashpot with damping 2|beta|sqrt(k m*), and (checked numerically,
/// docs/model.md) for Hertz with damping 2 sqrt(5/6)|beta| sqrt(Sn m*).
inline double restitution_beta(double e) {
  if (e >= 1.0) return 0.0;
  const double l = std::log(e);
  return l / std::sqrt(l * l + pi * pi);
}

/// Removes the component of a history vector (one per lane) along the (new) normal and
/// restores its length, so a spring stays in the tangent plane as the contact or bond turns.
/// Contacts turn little per step: when the normal part is below 1e-5 of the length the length
/// change (< 5e-11 relative) is not worth a square root and a division. Turned by more than 84
/// degrees in one step, nothing tangential is left.
template <int W>
FIRN_KERNEL_INLINE void turn_into_plane(Vec3Of<W>& s, const Vec3Of<W>& n) {
  using L = LaneOf<W>;
  const L len2 = s.squared_norm();
  const L sn = s.dot(n);
  s -= sn * n;
  const LaneMaskOf<W> turned = sn * sn > 1e-10 * len2;
  if (none_set(turned)) return;  // the usual case: no square root, no division
  const L flat2 = s.squared_norm();
  const L keep = flat2 <= 0.01 * len2 ? lane_splat<W>(0.0) : lane_sqrt(len2 / flat2);
  s *= turned ? keep : lane_splat<W>(1.0);
}

/// Tangential spring with history (LIGGGHTS "tangential history"): the spring s (the last
/// step's in, this step's out) is turned into the current tangent plane keeping its length,
/// grows by vt dt, and is cut back to the Coulomb limit mu |Fn| when it slides.
/// Returns the tangential force on i.
template <int W>
FIRN_KERNEL_INLINE Vec3Of<W> tangential_spring(Vec3Of<W>& s, const Vec3Of<W>& n, const Vec3Of<W>& vt, double dt,
                                               LaneOf<W> kt, LaneOf<W> gamma_t, LaneOf<W> mu, LaneOf<W> fn) {
  using L = LaneOf<W>;
  turn_into_plane(s, n);
  s += dt * vt;
  const L limit = mu * lane_abs(fn);
  const L elastic2 = kt * kt * s.squared_norm();
  // Sliding: the spring keeps just the Coulomb force; no damping while it slides.
  const LaneMaskOf<W> sliding = elastic2 > limit * limit;
  if (!none_set(sliding)) s *= sliding ? limit / lane_sqrt(elastic2) : lane_splat<W>(1.0);  // most stick
  const Vec3Of<W> elastic = -kt * s;
  return select(sliding, elastic, elastic - gamma_t * vt);
}

enum class RollingModel { none, epsd, epsd2, cdt };

RollingModel rolling_model_from(const std::string& name);  ///< throws firn::Error on an unknown name
std::string rolling_model_names();

/// Rolling resistance torque on i. The spring models keep the rolling spring torque m (the
/// last step's in, this step's out; cdt leaves it alone). w: relative angular velocity wi - wj.
/// epsd:  kr = 2.25 kn mu_r^2 R*^2 (Ai et al. 2011; LIGGGHTS epsd, here without its rolling dashpot)
/// epsd2: kr = kt R*^2 (Iwashita & Oda 1998; LIGGGHTS epsd2: the stiffness from the tangential one)
/// (As LIGGGHTS 3.8 computes them, checked case by case by scripts/code_to_code.sh.)
/// Both limited to mu_r R* |Fn|. cdt: constant torque mu_r R* |Fn| against the rolling direction.
template <int W>
FIRN_KERNEL_INLINE Vec3Of<W> rolling_torque(RollingModel model, Vec3Of<W>& m, const Vec3Of<W>& n,
                                            const Vec3Of<W>& w, double dt, LaneOf<W> kt,
                                            LaneOf<W> kn, LaneOf<W> mu_r, LaneOf<W> reff, LaneOf<W> fn) {
  using L = LaneOf<W>;
  const Vec3Of<W> wr = w - w.dot(n) * n;
  const L limit = mu_r * reff * lane_abs(fn);
  if (model == RollingModel::cdt) {
    const L speed = lane_sqrt(wr.squared_norm());
    return (speed > 0.0 ? -limit / speed : lane_splat<W>(0.0)) * wr;
  }
  turn_into_plane(m, n);
  const L kr = model == RollingModel::epsd2 ? kt * reff * reff : 2.25 * kn * mu_r * mu_r * reff * reff;
  m -= (kr * dt) * wr;
  const L mag2 = m.squared_norm();
  const LaneMaskOf<W> rolls = mag2 > limit * limit;
  if (!none_set(rolls)) m *= rolls ? limit / lane_sqrt(mag2) : lane_splat<W>(1.0);
  return m;
}

/// What both laws do once the normal force fn is known: the tangential spring with its
/// Coulomb limit, then rolling resistance where the model and the pair have it.
/// The history holds 6 doubles: the tangential spring (3) and the rolling spring torque (3).
template <int W>
struct FrictionCoefficients {
  LaneOf<W> kt, gamma_t;  ///< tangential stiffness N/m and damping N s/m
  LaneOf<W> kn;           ///< normal spring stiffness, N/m (epsd's rolling stiffness)
  LaneOf<W> mu, mu_r;     ///< Coulomb and rolling friction
};

template <int W>
FIRN_KERNEL_INLINE void apply_friction(const ContactLanes<W>& c, double dt, LaneOf<W> fn, LaneOf<W> vn,
                                       RollingModel model, bool rolling, const FrictionCoefficients<W>& k,
                                       ResultLanes<W>& out) {
  const Vec3Of<W> vt = c.velocity - vn * c.normal;
  const bool rolls = model != RollingModel::none && rolling;
  const bool rolling_spring = rolls && model != RollingModel::cdt;  // all 6 doubles of history in use
  Vec3Of<W> spring, moment;
  if (rolling_spring)
    load_history_pair(c.history, spring, moment);
  else
    spring = load_history<W>(c.history, 0);
  out.force = fn * c.normal + tangential_spring(spring, c.normal, vt, dt, k.kt, k.gamma_t, k.mu, fn);
  if (rolls) {
    const Vec3Of<W> torque =
        rolling_torque(model, moment, c.normal, c.angular_velocity, dt, k.kt, k.kn, k.mu_r, c.radius_eff, fn);
    out.rolling_torque = select(k.mu_r > 0.0, torque, Vec3Of<W>{});
  }
  if (rolling_spring)
    store_history_pair(c.history, spring, moment);
  else
    store_history(c.history, 0, spring);
}

/// The `rolling` option every law with rolling resistance takes.
inline OptionSpec rolling_option_spec() {
  return {"rolling", "string", "-", "none", "rolling resistance model: " + rolling_model_names() + " (docs/model.md)"};
}

/// What the kernels of frictional laws share (hertz_mindlin, linear_spring_dashpot): a table of
/// per-material-pair coefficients, the rolling model, and whether any pair rolls at all (else the
/// block loops skip the angular velocities). A kernel derives from it with its own Coefficients.
template <class Coefficients>
struct FrictionalKernel {
  std::vector<Coefficients> pairs;  ///< per material pair (MaterialTable::pair_table's order)
  Index materials = 0;
  RollingModel rolling_model = RollingModel::none;
  bool any_rolling = false;

  Index material_count() const { return materials; }
  bool rolling() const { return any_rolling; }
  /// Reads the `rolling` option (rolling_option_spec).
  void configure_rolling(const Options& options) {
    rolling_model = rolling_model_from(option_string(options, "rolling", "none"));
  }
  /// Fills `pairs` with coefficients_of(pair) for every material pair.
  template <class Make>
  void prepare_pairs(const MaterialTable& table, Make coefficients_of) {
    materials = static_cast<Index>(table.size());
    pairs.clear();
    any_rolling = false;
    for (const MaterialPair& p : table.pair_table()) {
      pairs.push_back(coefficients_of(p));
      any_rolling |= rolling_model != RollingModel::none && p.rolling_friction > 0.0;
    }
  }
};

}  // namespace firn
