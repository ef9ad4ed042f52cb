// Built-in insertion (firn/insertion.hpp): the events between steps, and where their spheres go.
#include "distributed.hpp"
#include "internal.hpp"
#include "../seeded_random.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace firn {

SizeDistribution Insertion::distribution() const {
  if (sizes.kind != SizeDistribution::Kind::single) return sizes;
  SizeDistribution single;
  single.diameter = diameter;
  return single;
}

void Insertion::validate() const {
  const auto what = [&] { return "insertion '" + name + "': "; };
  if (!(rate > 0) || !std::isfinite(rate)) throw Error(what() + "rate must be > 0 spheres/s");
  try {
    distribution().validate();
  } catch (const Error& e) {
    throw Error(what() + e.what());
  }
  if (!(density > 0) || !std::isfinite(density)) throw Error(what() + "density must be > 0 kg/m^3");
  if (!velocity.allFinite()) throw Error(what() + "velocity is not finite");
  if (!(every >= 0) || !std::isfinite(every)) throw Error(what() + "every must be >= 0 s");
  if (!(until_time >= start)) throw Error(what() + "until_time is before start");
  try {
    region.validate();
  } catch (const Error& e) {
    throw Error(what() + e.what());
  }
}

std::size_t Insertion::due_by(double t) const {
  if (t < start) return 0;
  const double spheres = std::floor(rate * (std::min(t + every, until_time) - start) + 1e-9);
  return static_cast<std::size_t>(std::min(spheres, static_cast<double>(until_count)));
}

namespace detail {

namespace {

/// The region's bounding box.
std::pair<Vec3, Vec3> bounds_of(const PackingRegion& r) {
  if (r.kind == PackingRegion::Kind::cylinder)
    return {r.base - Vec3(r.radius, r.radius, 0), r.base + Vec3(r.radius, r.radius, r.height)};
  return {r.min, r.max};
}

/// A stream of its own for every event, so that a resumed run needs only the event count.
std::uint64_t event_seed(std::uint64_t seed, std::int64_t event) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(event + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

Index Engine::add_insertion(Insertion insertion) {
  if (insertion.name.empty()) insertion.name = "insertion " + std::to_string(insertions_.size() + 1);
  insertion.validate();
  const SizeDistribution sizes = insertion.distribution();
  if (insertion.every == 0.0) {
    // Long enough for a sphere to clear its own diameter (the largest), at the insertion speed or falling.
    const double largest = sizes.largest();
    const double speed = std::max(insertion.velocity.norm(), std::sqrt(2.0 * config_.gravity.norm() * largest));
    if (!(speed > 0))
      throw Error("insertion '" + insertion.name + "': with no velocity and no gravity the spheres stay where they are "
                  "placed; give a velocity or `every`");
    insertion.every = largest / speed;
  }
  const double sphere = sizes.mean_volume();
  const double room = Insertion::most_solid_fraction * insertion.region.volume() / sphere;
  const double per_event = insertion.rate * insertion.every;
  if (per_event > room) {
    std::ostringstream o;
    o << "insertion '" << insertion.name << "': " << per_event << " spheres an event (rate " << insertion.rate
      << " /s x every " << insertion.every << " s) are more than the region (" << insertion.region.describe()
      << ") holds at a solid fraction of " << Insertion::most_solid_fraction << " (" << std::floor(room)
      << "): enlarge the region, insert more often, or lower the rate";
    throw Error(o.str());
  }
  insertion.inserted = 0;
  insertion.events = 0;
  insertion.behind = 0;
  insertions_.push_back(std::move(insertion));
  return static_cast<Index>(insertions_.size() - 1);
}

std::int64_t Engine::next_insertion_step(const Insertion& insertion) const {
  const double at = insertion.start + static_cast<double>(insertion.events) * insertion.every;
  if (insertion.finished(at)) return std::numeric_limits<std::int64_t>::max();
  return std::max<std::int64_t>(step_, static_cast<std::int64_t>(std::ceil(at / config_.timestep - 1e-9)));
}

std::int64_t Engine::steps_to_insertion() const {
  std::int64_t next = std::numeric_limits<std::int64_t>::max();
  for (const Insertion& insertion : insertions_) next = std::min(next, next_insertion_step(insertion));
  return next == std::numeric_limits<std::int64_t>::max() ? next : std::max<std::int64_t>(1, next - step_);
}

void Engine::insert_due() {
  for (Insertion& insertion : insertions_) {
    if (step_ < next_insertion_step(insertion)) continue;
    const std::size_t due = insertion.due_by(insertion.start + static_cast<double>(insertion.events) * insertion.every);
    ++insertion.events;
    if (due <= insertion.inserted) continue;
    place(insertion, due - insertion.inserted);
  }
}

void Engine::place(Insertion& insertion, std::size_t wanted) {
  ParticleStore& p = particles_;
  const SizeDistribution sizes = insertion.distribution();
  const double largest = 0.5 * sizes.largest();
  const auto [lo, hi] = bounds_of(insertion.region);
  // The particles that could touch a sphere in the region (nearest images on periodic axes).
  // Over MPI ranks, every rank's own ones, gathered on every rank: each then draws the same
  // spheres and places them alike (the same random stream, the same room).
  const bool split = partitioned();
  double rmax = largest;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!split || !is_ghost(i)) rmax = std::max(rmax, p.radius[i]);
  if (split) dist_->comm->max(&rmax, 1);
  const Vec3 centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo) + Vec3::Constant(largest + rmax);
  std::vector<std::pair<Vec3, double>> near;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (split && is_ghost(i)) continue;  // its owner's
    const Vec3 d = periodic_.nearest_image(p.position[i] - centre);
    if ((d.cwiseAbs().array() <= half.array()).all()) near.emplace_back(centre + d, p.radius[i]);
  }
  if (split) near = gather_over_ranks(near);
  const std::size_t before = near.size();
  Random random(event_seed(insertion.seed, insertion.events));
  const auto uniform = [&] { return random.uniform(); };
  const std::size_t tries = 50 * wanted + 100;
  std::size_t placed = 0;
  double r = 0.5 * sizes.draw(uniform);  // the next sphere's radius, kept until it is placed
  for (std::size_t t = 0; t < tries && placed < wanted; ++t) {
    Vec3 x;
    for (int a = 0; a < 3; ++a) x[a] = lo[a] + r + std::max(0.0, hi[a] - lo[a] - 2 * r) * random.uniform();
    if (!insertion.region.contains_sphere(x, r)) continue;
    bool free = true;
    for (const auto& [q, rq] : near) {
      const double reach = r + rq;
      if (periodic_.nearest_image(x - q).squaredNorm() < reach * reach) {
        free = false;
        break;
      }
    }
    if (!free) continue;
    near.emplace_back(x, r);
    ++placed;
    if (placed < wanted) r = 0.5 * sizes.draw(uniform);
  }
  if (split) {
    // Each sphere to the rank whose box holds it, with the id one process gives it; every rank
    // builds its list anew at the next step (prepare), where the spheres become ghosts too.
    const std::int64_t first_id = p.next_id;
    for (std::size_t k = before; k < near.size(); ++k) {
      if (dist_->partition.owner(near[k].first) != dist_->rank) continue;
      p.next_id = first_id + static_cast<std::int64_t>(k - before);
      p.add(near[k].first, near[k].second, insertion.density, insertion.material, insertion.velocity);
      dist_->owner.push_back(dist_->rank);
      ++dist_->owned;
      dist_->key.push_back(inserted_key);  // after every particle, by id: where one process appends it
      ++inserted_unprepared_;
    }
    p.next_id = first_id + static_cast<std::int64_t>(placed);
    if (placed > 0) prepared_ = false;
  } else {
    for (std::size_t k = before; k < near.size(); ++k)
      p.add(near[k].first, near[k].second, insertion.density, insertion.material, insertion.velocity);
  }
  insertion.inserted += placed;
  insertion.behind = wanted - placed;
  const double per_event = std::max(1.0, insertion.rate * insertion.every);
  if (static_cast<double>(insertion.behind) > 10.0 * per_event) {
    std::ostringstream o;
    o << "insertion '" << insertion.name << "' is " << insertion.behind << " spheres behind its rate at t = " << time_
      << " s: the region (" << insertion.region.describe() << ") has no room left (the spheres inserted before have "
      << "not moved out of it); enlarge or move the region, or lower the rate";
    throw Error(o.str());
  }
}

}  // namespace detail
}  // namespace firn
