#pragma once
// The simulation's domain (SimulationConfig::domain): a box whose six faces are each open (particles
// may leave: the default, and an unbounded domain when all are), remove (a particle whose centre
// leaves through it is deleted, as LIGGGHTS deletes lost atoms) or periodic (both faces of an
// axis: what leaves through one comes back through the other). And the periodic images that the
// neighbour search and the pair and bond loops use.
#include <firn/lanes.hpp>
#include <firn/types.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <string>

namespace firn {

/// The periods of a domain's periodic axes. A separation is taken to the nearest image on each
/// periodic axis; the domain is at least three interaction ranges across each (prepare() checks
/// it), so that image is the only one within reach.
struct PeriodicBox {
  Vec3 origin = Vec3::Zero();       ///< the domain's lower corner
  double length[3] = {0.0, 0.0, 0.0};  ///< the period of each axis; 0: not periodic

  bool any() const { return length[0] > 0.0 || length[1] > 0.0 || length[2] > 0.0; }
  bool periodic(int axis) const { return length[axis] > 0.0; }

  /// The separation d less the nearest whole number of periods on each periodic axis.
  Vec3 nearest_image(Vec3 d) const {
    for (int a = 0; a < 3; ++a)
      if (length[a] > 0.0) d[a] -= length[a] * std::nearbyint(d[a] / length[a]);
    return d;
  }
  /// The same, for W separations at once (the block loops).
  template <int W>
  FIRN_LANE_INLINE void nearest_image(Vec3Of<W>& d) const {
    wrap_lanes<W>(d.x, length[0]);
    wrap_lanes<W>(d.y, length[1]);
    wrap_lanes<W>(d.z, length[2]);
  }
  /// x moved by whole periods into [origin, origin + length) on each periodic axis.
  Vec3 wrap(Vec3 x) const {
    for (int a = 0; a < 3; ++a) {
      if (!(length[a] > 0.0)) continue;
      const double k = std::floor((x[a] - origin[a]) / length[a]);
      if (k != 0.0 && std::isfinite(k)) x[a] -= k * length[a];
      if (x[a] >= origin[a] + length[a]) x[a] = origin[a];  // rounding put it on the upper face
    }
    return x;
  }

 private:
  template <int W>
  static FIRN_LANE_INLINE void wrap_lanes(LaneOf<W>& v, double period) {
    if (!(period > 0.0)) return;
    for (int l = 0; l < W; ++l) v[l] -= period * std::nearbyint(v[l] / period);
  }
};

/// What a face of the domain does with a particle that reaches it.
enum class DomainFace : std::uint8_t { open, remove, periodic };

struct Domain {
  Vec3 min = Vec3::Zero(), max = Vec3::Zero();
  /// x min, x max, y min, y max, z min, z max. All open (the default): no domain at all.
  std::array<DomainFace, 6> faces{};

  DomainFace face(int axis, bool upper) const { return faces[static_cast<std::size_t>(2 * axis + (upper ? 1 : 0))]; }
  /// Whether any face is not open (then min and max matter).
  bool bounded() const;
  bool periodic(int axis) const { return face(axis, false) == DomainFace::periodic; }
  bool any_periodic() const { return periodic(0) || periodic(1) || periodic(2); }
  PeriodicBox periodic_box() const;
  /// Whether the centre x has left through a remove face.
  bool removes(const Vec3& x) const;
  /// The first face (as "x min", ...) that is not open and that x lies beyond, or "" when none.
  std::string face_outside(const Vec3& x) const;
  /// Throws Error: a periodic axis must be periodic on both faces; min < max, finite, on every axis
  /// with a face that is not open.
  void validate() const;
  /// "x periodic [0, 0.1] m, y open, z remove/open [0, 1] m".
  std::string describe() const;
};

/// "open", "remove", "periodic".
std::string to_string(DomainFace face);

}  // namespace firn
