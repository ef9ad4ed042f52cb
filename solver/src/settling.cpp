// The settled packing: a loose random gas of frictionless soft spheres sinks under its
// weight into its container, and FIRE (Bitzek et al. 2006, with the FIRE 2.0 step-back of
// Guenole et al. 2020) minimises weight plus overlap energy while the weight is lowered in
// stages, so that the pile ends jammed at nearly zero overlap: a random close packing
// (solid fraction about 0.62-0.64 in the bulk), as the paper's poured and settled spheres.
// Lengths are in diameters inside this file. Sequential and seeded: bit-identical centres
// for a seed on a given build.
#include "settling.hpp"

#include "seeded_random.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace firn::detail {

namespace {

/// The minimised spheres' diameter (in diameters): a thin shell keeps the real ones apart.
constexpr double shell = 1.0 + shell_gap;
constexpr double half = 0.5 * shell;
/// The Verlet list's skin: rebuilt when a sphere has moved half of it.
constexpr double skin = 0.3;

class Settling {
 public:
  Settling(const PackingRegion& region, double diameter, std::uint64_t seed, const PeriodicBox& periodic,
           const SizeDistribution* sizes)
      : region_(region), d_(sizes ? sizes->largest() : diameter), sized_(sizes != nullptr) {
    cylinder_ = region.kind == PackingRegion::Kind::cylinder;
    origin_ = cylinder_ ? region.base : region.min;
    height_ = (region.top() - region.bottom()) / d_;
    if (cylinder_) {
      radius_ = region.radius / d_;
      area_ = pi * radius_ * radius_;
    } else {
      size_ = (region.max - region.min) / d_;
      area_ = size_.x() * size_.y();
      // The periodic axes in diameters, from the box's corner.
      for (int a = 0; a < 2; ++a)
        if (periodic.periodic(a)) box_.length[a] = size_[a];
    }
    const double area = area_;
    // Spheres enough for a random close packing to stand a few diameters above the top,
    // so that the cut at the top leaves the region full (sized: the mean volume by number).
    const double sphere_volume = sized_ ? sizes->mean_volume() / (d_ * d_ * d_) : pi / 6.0;
    fill_ = height_ + 4.0;
    const auto n = static_cast<std::size_t>(std::ceil(0.66 * area * fill_ / sphere_volume));
    // A gas at solid fraction 0.45: overlapping, which the first stage pushes apart.
    const double gas_height = std::max(fill_, static_cast<double>(n) * sphere_volume / (0.45 * area));
    Random random(seed);
    x_.resize(n);
    // The radii in diameters of the largest sphere (all 0.5 for one size); sized, each drawn
    // before its place.
    a_.assign(n, 0.5);
    for (std::size_t i = 0; i < n; ++i) {
      Vec3& p = x_[i];
      if (sized_) a_[i] = 0.5 * sizes->draw([&] { return random.uniform(); }) / d_;
      const double h = shell_radius(i);
      if (cylinder_) {
        const double r = std::max(0.0, radius_ - h) * std::sqrt(random.uniform());
        const double phi = 2.0 * pi * random.uniform();
        p = Vec3(r * std::cos(phi), r * std::sin(phi), 0.0);
      } else {
        for (int a = 0; a < 2; ++a)
          p[a] = box_.periodic(a) ? size_[a] * random.uniform() : h + std::max(0.0, size_[a] - 2.0 * h) * random.uniform();
      }
      p.z() = h + std::max(0.0, gas_height - 2.0 * h) * random.uniform();
    }
    a_min_ = *std::min_element(a_.begin(), a_.end());
    a_max_ = *std::max_element(a_.begin(), a_.end());
    v_.assign(n, Vec3::Zero());
    f_.assign(n, Vec3::Zero());
  }

  Settled run() {
    // Forces in units of the overlap stiffness times a diameter. The weight sinks the gas
    // into a compressed pile; then a lid resting on it presses with a uniform pressure
    // (gravity off), lowered in stages so that the pile expands to a jammed packing whose
    // contacts the last pressure presses by about a tenth of the shell (force chains carry
    // a few times the mean contact force, about the pressure times a diameter squared).
    // Under gravity alone the lowest contacts would carry the whole column.
    if (!sized_) {
      minimise(1e-2, 0.0, 5e-3, 10000);
      lid_ = -std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < x_.size(); ++i) lid_ = std::max(lid_, x_[i].z() + shell_radius(i));
    } else {
      // Several sizes: sinking under a weight sorts them (the small ones trickle down through the
      // large ones' voids). Instead the gas is squeezed as a whole: every height and a fixed lid
      // over it are scaled down by 3 % and the overlaps relaxed, until they no longer relax (jammed).
      lid_ = -std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < x_.size(); ++i) lid_ = std::max(lid_, x_[i].z() + shell_radius(i));
      lid_wall_ = true;
      for (int squeeze = 0; squeeze < 200 && lid_ > height_ + 2.0; ++squeeze) {
        for (Vec3& p : x_) p.z() *= 0.97;
        lid_ *= 0.97;
        if (minimise(0.0, 0.0, 1e-4, 3000) > 1e-3) break;
      }
      lid_wall_ = false;
    }
    for (double pressure : {1e-2, 1e-3}) minimise(0.0, pressure, 0.1 * pressure, 10000);
    // The last pressure: a twentieth of the shell. Where force chains still press the shell
    // through (large piles), the pressure is quartered again, at most thrice.
    double pressure = 0.05 * shell_gap;
    minimise(0.0, pressure, 0.1 * pressure, 20000);
    for (int again = 0; again < 3 && closest_distance() < 1.0 - 1e-9; ++again) {
      pressure *= 0.25;
      minimise(0.0, pressure, 0.1 * pressure, 20000);
    }
    check_overlaps();
    if (lid_ < height_ + 1.0)  // the spheres' count is meant to fill well past the top
      throw std::logic_error("settled pile " + std::to_string(lid_) + " diameters high, under the region's top");
    std::vector<std::pair<Vec3, double>> inside;  // centre, radius (m)
    for (std::size_t i = 0; i < x_.size(); ++i) {
      Vec3 p = x_[i];
      const double radius = a_[i] * d_;
      if (box_.any()) {
        // Across a periodic axis every centre in the period is kept; the other axes cut as usual.
        p = box_.wrap(p);
        Vec3 c = origin_ + d_ * p;
        Vec3 probe = c;
        for (int a = 0; a < 2; ++a)
          if (box_.periodic(a)) probe[a] = region_.min[a] + 0.5 * (region_.max[a] - region_.min[a]);
        if (region_.contains_sphere(probe, radius, 1e-9 * d_)) inside.emplace_back(c, radius);
        continue;
      }
      const Vec3 c = origin_ + d_ * p;
      if (region_.contains_sphere(c, radius, 1e-9 * d_)) inside.emplace_back(c, radius);
    }
    std::stable_sort(inside.begin(), inside.end(), [](const auto& a, const auto& b) { return a.first.z() < b.first.z(); });
    Settled settled;
    for (const auto& [c, radius] : inside) {
      settled.centres.push_back(c);
      settled.radii.push_back(radius);
    }
    return settled;
  }

 private:
  /// Sphere i's radius as minimised (with its shell), in diameters of the largest sphere.
  double shell_radius(std::size_t i) const { return sized_ ? shell * a_[i] : half; }

  void rebuild() {
    if (box_.any())
      for (Vec3& p : x_) p = box_.wrap(p);
    // Sized: each pair within its own reach, the skin the smallest diameter's share.
    pairs_ = sized_ ? pairs_reaching(x_, a_, shell, skin_sized(), box_) : pairs_within(x_, shell + skin, box_);
    reference_ = x_;
  }

  /// A sized packing's skin: the same share of the smallest diameter (a small sphere's list stays short).
  double skin_sized() const { return skin * 2.0 * a_min_; }

  bool needs_rebuild() const {
    const double s = sized_ ? skin_sized() : skin;
    const double limit2 = 0.25 * s * s;
    for (std::size_t i = 0; i < x_.size(); ++i)
      if ((x_[i] - reference_[i]).squaredNorm() > limit2) return true;
    return false;
  }

  /// Forces (stiffness 1 per overlap), the weight and the lid's push; returns the
  /// largest net force on a sphere or on the lid (per sphere of a layer under it).
  double forces(double weight, double pressure) {
    // The same weight on every sphere, of any size: with unit masses they then sink at one
    // acceleration, as under gravity (a weight growing with the volume would sink the large ones
    // through the small ones to the bottom).
    for (Vec3& f : f_) f = Vec3(0, 0, -weight);
    lid_force_ = -pressure * area_;
    for (const auto& [i, j] : pairs_) {
      const Vec3 d = box_.nearest_image(x_[i] - x_[j]);
      const double r2 = d.squaredNorm();
      const double contact = sized_ ? shell * (a_[static_cast<std::size_t>(i)] + a_[static_cast<std::size_t>(j)]) : shell;
      if (r2 >= contact * contact) continue;
      const double r = std::sqrt(r2);
      // Coincident centres (the gas allows them): push apart vertically.
      const Vec3 n = r > 1e-12 ? Vec3(d / r) : Vec3(0, 0, 1);
      const Vec3 push = (contact - r) * n;
      f_[i] += push;
      f_[j] -= push;
    }
    double largest2 = 0;
    for (std::size_t i = 0; i < x_.size(); ++i) {
      const Vec3& p = x_[i];
      Vec3& f = f_[i];
      const double half = shell_radius(i);
      f.z() += std::max(0.0, half - p.z());  // the floor
      if (pressure > 0 || lid_wall_) {
        const double under_lid = std::max(0.0, p.z() + half - lid_);
        f.z() -= under_lid;
        lid_force_ += under_lid;
      }
      if (cylinder_) {
        const double rho = std::hypot(p.x(), p.y());
        const double over = rho - (radius_ - half);
        if (over > 0 && rho > 0) {
          f.x() -= over * p.x() / rho;
          f.y() -= over * p.y() / rho;
        }
      } else {
        for (int a = 0; a < 2; ++a) {
          if (box_.periodic(a)) continue;  // no walls across a periodic axis
          f[a] += std::max(0.0, half - p[a]);
          f[a] -= std::max(0.0, p[a] - (size_[a] - half));
        }
      }
      largest2 = std::max(largest2, f.squaredNorm());
    }
    return std::max(std::sqrt(largest2), pressure > 0 ? std::abs(lid_force_) / area_ : 0.0);
  }

  /// FIRE with unit masses (the lid's: a sphere per unit of area under it) until the
  /// largest net force is below `tolerance`.
  /// Returns the largest net force at the end.
  double minimise(double weight, double pressure, double tolerance, std::size_t max_iterations) {
    // Below 2 / sqrt(2 z) for z = 6 unit springs on a unit mass; a large sphere among small ones
    // has more (about 6 ((R + r) / 2r)^2), so a sized packing's step is smaller by the root.
    const double dt_max = sized_ ? 0.5 * std::min(1.0, 2.0 * a_min_ / (a_max_ + a_min_)) : 0.5;
    double dt = 0.05, alpha = 0.1;
    int uphill_free = 0;
    std::fill(v_.begin(), v_.end(), Vec3::Zero());
    double lid_velocity = 0.0;
    const bool lid = pressure > 0;
    const double lid_mass = area_;
    if (reference_.empty()) rebuild();
    double largest = 0.0;
    for (std::size_t it = 0; it < max_iterations; ++it, ++iterations_) {
      if (needs_rebuild()) rebuild();
      largest = forces(weight, pressure);
      if (largest < tolerance) return largest;
      const double lid_acceleration = lid ? lid_force_ / lid_mass : 0.0;
      double power = lid_force_ * lid_velocity * (lid ? 1.0 : 0.0), v2 = 0, f2 = 0;
      for (std::size_t i = 0; i < x_.size(); ++i) power += f_[i].dot(v_[i]);
      if (power > 0) {
        if (++uphill_free > 5) {
          dt = std::min(1.1 * dt, dt_max);
          alpha *= 0.99;
        }
      } else {
        uphill_free = 0;
        for (std::size_t i = 0; i < x_.size(); ++i) x_[i] -= 0.5 * dt * v_[i];
        std::fill(v_.begin(), v_.end(), Vec3::Zero());
        lid_ -= 0.5 * dt * lid_velocity;
        lid_velocity = 0.0;
        dt *= 0.5;
        alpha = 0.1;
      }
      for (std::size_t i = 0; i < x_.size(); ++i) {
        v_[i] += dt * f_[i];
        v2 += v_[i].squaredNorm();
        f2 += f_[i].squaredNorm();
      }
      if (lid) {
        lid_velocity += dt * lid_acceleration;
        v2 += lid_velocity * lid_velocity;
        f2 += lid_acceleration * lid_acceleration;
      }
      const double mix = f2 > 0 ? alpha * std::sqrt(v2 / f2) : 0.0;
      for (std::size_t i = 0; i < x_.size(); ++i) {
        v_[i] = (1.0 - alpha) * v_[i] + mix * f_[i];
        x_[i] += dt * v_[i];
      }
      if (lid) {
        lid_velocity = (1.0 - alpha) * lid_velocity + mix * lid_acceleration;
        lid_ += dt * lid_velocity;
      }
    }
    return largest;
  }

  /// The real spheres (one diameter) must not overlap: the shell absorbs the last stage's
  /// overlaps unless the minimisation stopped far from balance.
  /// The closest centres' distance (diameters), or 1 when none are closer than one.
  /// Sized: the least of a pair's centre distance over its radii's sum.
  double closest_distance() const {
    double closest2 = 1.0;
    std::vector<Vec3> x = x_;
    for (Vec3& p : x) p = box_.wrap(p);
    for (const auto& [i, j] : pairs_within(x, 1.0, box_)) {
      const double d2 = box_.nearest_image(x[i] - x[j]).squaredNorm();
      if (!sized_) {
        closest2 = std::min(closest2, d2);
        continue;
      }
      const double sum = a_[static_cast<std::size_t>(i)] + a_[static_cast<std::size_t>(j)];
      closest2 = std::min(closest2, d2 / (sum * sum));
    }
    return std::sqrt(closest2);
  }



  void check_overlaps() const {
    const double closest = closest_distance();
    if (closest < 1.0 - 1e-9)
      throw Error("settling the packing did not converge in " + std::to_string(iterations_) +
                  " iterations: spheres overlap by " + std::to_string(1.0 - closest) +
                  " diameters; " + (sized_ ? "try another seed" : "use method = \"deposition\" or another seed"));
  }

  const PackingRegion& region_;
  double d_;  ///< the unit of length: the diameter (sized: the largest)
  bool sized_ = false;
  std::vector<double> a_;  ///< radii in diameters (0.5 for one size)
  double a_min_ = 0.5, a_max_ = 0.5;
  bool cylinder_ = false;
  Vec3 origin_ = Vec3::Zero(), size_ = Vec3::Zero();
  double radius_ = 0.0, height_ = 0.0, fill_ = 0.0, area_ = 0.0;
  double lid_ = 0.0, lid_force_ = 0.0;
  bool lid_wall_ = false;  ///< the lid holds still (a wall) while no pressure moves it  ///< the lid's height (its plane) and the net force on it
  PeriodicBox box_;  ///< the periodic axes, in diameters from the corner (none: walls on every side)
  std::vector<Vec3> x_, v_, f_, reference_;
  std::vector<std::pair<Index, Index>> pairs_;
  std::size_t iterations_ = 0;
};

}  // namespace

std::vector<Vec3> settle_in(const PackingRegion& region, double diameter, std::uint64_t seed,
                            const PeriodicBox& periodic) {
  return Settling(region, diameter, seed, periodic, nullptr).run().centres;
}

Settled settle_sized_in(const PackingRegion& region, const SizeDistribution& sizes, std::uint64_t seed,
                        const PeriodicBox& periodic) {
  return Settling(region, 0.0, seed, periodic, &sizes).run();
}

}  // namespace firn::detail
