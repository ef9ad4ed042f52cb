#pragma once
// Critical time step estimates.
#include <firn/material.hpp>

#include <string>

namespace firn {

/// Rayleigh time step of a sphere: pi R sqrt(rho/G) / (0.1631 nu + 0.8766), G = E / (2(1+nu)).
double rayleigh_time_step(const Material& m, double radius);

/// Explicit-integration stability limit of a contact that lasts `duration` when it
/// behaves like a linear spring: dt < 2/omega = 2 duration / pi.
double contact_stability_limit(double duration);

struct TimeStepReport {
  double chosen = 0.0;
  double rayleigh = 0.0;        ///< smallest over materials in use and the smallest radius
  double contact = 0.0;         ///< stability limit of the stiffest contact at `speed`
  double bond = 0.0;            ///< stability limit of the stiffest bonded particle (translation and rotation)
  double speed = 0.0;           ///< impact speed the contact limit assumes, m/s
  double critical = 0.0;        ///< min of the limits above
  std::string limited_by;       ///< "rayleigh", "contact" or "bond"
  double fraction() const { return critical > 0 ? chosen / critical : 0.0; }
};

}  // namespace firn
