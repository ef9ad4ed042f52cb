// The checkpoint's bytes: write_state and read_state, one list of fields for both directions.
#include "distributed.hpp"
#include "internal.hpp"

#include <type_traits>

namespace firn::detail {

const double* Engine::pair_history(std::size_t k) const {
  return hist_ > 0 ? &pair_history_[k * static_cast<std::size_t>(hist_)] : nullptr;
}

namespace {

// Both directions in one list of fields, so write and read cannot drift apart.
template <class Stream, class Particles>
void particle_fields(Stream& s, Particles& p) {
  s.tag("particles");
  s.array(p.position);
  s.array(p.velocity);
  s.array(p.angular_velocity);
  s.array(p.force);
  s.array(p.torque);
  s.array(p.radius);
  s.array(p.mass);
  s.array(p.inv_mass);
  s.array(p.inv_inertia);
  s.array(p.material);
  s.array(p.id);
  s.array(p.flags);
  s.value(p.next_id);
}

void write_particles(StateWriter& out, const ParticleStore& p) { particle_fields(out, p); }

void read_particles(StateReader& in, ParticleStore& p) {
  particle_fields(in, p);
  const std::size_t n = p.radius.size();
  for (std::size_t size : {p.position.size(), p.velocity.size(), p.angular_velocity.size(), p.force.size(),
                           p.torque.size(), p.mass.size(), p.inv_mass.size(), p.inv_inertia.size(), p.material.size(),
                           p.id.size(), p.flags.size()})
    if (size != n) in.fail("particle arrays of different lengths");
}

template <class Stream, class Bonds>
void bond_fields(Stream& s, Bonds& b) {
  s.tag("bonds");
  s.array(b.first);
  s.array(b.second);
  s.array(b.radius);
  s.array(b.rest_length);
  s.array(b.kn);
  s.array(b.ks);
  s.array(b.normal_strength);
  s.array(b.shear_strength);
  s.array(b.damping);
  s.array(b.normal_force);
  s.array(b.shear_force);
  s.array(b.twist_moment);
  s.array(b.bend_moment);
  s.array(b.stress_ratio);
  s.array(b.broken);
  s.array(b.break_time);
}

// A tool's candidate list and its contacts' history, written and read alike.
template <class Stream, class Candidates>
void candidate_fields(Stream& s, Candidates& tc) {
  s.array(tc.particle);
  s.array(tc.start);
  s.array(tc.triangle);
  s.array(tc.bounds);
  s.value(tc.travel);
  if constexpr (std::is_same_v<Stream, StateReader>) tc.state.resize(tc.particle.size());
  for (auto& st : tc.state) {
    s.array(st.contacts);
    s.array(st.history);
  }
}

}  // namespace

// The contact history, walls and the energy watchdog, written and read alike
// (Sim is const Simulation for writing).
template <class Stream, class Sim>
void Engine::mirrored_fields(Stream& s, Sim& sim) {
  s.array(sim.pair_history_);
  s.array(sim.pair_in_contact_);
  s.tag("walls");
  for (std::size_t w = 0; w < sim.walls_.size(); ++w) {
    auto& wall = sim.walls_[w];
    s.value(wall.plane.point);
    s.value(wall.cylinder.point);
    s.value(wall.velocity);
    s.value(wall.force);
    s.array(sim.wall_history_[w]);
  }
  s.array(sim.wall_travel_);
  s.array(sim.candidate_wall_);
  s.array(sim.candidate_particle_);
  s.tag("energy watchdog");
  s.value(sim.work_in_);
  s.value(sim.wrapped_potential_);
  s.value(sim.block_kinetic_);
  s.value(sim.block_samples_);
  s.array(sim.energy_blocks_);
}


namespace {

// A distributed run's share (distributed.hpp): each rank writes its own, so that a run resumed
// on as many ranks carries on from the same partition, order and halo lists, bit for bit.
template <class Stream, class Dist>
void distributed_fields(Stream& s, Dist& d) {
  s.value(d.partitioned);
  s.array(d.partition.nodes);
  s.array(d.partition.lo);
  s.array(d.partition.hi);
  s.array(d.key);
  s.array(d.owner);
  s.value(d.owned);
  s.value(d.halo);
  s.array(d.send_to);
  s.array(d.recv_from);
  if constexpr (std::is_same_v<Stream, StateReader>) {
    d.send_list.resize(d.send_to.size());
    d.recv_list.resize(d.recv_from.size());
  }
  for (auto& list : d.send_list) s.array(list);
  for (auto& list : d.recv_list) s.array(list);
}

}  // namespace

void Engine::write_state(StateWriter& out) const {
  out.tag("simulation");
  out.value<std::uint64_t>(materials_.size());
  out.value<std::uint64_t>(walls_.size());
  out.value<std::uint64_t>(tools_.size());
  out.value(hist_);
  out.value(config_.timestep);
  out.value(config_.skin);
  out.tag("automatic skin");
  out.value<std::uint8_t>(auto_skin_ ? 1 : 0);
  out.value(list_step_);
  out.value(time_);
  out.value(step_);
  out.value(checked_speed_);
  out.value(stats_);
  // Particles a callback added since the last step are prepared at the next one, as they would have been.
  out.value<std::uint8_t>(prepared_ ? 1 : 0);
  out.value<std::uint64_t>(prepared_particles_);
  write_particles(out, particles_);
  out.tag("sinks");
  out.value<std::uint64_t>(sinks_.size());
  for (const Sink& sink : sinks_) out.value<std::uint64_t>(sink.removed);
  out.tag("insertions");
  out.value<std::uint64_t>(insertions_.size());
  for (const Insertion& insertion : insertions_) {
    out.value<std::uint64_t>(insertion.inserted);
    out.value(insertion.events);
    out.value<std::uint64_t>(insertion.behind);
  }
  bond_fields(out, bonds_);
  out.tag("neighbors");
  out.array(neighbors_.first);
  out.array(neighbors_.second);
  out.array(neighbors_.built_at());
  out.value<std::uint64_t>(neighbors_.builds());
  mirrored_fields(out, *this);
  out.tag("tools");
  for (std::size_t t = 0; t < tools_.size(); ++t) {
    tools_[t].write_state(out);
    candidate_fields(out, tool_candidates_[t]);
  }
  out.tag("last good");
  out.value(last_good_step_);
  out.value(last_good_time_);
  if (last_good_step_ >= 0) write_particles(out, last_good_);
  out.tag("ranks");
  out.value<std::int32_t>(dist_ ? dist_->ranks : 0);
  out.value<std::int32_t>(dist_ ? dist_->rank : 0);
  if (dist_) {
    distributed_fields(out, *dist_);
    out.value<std::uint64_t>(inserted_unprepared_);
  }
  out.tag("end of simulation");
}

void Engine::read_state(StateReader& in) {
  in.tag("simulation");
  auto expect = [&](std::uint64_t saved, std::size_t here, const char* what) {
    if (saved != here)
      in.fail(std::string("the checkpoint has ") + std::to_string(saved) + " " + what + ", the simulation " +
              std::to_string(here));
  };
  expect(in.value<std::uint64_t>(), materials_.size(), "materials");
  expect(in.value<std::uint64_t>(), walls_.size(), "walls");
  expect(in.value<std::uint64_t>(), tools_.size(), "tools");
  const int history = in.value<int>();
  const int law_history = law_ ? law_->history_size() : 0;
  if (history != law_history) in.fail("another contact law (history size " + std::to_string(history) + ")");
  const double saved_timestep = in.value<double>();
  if (!timestep_fixed_) {  // a fraction not fixed yet: the run it continues fixed it
    config_.timestep = saved_timestep;
    timestep_fixed_ = true;
  }
  if (saved_timestep != config_.timestep) in.fail("another time step");
  in.value(config_.skin);
  in.tag("automatic skin");
  auto_skin_ = in.value<std::uint8_t>() != 0;
  in.value(list_step_);
  in.value(time_);
  in.value(step_);
  in.value(checked_speed_);
  in.value(stats_);
  const bool was_prepared = in.value<std::uint8_t>() != 0;
  const auto prepared_particles = in.value<std::uint64_t>();
  read_particles(in, particles_);
  in.tag("sinks");
  expect(in.value<std::uint64_t>(), sinks_.size(), "sinks");
  for (Sink& sink : sinks_) sink.removed = in.value<std::uint64_t>();
  in.tag("insertions");
  expect(in.value<std::uint64_t>(), insertions_.size(), "insertions");
  for (Insertion& insertion : insertions_) {
    insertion.inserted = in.value<std::uint64_t>();
    in.value(insertion.events);
    insertion.behind = in.value<std::uint64_t>();
  }
  bond_fields(in, bonds_);
  in.tag("neighbors");
  std::vector<Index> first, second;
  std::vector<Vec3> built_at;
  in.array(first);
  in.array(second);
  in.array(built_at);
  neighbors_.restore(std::move(first), std::move(second), std::move(built_at), in.value<std::uint64_t>());
  neighbors_.skin = config_.skin;
  wall_history_.resize(walls_.size());
  mirrored_fields(in, *this);
  in.tag("tools");
  tool_candidates_.assign(tools_.size(), ToolCandidates{});
  for (std::size_t t = 0; t < tools_.size(); ++t) {
    tools_[t].read_state(in);
    candidate_fields(in, tool_candidates_[t]);
  }
  in.tag("last good");
  in.value(last_good_step_);
  in.value(last_good_time_);
  if (last_good_step_ >= 0) read_particles(in, last_good_);
  in.tag("ranks");
  const int ranks = in.value<std::int32_t>(), rank = in.value<std::int32_t>();
  const int ranks_here = dist_ ? dist_->ranks : 0;
  if (ranks != ranks_here) {
    const auto described = [](int n) { return n == 0 ? std::string("one process (no MPI ranks)") : std::to_string(n) + " MPI ranks"; };
    in.fail("the checkpoint was written by " + described(ranks) + ", this run is " + described(ranks_here) +
            ": resume it " + (ranks == 0 ? std::string("without mpirun") : "with mpirun -np " + std::to_string(ranks)));
  }
  if (dist_) {
    if (rank != dist_->rank)
      in.fail("this is rank " + std::to_string(rank) + "'s part of the checkpoint, read by rank " + std::to_string(dist_->rank));
    distributed_fields(in, *dist_);
    inserted_unprepared_ = static_cast<std::size_t>(in.value<std::uint64_t>());
    const std::size_t n = particles_.size();
    if (dist_->key.size() != n || dist_->owner.size() != n) in.fail("the ranks' share does not match its particles");
    dist_->send_buffer.resize(dist_->send_list.size());
    for (std::size_t k = 0; k < dist_->send_list.size(); ++k) dist_->send_buffer[k].resize(9 * dist_->send_list[k].size());
    dist_->recv_buffer.resize(dist_->recv_list.size());
    for (std::size_t k = 0; k < dist_->recv_list.size(); ++k) dist_->recv_buffer[k].resize(9 * dist_->recv_list[k].size());
  }
  in.tag("end of simulation");
  hist_ = history;
  // What prepare() derives from the set-up, for a simulation restored without one.
  if (law_) law_->prepare(materials_);
  build_tool_indexes(largest_radius());  // (over MPI ranks every rank reads its state at once)
  index_by_particle();
  prepared_ = was_prepared;
  prepared_once_ = true;
  law_ready_ = law_ != nullptr;
  prepared_particles_ = prepared_particles;
  prepared_law_ = law_.get();
}

}  // namespace firn::detail
