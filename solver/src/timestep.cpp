#include <firn/timestep.hpp>

#include <cmath>

namespace firn {

double rayleigh_time_step(const Material& m, double radius) {
  const double shear = m.young / (2.0 * (1.0 + m.poisson));
  return pi * radius * std::sqrt(m.density / shear) / (0.1631 * m.poisson + 0.8766);
}

double contact_stability_limit(double duration) { return 2.0 * duration / pi; }

}  // namespace firn
