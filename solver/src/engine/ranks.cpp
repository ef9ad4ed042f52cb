// A distributed run's step and queries (distributed.hpp): the halo phase, and the sums over the
// ranks that the watchdogs, the automatic skin, the walls, the tools and a scene's queries need.
#include "../parallel/bytes.hpp"
#include "../parallel/exact_sum.hpp"
#include "distributed.hpp"
#include "internal.hpp"

#include <algorithm>
#include <cmath>

namespace firn::detail {

void Engine::exchange_halo() {
  Distributed& d = *dist_;
  ParticleStore& p = particles_;
  for (std::size_t k = 0; k < d.send_list.size(); ++k) {
    double* b = d.send_buffer[k].data();
    for (std::size_t i : d.send_list[k]) {
      for (int a = 0; a < 3; ++a) b[a] = p.position[i][a];
      for (int a = 0; a < 3; ++a) b[3 + a] = p.velocity[i][a];
      for (int a = 0; a < 3; ++a) b[6 + a] = p.angular_velocity[i][a];
      b += 9;
    }
  }
  d.comm->exchange_with(d.send_to, d.send_buffer, d.recv_from, d.recv_buffer);
  for (std::size_t k = 0; k < d.recv_list.size(); ++k) {
    const double* b = d.recv_buffer[k].data();
    for (std::size_t i : d.recv_list[k]) {
      p.position[i] = Vec3(b[0], b[1], b[2]);
      p.velocity[i] = Vec3(b[3], b[4], b[5]);
      p.angular_velocity[i] = Vec3(b[6], b[7], b[8]);
      b += 9;
    }
  }
}

bool Engine::halo_phase(bool moved_far) {
  const auto t0 = Clock::now();
  exchange_halo();
  const bool any = dist_->comm->any(moved_far);
  stats_.halo += seconds_since(t0);
  return any;
}

void Engine::sum_tool_triangle_forces() {
  if (!partitioned()) return;
  for (Tool& tool : tools_) {
    if (!tool.track_triangle_forces) continue;
    std::vector<Vec3>& f = tool.triangle_force_sum;
    std::vector<double> sums(3 * f.size());
    exact_sums(*dist_->comm, sums.size(), [&](auto add) {
      for (std::size_t t = 0; t < f.size(); ++t)
        for (int a = 0; a < 3; ++a) add(3 * t + static_cast<std::size_t>(a), f[t][a]);
    }, sums.data());
    for (std::size_t t = 0; t < f.size(); ++t) f[t] = Vec3(sums[3 * t], sums[3 * t + 1], sums[3 * t + 2]);
  }
}

void Engine::reduce_wall_forces() {
  if (!partitioned() || walls_.empty()) return;
  // From each contact's result (the owners' only: ghosts have no wall candidates), in sums that
  // do not depend on their order: the same bits at any rank count, so servos steer alike.
  std::vector<double> f(3 * walls_.size());
  exact_sums(*dist_->comm, f.size(), [&](auto add) {
    for (std::size_t s = 0; s < candidate_result_.size(); ++s) {
      const std::size_t w = static_cast<std::size_t>(candidate_wall_[candidate_of_slot_[s]]);
      for (int a = 0; a < 3; ++a) add(3 * w + static_cast<std::size_t>(a), -candidate_result_[s].force[a]);
    }
  }, f.data());
  for (std::size_t w = 0; w < walls_.size(); ++w)
    walls_[w].force = Vec3(f[3 * w], f[3 * w + 1], f[3 * w + 2]);
}

int Engine::dist_rank() const { return dist_ ? dist_->rank : 0; }
int Engine::dist_ranks() const { return dist_ ? dist_->ranks : 1; }

std::size_t Engine::count_over_ranks(Count what) const {
  const ParticleStore& p = particles_;
  if (!partitioned()) {
    switch (what) {
      case Count::particles: return p.size();
      case Count::contacts: return stats_.pairs_touching + stats_.wall_touching + stats_.tool_touching;
      case Count::intact_bonds: return bonds_.intact();
      case Count::bonds: return bonds_.size();
    }
  }
  std::uint64_t n = 0;
  switch (what) {
    case Count::particles: n = dist_->owned; break;
    case Count::contacts:  // (the wall and tool candidates are the owners' only)
      n = owned_pairs().touching + stats_.wall_touching + stats_.tool_touching;
      break;
    case Count::bonds: return bonds_made_;
    case Count::intact_bonds:
      for (std::size_t b = 0; b < bonds_.size(); ++b)
        n += !is_ghost(bond_anchor(b)) && !bonds_.broken[b];
      break;
  }
  dist_->comm->sum(&n, 1);
  return static_cast<std::size_t>(n);
}

bool Engine::find_particle(std::int64_t id, Simulation::ParticleView& out) const {
  const ParticleStore& p = particles_;
  double v[11] = {};  // found, position, velocity, angular velocity, radius
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id && !is_ghost(i)) {
      v[0] = 1.0;
      for (int a = 0; a < 3; ++a) v[1 + a] = p.position[i][a], v[4 + a] = p.velocity[i][a], v[7 + a] = p.angular_velocity[i][a];
      v[10] = p.radius[i];
      break;
    }
  if (partitioned()) dist_->comm->sum(v, 11);  // only the owner's are not zero
  if (v[0] == 0.0) return false;
  out = Simulation::ParticleView{Vec3(v[1], v[2], v[3]), Vec3(v[4], v[5], v[6]), Vec3(v[7], v[8], v[9]), v[10]};
  return true;
}

std::size_t Engine::bond_anchor(std::size_t b) const {
  const auto i = static_cast<std::size_t>(bonds_.first[b]), j = static_cast<std::size_t>(bonds_.second[b]);
  return particles_.id[i] < particles_.id[j] ? i : j;
}

BondStore Engine::owned_bonds() const {
  BondStore out = bonds_;
  if (!partitioned()) return out;
  // A bond is its anchor's owner's (the particle of lower id): the one rank sure to hold it, also
  // when it is broken and its other particle far (a ghost sent for it: add_bond_partners).
  std::vector<std::size_t> mine;
  for (std::size_t b = 0; b < bonds_.size(); ++b)
    if (!is_ghost(bond_anchor(b))) mine.push_back(b);
  out.keep(mine);
  return out;
}

std::vector<Simulation::ParticleRow> Engine::particles_in(const PackingRegion& region) const {
  const ParticleStore& p = particles_;
  std::vector<Simulation::ParticleRow> rows;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!is_ghost(i) && region.contains_sphere(p.position[i], 0.0))
      rows.push_back({p.id[i], {p.position[i], p.velocity[i], p.angular_velocity[i], p.radius[i]}});
  if (partitioned()) {  // every rank's rows to every rank
    std::vector<char> mine;
    Bytes b{mine};
    for (const auto& row : rows) {
      b.put(row.id);
      b.put(row.view.position);
      b.put(row.view.velocity);
      b.put(row.view.angular_velocity);
      b.put(row.view.radius);
    }
    const std::vector<std::vector<char>> all =
        dist_->comm->exchange(std::vector<std::vector<char>>(static_cast<std::size_t>(dist_->ranks), mine));
    rows.clear();
    for (const auto& bytes : all) {
      Reader r{bytes};
      while (!r.done()) {
        Simulation::ParticleRow row;
        row.id = r.get<std::int64_t>();
        row.view.position = r.vec();
        row.view.velocity = r.vec();
        row.view.angular_velocity = r.vec();
        row.view.radius = r.get<double>();
        rows.push_back(row);
      }
    }
  }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  return rows;
}

ParticleStore Engine::owned_particles(std::vector<int>* intact) const {
  const ParticleStore& p = particles_;
  std::vector<int> counts;
  if (intact) counts = intact_bond_count();
  if (!partitioned()) {
    if (intact) *intact = std::move(counts);
    return p;
  }
  std::vector<Index> mine;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!is_ghost(i)) mine.push_back(static_cast<Index>(i));
  ParticleStore out = p;
  out.permute(mine);
  if (intact) {
    intact->clear();
    for (Index i : mine) intact->push_back(counts[static_cast<std::size_t>(i)]);
  }
  return out;
}

Engine::OwnedPairs Engine::owned_pairs() const {
  // Each pair by the owner of its first particle, and touching counted from the positions (every
  // rank count then counts the same).
  const ParticleStore& p = particles_;
  OwnedPairs out;
  for (std::size_t k = 0; k < neighbors_.first.size(); ++k) {
    const auto i = static_cast<std::size_t>(neighbors_.first[k]), j = static_cast<std::size_t>(neighbors_.second[k]);
    if (is_ghost(i)) continue;
    ++out.listed;
    const double reach = p.radius[i] + p.radius[j];
    out.touching += (p.position[j] - p.position[i]).squaredNorm() < reach * reach;
  }
  return out;
}

Engine::SkinInputs Engine::skin_inputs() const {
  const ParticleStore& p = particles_;
  SkinInputs in;
  if (!partitioned()) {
    in.particles = static_cast<double>(p.size());
    in.listed = static_cast<double>(neighbors_.first.size());
    in.touching = static_cast<double>(std::min(stats_.pairs_touching, neighbors_.first.size()));
    in.travel = largest_travel();
    in.rmax = p.size() > 0 ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0;
    return in;
  }
  // Over the ranks. A ghost moved as far as its owner's particle and has its radius, so the
  // largest over what each rank holds is the largest over all.
  const OwnedPairs pairs = owned_pairs();
  double counts[3] = {static_cast<double>(dist_->owned), static_cast<double>(pairs.listed),
                      static_cast<double>(pairs.touching)};
  dist_->comm->sum(counts, 3);
  double far[2] = {largest_travel(), p.size() > 0 ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0};
  dist_->comm->max(far, 2);
  in.particles = counts[0];
  in.listed = counts[1];
  in.touching = counts[2];
  in.travel = far[0];
  in.rmax = far[1];
  return in;
}

}  // namespace firn::detail
