#pragma once
// Pieces shared by the contact laws: the tangential spring with Coulomb limit,
// rolling resistance models and the restitution-to-damping mapping.
// Formulas and sources: docs/model.md.
#include <firn/contact.hpp>

#include <cmath>
#include <string>

namespace firn {

/// beta for a coefficient of restitution e: ln e / sqrt(ln^2 e + pi^2). Exact for a
/// linear spring-dashpot with damping 2|beta|sqrt(k m*), and (checked numerically,
/// docs/model.md) for Hertz with damping 2 sqrt(5/6)|beta| sqrt(Sn m*).
inline double restitution_beta(double e) {
  if (e >= 1.0) return 0.0;
  const double l = std::log(e);
  return l / std::sqrt(l * l + pi * pi);
}


/// Removes the component of a history vector along the (new) normal and restores
/// its length, so a spring stays in the tangent plane as the contact turns.
/// Contacts turn little per step: when the normal part is below 1e-5 of the length
/// the length change (< 5e-11 relative) is not worth a square root and a division.
FIRN_KERNEL_INLINE void turn_into_plane(Vec3& s, const Vec3& n) {
  const double len2 = s.squaredNorm();
  const double sn = s.dot(n);
  s -= sn * n;
  if (sn * sn <= 1e-10 * len2) return;
  const double flat2 = s.squaredNorm();
  if (flat2 <= 0.01 * len2) {  // turned by more than 84 degrees in one step: nothing tangential is left
    s.setZero();
    return;
  }
  s *= std::sqrt(len2 / flat2);
}

/// Tangential spring with history (LIGGGHTS "tangential history"): the spring
/// `s` (3 doubles) is turned into the current tangent plane keeping its length,
/// grows by vt dt, and is cut back to the Coulomb limit mu |Fn| when it slides.
/// Returns the tangential force on i.
FIRN_KERNEL_INLINE Vec3 tangential_spring(double* s_hist, const Vec3& n, const Vec3& vt, double dt, double kt, double gamma_t,
                              double mu, double fn) {
  Vec3 s(s_hist[0], s_hist[1], s_hist[2]);
  turn_into_plane(s, n);
  s += vt * dt;
  Vec3 ft = -kt * s;
  const double limit = mu * std::abs(fn);
  const double elastic2 = kt * kt * s.squaredNorm();
  if (elastic2 > limit * limit) {
    // Sliding: the spring keeps just the Coulomb force; no damping while it slides.
    s *= limit / std::sqrt(elastic2);
    ft = -kt * s;
  } else {
    ft -= gamma_t * vt;
  }
  s_hist[0] = s.x();
  s_hist[1] = s.y();
  s_hist[2] = s.z();
  return ft;
}

enum class RollingModel { none, epsd, epsd2, cdt };

RollingModel rolling_model_from(const std::string& name);  ///< throws firn::Error on an unknown name
std::string rolling_model_names();

/// Rolling resistance torque on i. `m_hist` (3 doubles) holds the rolling spring
/// torque for the spring models. w: relative angular velocity wi - wj.
/// epsd:  kr = kt R*^2 (Iwashita & Oda 1998; stiffness from the tangential stiffness)
/// epsd2: kr = 2.25 kn mu_r^2 R*^2 (Wensrich & Katterfeld 2012, LIGGGHTS epsd2)
/// Both limited to mu_r R* |Fn|. cdt: constant torque mu_r R* |Fn| against the rolling direction.
FIRN_KERNEL_INLINE Vec3 rolling_torque(RollingModel model, double* m_hist, const Vec3& n, const Vec3& w, double dt, double kt,
                           double kn, double mu_r, double reff, double fn) {
  const Vec3 wr = w - w.dot(n) * n;
  const double limit = mu_r * reff * std::abs(fn);
  if (model == RollingModel::cdt) {
    const double speed = wr.norm();
    return speed > 0.0 ? Vec3(-limit / speed * wr) : Vec3::Zero();
  }
  Vec3 m(m_hist[0], m_hist[1], m_hist[2]);
  turn_into_plane(m, n);
  const double kr = model == RollingModel::epsd ? kt * reff * reff : 2.25 * kn * mu_r * mu_r * reff * reff;
  m -= kr * dt * wr;
  const double mag2 = m.squaredNorm();
  if (mag2 > limit * limit) m *= limit / std::sqrt(mag2);
  m_hist[0] = m.x();
  m_hist[1] = m.y();
  m_hist[2] = m.z();
  return m;
}

/// What both laws do once the normal force fn is known: the tangential spring with its
/// Coulomb limit, then rolling resistance where the model and the pair have it.
/// `h` holds 6 doubles: the tangential spring (3) and the rolling spring torque (3).
struct FrictionCoefficients {
  double kt, gamma_t;  ///< tangential stiffness N/m and damping N s/m
  double kn;           ///< normal spring stiffness, N/m (epsd2's rolling stiffness)
  double mu, mu_r;     ///< Coulomb and rolling friction
};

FIRN_KERNEL_INLINE void apply_friction(const ContactPoint& c, double dt, double* h, double fn, double vn,
                                       RollingModel model, const FrictionCoefficients& k, ContactResult& out) {
  const Vec3 vt = c.velocity - vn * c.normal;
  out.force = fn * c.normal + tangential_spring(h, c.normal, vt, dt, k.kt, k.gamma_t, k.mu, fn);
  if (model != RollingModel::none && k.mu_r > 0.0)
    out.rolling_torque =
        rolling_torque(model, h + 3, c.normal, c.angular_velocity, dt, k.kt, k.kn, k.mu_r, c.radius_eff, fn);
}

/// The `rolling` option every law with rolling resistance takes.
inline OptionSpec rolling_option_spec() {
  return {"rolling", "string", "-", "none", "rolling resistance model: " + rolling_model_names() + " (docs/model.md)"};
}

}  // namespace firn
