// The domain and the sinks: periodic wrapping and removal at list builds, and prepare()'s checks
// of the particles, walls, tools and sinks against them.
#include "distributed.hpp"
#include "internal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace firn::detail {

namespace {

constexpr const char* axis_name[3] = {"x", "y", "z"};

std::string where_is(const ParticleStore& p, std::size_t i) {
  std::ostringstream o;
  o << "particle " << p.id[i] + 1 << " at (" << p.position[i].x() << ", " << p.position[i].y() << ", "
    << p.position[i].z() << ") m";
  return o.str();
}

}  // namespace

Index Engine::add_sink(Sink sink) {
  if (sink.name.empty()) sink.name = "sink " + std::to_string(sinks_.size() + 1);
  try {
    sink.region.validate();
  } catch (const Error& e) {
    throw Error("sink '" + sink.name + "': " + e.what());
  }
  sink.removed = 0;
  sinks_.push_back(std::move(sink));
  return static_cast<Index>(sinks_.size() - 1);
}

std::vector<std::uint8_t> Engine::wrap_and_find_leaving() {
  ParticleStore& p = particles_;
  const std::size_t n = p.size();
  if (periodic_.any())
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 wrapped = periodic_.wrap(p.position[i]);
      if (!is_ghost(i)) wrapped_potential_ += p.mass[i] * config_.gravity.dot(wrapped - p.position[i]);
      p.position[i] = wrapped;
    }
  const Domain& domain = config_.domain;
  bool removes = false;
  for (DomainFace f : domain.faces) removes |= f == DomainFace::remove;
  if (!removes && sinks_.empty()) return {};
  std::vector<std::uint8_t> leaving;
  std::size_t count = 0;
  // A distributed run: each rank its own particles (a ghost is its owner's to remove), and the
  // counts summed over the ranks below, so every rank reports the same.
  std::vector<std::uint64_t> removed(sinks_.size() + 1, 0);  // per sink, then all
  for (std::size_t i = 0; i < n; ++i) {
    if (is_ghost(i)) continue;
    bool gone = removes && domain.removes(p.position[i]);
    for (std::size_t s = 0; s < sinks_.size() && !gone; ++s)
      if (sinks_[s].region.contains_sphere(p.position[i], 0.0)) {
        gone = true;
        ++removed[s];
      }
    if (!gone) continue;
    if (leaving.empty()) leaving.assign(n, 0);
    leaving[i] = 1;
    ++count;
  }
  removed.back() = count;
  if (partitioned()) dist_->comm->sum(removed.data(), static_cast<int>(removed.size()));
  for (std::size_t s = 0; s < sinks_.size(); ++s) sinks_[s].removed += removed[s];
  stats_.removed += removed.back();
  return leaving;
}

double Engine::periodic_skin_limit() const {
  if (!periodic_.any() || particles_.size() == 0) return std::numeric_limits<double>::infinity();
  const double rmax = *std::max_element(particles_.radius.begin(), particles_.radius.end());
  double shortest = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a)
    if (periodic_.periodic(a)) shortest = std::min(shortest, periodic_.length[a]);
  // A little under a third: the grid's cells are at least the reach wide, 3 across the period.
  return std::max(0.0, 0.999 * shortest / 3.0 - 2.0 * rmax);
}

void Engine::check_domain(std::int64_t first_id) const {
  const ParticleStore& p = particles_;
  const Domain& domain = config_.domain;
  if (domain.bounded()) {
    std::size_t outside = 0, first = 0;
    std::string face;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.id[i] < first_id) continue;
      const std::string beyond = domain.face_outside(p.position[i]);
      if (beyond.empty()) continue;
      if (outside++ == 0) {
        first = i;
        face = beyond;
      }
    }
    if (outside > 0)
      throw Error(std::to_string(outside) + " particle" + (outside == 1 ? "" : "s") +
                  " added outside the domain (" + domain.describe() + "); the first: " + where_is(p, first) +
                  ", beyond its " + face + " face. Place the particles inside, or widen the domain");
  }
  for (const Sink& sink : sinks_) {
    // Over MPI ranks (split), the particles of every rank: its own only, counted over the ranks.
    const bool split = partitioned();
    std::uint64_t counts[2] = {0, 0};  // particles, and those in the sink
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (split && is_ghost(i)) continue;
      ++counts[0];
      counts[1] += sink.region.contains_sphere(p.position[i], 0.0) ? 1 : 0;
    }
    if (split) dist_->comm->sum(counts, 2);
    if (counts[0] > 0 && counts[1] == counts[0])
      throw Error("sink '" + sink.name + "' (" + sink.region.describe() + ") holds every one of the " +
                  std::to_string(counts[0]) + " particles: it would remove them all at the first step");
  }
  if (!periodic_.any()) return;
  const auto too_short = [&](const std::string& what, int a, double extent) {
    std::ostringstream o;
    o << what << " spans " << extent << " m of the periodic " << axis_name[a] << " axis, which is "
      << periodic_.length[a] << " m long: across a periodic axis a wall or a tool must span the whole period "
      << "(make it longer than the domain, by a particle diameter or more on each side)";
    throw Error(o.str());
  };
  for (const Wall& w : walls_) {
    for (int a = 0; a < 3; ++a) {
      if (!periodic_.periodic(a)) continue;
      if (w.kind == Wall::Kind::plane) {
        if (std::abs(w.plane.normal[a]) > 1e-9) {
          std::ostringstream o;
          o << "wall '" << w.name << "' faces across the periodic " << axis_name[a] << " axis (its normal is ("
            << w.plane.normal.x() << ", " << w.plane.normal.y() << ", " << w.plane.normal.z()
            << ")): a periodic axis has no walls across it; make the axis open or remove, or drop the wall";
          throw Error(o.str());
        }
        if (w.plane.half_u > 0.0 || w.plane.half_v > 0.0) {
          const Vec3 v = w.plane.normal.cross(w.plane.axis_u);
          const double extent = 2.0 * (w.plane.half_u * std::abs(w.plane.axis_u[a]) + w.plane.half_v * std::abs(v[a]));
          if (extent < periodic_.length[a]) too_short("wall '" + w.name + "'", a, extent);
        }
      } else {
        const double along = std::abs(w.cylinder.axis[a]);
        if (along < 1.0 - 1e-9 || w.cylinder.half_height > 0.0) {
          std::ostringstream o;
          o << "cylinder wall '" << w.name << "' does not run the whole periodic " << axis_name[a]
            << " axis: in a periodic domain a cylinder wall must be infinite and along the periodic axis";
          throw Error(o.str());
        }
      }
    }
  }
  for (const Tool& t : tools_) {
    const Vec3 lo = t.mesh.lower(), hi = t.mesh.upper();
    Vec3 world_lo = Vec3::Constant(std::numeric_limits<double>::infinity()), world_hi = -world_lo;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 c(corner & 1 ? hi.x() : lo.x(), corner & 2 ? hi.y() : lo.y(), corner & 4 ? hi.z() : lo.z());
      const Vec3 x = t.to_world(c);
      world_lo = world_lo.cwiseMin(x);
      world_hi = world_hi.cwiseMax(x);
    }
    for (int a = 0; a < 3; ++a) {
      if (!periodic_.periodic(a)) continue;
      if (world_lo[a] > domain.min[a] || world_hi[a] < domain.max[a])
        too_short("tool '" + t.name + "' (from " + std::to_string(world_lo[a]) + " to " + std::to_string(world_hi[a]) +
                      " m)",
                  a, world_hi[a] - world_lo[a]);
    }
  }
}

}  // namespace firn::detail
