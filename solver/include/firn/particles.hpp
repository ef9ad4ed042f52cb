#pragma once
// The particle store: structure of arrays, double precision, one index per sphere.
#include <firn/types.hpp>

#include <vector>

namespace firn {

/// What one contact or bond gives one of its two particles: the force on it and the torque on it
/// (the lever-arm torque included).
struct ForceOnParticle {
  Vec3 force, torque;
};

struct ParticleStore {
  Vec3Array position, velocity, angular_velocity, force, torque;
  std::vector<double> radius, mass, inv_mass, inv_inertia;
  std::vector<Index> material;
  std::vector<std::int64_t> id;      ///< stable identity, survives re-sorting
  std::vector<std::uint32_t> flags;  ///< bit set of ParticleFlag
  std::int64_t next_id = 0;          ///< id the next added particle gets

  /// fixed: not integrated. ghost: a copy of a particle another rank of a distributed run owns
  /// (also fixed: its state comes from its owner).
  enum ParticleFlag : std::uint32_t { fixed = 1u, ghost = 2u };

  std::size_t size() const { return radius.size(); }

  /// Appends a solid sphere of the given density; returns its index.
  Index add(const Vec3& x, double r, double density, Index material_id,
            const Vec3& v = Vec3::Zero(), const Vec3& w = Vec3::Zero());

  /// Reorders every array so that new index k holds old particle order[k]; the particles that
  /// `order` leaves out are removed.
  void permute(const std::vector<Index>& order);

  void clear_forces();
};

}  // namespace firn
