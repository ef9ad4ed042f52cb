// The watchdogs: a state that is not finite or runs away, and an energy that grows unpaid for;
// the last good state, for the caller to write after a blow-up.
#include "../parallel/exact_sum.hpp"
#include "distributed.hpp"
#include "internal.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace firn::detail {

void Engine::blow_up(std::size_t i, const std::string& what) const {
  const ParticleStore& p = particles_;
  const TimeStepReport r = time_step_report();
  std::ostringstream o;
  o << "step " << step_ << " (t = " << time_ << " s): particle id " << p.id[i] << " at (" << p.position[i].x() << ", "
    << p.position[i].y() << ", " << p.position[i].z() << ") m " << what << ": the simulation blew up. Likely cause: "
    << "the time step " << r.chosen << " s (" << r.fraction() << " x the critical " << r.critical << " s, limited by "
    << r.limited_by << ") is too large for the stiffest contact or bond, or a tool moves too fast; reduce the step "
    << "or soften the particles";
  throw BlowUp(o.str());
}

void Engine::check_state() const {
  const ParticleStore& p = particles_;
  const double limit = std::max(runaway_factor * checked_speed_, runaway_floor);
  const double limit2 = limit * limit;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!p.position[i].allFinite() || !p.velocity[i].allFinite() || !p.angular_velocity[i].allFinite())
      blow_up(i, "has a position or velocity that is not a number");
    if (p.velocity[i].squaredNorm() > limit2) {
      std::ostringstream o;
      o << "moves at " << p.velocity[i].norm() << " m/s, more than " << limit << " m/s (" << runaway_factor
        << " x the " << checked_speed_ << " m/s the time step was checked for, at least " << runaway_floor
        << " m/s): energy created by the integration";
      blow_up(i, o.str());
    }
  }
  // A sphere with neighbours that jumps more than the skin (and a tenth of its radius)
  // in one step: its contacts change faster than the step resolves them. A lone
  // sphere may fly as fast as it likes.
  const double dt = config_.timestep;
  const std::size_t listed = pair_forces_.first_start.empty() ? 0 : pair_forces_.first_start.size() - 1;
  for (std::size_t i = 0; i < p.size() && i < listed && config_.skin > 0; ++i) {
    const bool has_neighbours = pair_forces_.first_start[i + 1] > pair_forces_.first_start[i] ||
                                (i + 1 < pair_forces_.second_start.size() && pair_forces_.second_start[i + 1] > pair_forces_.second_start[i]);
    const double limit = std::max(config_.skin, 0.1 * p.radius[i]);
    if (has_neighbours && p.velocity[i].squaredNorm() * dt * dt > limit * limit) {
      std::ostringstream o;
      o << "moves " << p.velocity[i].norm() * dt << " m in one step (at " << p.velocity[i].norm()
        << " m/s) beside its neighbours, more than " << limit
        << " m (the neighbour list's skin, at least a tenth of its radius): its contacts change faster than the "
           "step resolves them";
      blow_up(i, o.str());
    }
  }
}

void Engine::remember_good_state() {
  if (last_good_step_ == step_ && last_good_.size() == particles_.size()) return;
  last_good_ = particles_;  // a copy per watchdog pass, for the record after a blow-up
  last_good_step_ = step_;
  last_good_time_ = time_;
}

double Engine::gravity_potential() const {
  const ParticleStore& p = particles_;
  double u = 0.0;
  if (partitioned()) {  // the same bits at any rank count
    exact_sums(*dist_->comm, 1, [&](auto add) {
      for (std::size_t i = 0; i < p.size(); ++i)
        if (!is_ghost(i)) add(0, -p.mass[i] * config_.gravity.dot(p.position[i]));
      add(0, wrapped_potential_);
    }, &u);
    return u;
  }
  for (std::size_t i = 0; i < p.size(); ++i) u -= p.mass[i] * config_.gravity.dot(p.position[i]);
  return u + wrapped_potential_;  // of the unwrapped positions
}

void Engine::check_energy() {
  const ParticleStore& p = particles_;
  block_kinetic_ = std::max(block_kinetic_, kinetic_energy());
  if (++block_samples_ < energy_block) return;
  double sums[2] = {0.0, 0.0};  // mass, particles
  if (partitioned()) {  // every rank takes the same decision, at any rank count
    exact_sums(*dist_->comm, 2, [&](auto add) {
      for (std::size_t i = 0; i < p.size(); ++i)
        if (!is_ghost(i)) add(0, p.mass[i]), add(1, 1.0);
    }, sums);
  } else {
    for (std::size_t i = 0; i < p.size(); ++i) {
      sums[0] += p.mass[i];
      sums[1] += 1.0;
    }
  }
  const double gravity = gravity_potential(), mass = sums[0];
  energy_blocks_.push_back(EnergyBlock{block_kinetic_, gravity, work_in_, static_cast<std::uint64_t>(sums[1])});
  if (energy_blocks_.size() > 3) energy_blocks_.erase(energy_blocks_.begin());
  block_kinetic_ = 0.0;
  block_samples_ = 0;
  if (energy_blocks_.size() < 3) return;
  const EnergyBlock &a = energy_blocks_[0], &b = energy_blocks_[1], &c = energy_blocks_[2];
  // Rounding noise of a packing at rest grows tenfold too: only energy that matters counts.
  const double noticeable = 1e-6 * 0.5 * mass * checked_speed_ * checked_speed_;
  if (a.particles != c.particles || !(b.kinetic > 10.0 * a.kinetic && c.kinetic > 10.0 * b.kinetic) ||
      !(c.kinetic > noticeable))
    return;
  const double gained = c.kinetic - a.kinetic, work = c.work - a.work;
  const double unexplained = gained + (c.gravity - a.gravity) - std::max(work, 0.0);
  if (!(unexplained > 0.5 * gained)) return;
  std::size_t fastest = 0;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (p.velocity[i].squaredNorm() > p.velocity[fastest].squaredNorm()) fastest = i;
  std::ostringstream o;
  o << "is the fastest (" << p.velocity[fastest].norm() << " m/s) while the kinetic energy grew from " << a.kinetic
    << " J to " << c.kinetic << " J in " << 2 * energy_block * energy_sample_every
    << " steps, tenfold and tenfold again, with " << work << " J of work put in by walls and tools and "
    << a.gravity - c.gravity << " J released by gravity: energy created by the integration";
  blow_up(fastest, o.str());
}

}  // namespace firn::detail
