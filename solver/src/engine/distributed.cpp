// A distributed run (distributed.hpp): the list build that moves particles between ranks and
// sends the ghosts. The halo phase and the sums and queries over the ranks are in ranks.cpp.
#include "../parallel/bytes.hpp"
#include "distributed.hpp"
#include "internal.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>

namespace firn::detail {

namespace {


/// A cell's place in the order: its slab across the longest axis first (so that a pair's two
/// particles are never far apart in the order: the threads' chunks then wait only for their
/// neighbours'), then the Morton number of its place in the slab (21 bits each).
std::uint64_t cell_key(std::uint64_t slab, std::uint64_t u, std::uint64_t v) {
  const auto spread = [](std::uint64_t a) {  // 21 bits into every other bit
    a &= 0x1fffff;
    a = (a | a << 16) & 0x0000ffff0000ffffULL;
    a = (a | a << 8) & 0x00ff00ff00ff00ffULL;
    a = (a | a << 4) & 0x0f0f0f0f0f0f0f0fULL;
    a = (a | a << 2) & 0x3333333333333333ULL;
    a = (a | a << 1) & 0x5555555555555555ULL;
    return a;
  };
  return (slab & 0x1fffff) << 42 | spread(u) | spread(v) << 1;
}

/// A bond's fields, in the order they travel.
// A particle's record at a list build: its id, order key and state (get_particle reads it back).
void put_particle(Bytes& b, const ParticleStore& p, std::size_t i, std::uint64_t key) {
  b.put(p.id[i]);
  b.put(key);
  b.put(p.position[i]);
  b.put(p.velocity[i]);
  b.put(p.angular_velocity[i]);
  b.put(p.force[i]);
  b.put(p.torque[i]);
  b.put(p.radius[i]);
  b.put(p.mass[i]);
  b.put(p.inv_mass[i]);
  b.put(p.inv_inertia[i]);
  b.put(static_cast<std::int64_t>(p.material[i]));
  b.put(p.flags[i]);
}

void get_particle(Reader& r, ParticleStore& q, std::vector<std::uint64_t>& key) {
  q.id.push_back(r.get<std::int64_t>());
  key.push_back(r.get<std::uint64_t>());
  q.position.push_back(r.vec());
  q.velocity.push_back(r.vec());
  q.angular_velocity.push_back(r.vec());
  q.force.push_back(r.vec());
  q.torque.push_back(r.vec());
  q.radius.push_back(r.get<double>());
  q.mass.push_back(r.get<double>());
  q.inv_mass.push_back(r.get<double>());
  q.inv_inertia.push_back(r.get<double>());
  q.material.push_back(static_cast<Index>(r.get<std::int64_t>()));
  q.flags.push_back(r.get<std::uint32_t>());
}

void put_bond(Bytes& b, const BondStore& s, std::size_t k) {
  for (double v : {s.radius[k], s.rest_length[k], s.kn[k], s.ks[k], s.normal_strength[k], s.shear_strength[k],
                   s.damping[k], s.normal_force[k], s.twist_moment[k], s.stress_ratio[k], s.break_time[k]})
    b.put(v);
  b.put(s.shear_force[k]);
  b.put(s.bend_moment[k]);
  b.put(s.broken[k]);
}
void get_bond(Reader& r, BondStore& s) {
  s.radius.push_back(r.get<double>());
  s.rest_length.push_back(r.get<double>());
  s.kn.push_back(r.get<double>());
  s.ks.push_back(r.get<double>());
  s.normal_strength.push_back(r.get<double>());
  s.shear_strength.push_back(r.get<double>());
  s.damping.push_back(r.get<double>());
  s.normal_force.push_back(r.get<double>());
  s.twist_moment.push_back(r.get<double>());
  s.stress_ratio.push_back(r.get<double>());
  s.break_time.push_back(r.get<double>());
  s.shear_force.push_back(r.vec());
  s.bend_moment.push_back(r.vec());
  s.broken.push_back(r.get<std::uint8_t>());
}

}  // namespace

bool Engine::partitioned() const { return dist_ && dist_->partitioned; }

namespace {
/// The most particles one rank may hold, as a multiple of its share, before the cuts are redone.
constexpr double rebalance_above = 1.1;
}  // namespace

std::vector<std::pair<Vec3, double>> Engine::gather_over_ranks(const std::vector<std::pair<Vec3, double>>& mine) const {
  std::vector<char> bytes;
  Bytes b{bytes};
  for (const auto& [x, r] : mine) {
    b.put(x);
    b.put(r);
  }
  const std::vector<std::vector<char>> in = dist_->comm->exchange(std::vector<std::vector<char>>(static_cast<std::size_t>(dist_->ranks), bytes));
  std::vector<std::pair<Vec3, double>> all;
  for (const auto& buffer : in) {  // in rank order: the same list on every rank
    Reader r{buffer};
    while (!r.done()) {
      const Vec3 x = r.vec();
      all.emplace_back(x, r.get<double>());
    }
  }
  return all;
}


void Engine::check_distributable() const {
  if (!dist_) return;
  const auto refuse = [](const std::string& what) {
    throw Error(what + " is not distributed over MPI ranks yet: run this simulation as one process (without mpirun)");
  };
  // (Built-in insertion adds its spheres on their owners: inserted_unprepared_.)
  if (dist_->partitioned && particles_.size() != prepared_particles_ + inserted_unprepared_)
    refuse("adding particles after the run has been split over the ranks");
}

void Engine::distribute(bool sort_due, const std::vector<std::uint8_t>& leaving) {
  ParticleStore& p = particles_;
  Distributed& d = *dist_;
  Communicator& comm = *d.comm;
  const std::size_t n = p.size(), hs = static_cast<std::size_t>(hist_), nw = walls_.size();
  // Before the first build every rank holds every particle (the scene made them on each); each
  // then sends a share of them, as if it owned it.
  // (A particle that leaves through a remove face or into a sink is not sent: it is gone.)
  const auto mine = [&](std::size_t i) {
    if (!leaving.empty() && leaving[i]) return false;
    return d.partitioned ? d.owner[i] == d.rank : static_cast<int>(i % static_cast<std::size_t>(d.ranks)) == d.rank;
  };
  if (d.key.size() != n) d.key.resize(n, 0);

  // The reach of the ghosts, and the grid of the keys, from all the ranks' particles.
  double extent[8] = {0.0, 0.0, -std::numeric_limits<double>::infinity(), 0, 0, 0, 0, 0};
  for (int a = 0; a < 6; ++a) extent[2 + a] = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (!mine(i)) continue;
    extent[0] = std::max(extent[0], p.radius[i]);
    for (int a = 0; a < 3; ++a) {
      extent[2 + a] = std::max(extent[2 + a], -p.position[i][a]);
      extent[5 + a] = std::max(extent[5 + a], p.position[i][a]);
    }
  }
  for (std::size_t b = 0; b < bonds_.size(); ++b)
    if (!bonds_.broken[b] && mine(static_cast<std::size_t>(bonds_.first[b])))
      extent[1] = std::max(extent[1], periodic_.nearest_image(p.position[static_cast<std::size_t>(bonds_.first[b])] -
                                                              p.position[static_cast<std::size_t>(bonds_.second[b])]).norm());
  comm.max(extent, 8);
  const double rmax = extent[0];
  d.halo = std::max(2.0 * rmax, extent[1]) + config_.skin;
  if (sort_due) {
    const Vec3 lo(-extent[2], -extent[3], -extent[4]), hi(extent[5], extent[6], extent[7]);
    const double cell = 2.0 * rmax + config_.skin;
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
    for (std::size_t i = 0; i < n; ++i) {
      if (!mine(i)) continue;
      std::uint64_t c[3];
      for (int a = 0; a < 3; ++a) {
        const double k = (p.position[i][a] - lo[a]) / cell;
        c[a] = k >= 0.0 && k < 2097151.0 ? static_cast<std::uint64_t>(k) : (k >= 2097151.0 ? 2097151 : 0);
      }
      d.key[i] = cell_key(c[axis], c[(axis + 1) % 3], c[(axis + 2) % 3]);
    }
  }
  // Cuts balanced by work (the particle and its pairs and bonds as first), at the first build, at
  // each re-sort, and when a rank holds more than 1.1 times its share of the particles (a heap
  // fed at one spot adds its spheres to the rank there).
  bool unbalanced = false;
  if (d.partitioned && !sort_due) {
    double count[2] = {0.0, 0.0};  // this rank's particles; the most on one rank
    for (std::size_t i = 0; i < n; ++i) count[0] += mine(i) ? 1.0 : 0.0;
    count[1] = count[0];
    comm.sum(count, 1);
    comm.max(count + 1, 1);
    unbalanced = count[1] > rebalance_above * count[0] / d.ranks;
  }
  if (!d.partitioned || sort_due || unbalanced) {
    const bool indexed = pair_forces_.first_start.size() == n + 1 && bond_forces_.first_start.size() == n + 1;
    std::vector<Vec3> points;
    std::vector<double> weights;
    for (std::size_t i = 0; i < n; ++i) {
      if (!mine(i)) continue;
      points.push_back(p.position[i]);
      weights.push_back(1.0 + (indexed ? static_cast<double>(pair_forces_.first_start[i + 1] - pair_forces_.first_start[i] +
                                                             bond_forces_.first_start[i + 1] - bond_forces_.first_start[i])
                                       : 0.0));
    }
    d.partition = bisect(comm, points, weights);
  }

  // The contacts with history and the bonds, each anchored at its particle of lower id.
  const auto live = [&](std::size_t k) {
    const double* h = &pair_history_[k * hs];
    return hs > 0 && std::any_of(h, h + hs, [](double v) { return v != 0.0; });
  };
  const auto anchor_of = [&](Index a, Index b) { return p.id[static_cast<std::size_t>(a)] < p.id[static_cast<std::size_t>(b)] ? a : b; };
  // By anchor (group_by_particle): particle i's are pairs_at[pair_start[i] .. pair_start[i + 1]).
  std::vector<std::size_t> pair_start, bond_start, pairs_at, bonds_at;
  {
    std::vector<std::size_t> live_pairs, slot;
    if (pair_history_.size() == neighbors_.first.size() * hs && hs > 0)
      for (std::size_t k = 0; k < neighbors_.first.size(); ++k)
        if (live(k)) live_pairs.push_back(k);
    std::vector<Index> anchor;
    for (std::size_t k : live_pairs) anchor.push_back(anchor_of(neighbors_.first[k], neighbors_.second[k]));
    group_by_particle(n, anchor, pair_start, &slot);
    pairs_at.resize(live_pairs.size());
    for (std::size_t j = 0; j < live_pairs.size(); ++j) pairs_at[slot[j]] = live_pairs[j];
    anchor.clear();
    for (std::size_t b = 0; b < bonds_.size(); ++b) anchor.push_back(anchor_of(bonds_.first[b], bonds_.second[b]));
    group_by_particle(n, anchor, bond_start, &slot);
    bonds_at.resize(bonds_.size());
    for (std::size_t b = 0; b < bonds_.size(); ++b) bonds_at[slot[b]] = b;
  }

  // Each particle's contacts with each tool (its owner's only: ghosts have none).
  std::vector<std::vector<std::int64_t>> tool_slot(tools_.size());
  for (std::size_t k = 0; k < tools_.size(); ++k) {
    tool_slot[k].assign(n, -1);
    const ToolCandidates& tc = tool_candidates_[k];
    for (std::size_t c = 0; c < tc.particle.size() && c < tc.state.size(); ++c)
      tool_slot[k][static_cast<std::size_t>(tc.particle[c])] = static_cast<std::int64_t>(c);
  }

  // Each particle this rank sends goes to its owner and to every rank within the halo of it.
  const double halo2 = d.halo * d.halo;
  std::vector<std::vector<char>> out(static_cast<std::size_t>(d.ranks));
  std::vector<int> dests;
  for (std::size_t i = 0; i < n; ++i) {
    if (!mine(i)) continue;
    const int owner = d.partition.owner(p.position[i]);
    dests.assign(1, owner);
    for (int q = 0; q < d.ranks; ++q)
      if (q != owner && d.partition.distance2(q, p.position[i], periodic_or_null()) < halo2) dests.push_back(q);
    for (int q : dests) {
      Bytes b{out[static_cast<std::size_t>(q)]};
      // A contact's or bond's other particle (by id) and whether i is its first.
      const auto put_partner = [&](const std::vector<Index>& first, const std::vector<Index>& second, std::size_t k) {
        const bool is_first = static_cast<std::size_t>(first[k]) == i;
        b.put(p.id[static_cast<std::size_t>(is_first ? second[k] : first[k])]);
        b.put(static_cast<std::uint8_t>(is_first));
      };
      b.put(static_cast<std::int32_t>(owner));
      b.put(static_cast<std::int32_t>(dests.size()));
      for (int r : dests) b.put(static_cast<std::int32_t>(r));
      put_particle(b, p, i, d.key[i]);  // (an owned particle's own flags)
      for (std::size_t w = 0; w < nw; ++w) b.put(wall_history_[w].data() + i * hs, hs);
      b.put(static_cast<std::int32_t>(pair_start[i + 1] - pair_start[i]));
      for (std::size_t s = pair_start[i]; s < pair_start[i + 1]; ++s) {
        put_partner(neighbors_.first, neighbors_.second, pairs_at[s]);
        b.put(&pair_history_[pairs_at[s] * hs], hs);
      }
      b.put(static_cast<std::int32_t>(bond_start[i + 1] - bond_start[i]));
      for (std::size_t s = bond_start[i]; s < bond_start[i + 1]; ++s) {
        put_partner(bonds_.first, bonds_.second, bonds_at[s]);
        put_bond(b, bonds_, bonds_at[s]);
      }
      for (std::size_t k = 0; k < tools_.size(); ++k) {  // to the owner only
        const std::int64_t c = q == owner ? tool_slot[k][i] : -1;
        const ToolContactState* st = c >= 0 ? &tool_candidates_[k].state[static_cast<std::size_t>(c)] : nullptr;
        const std::size_t contacts = st ? st->contacts.size() : 0;
        b.put(static_cast<std::int32_t>(contacts));
        for (std::size_t m = 0; m < contacts; ++m) {
          const MeshContact& mc = st->contacts[m];
          b.put(static_cast<std::int64_t>(mc.triangle));
          b.put(mc.feature);
          b.put(mc.point);
          b.put(mc.normal);
          b.put(mc.overlap);
          b.put(st->history.data() + m * hs, hs);
        }
      }
    }
  }
  const std::vector<std::vector<char>> in = comm.exchange(out);
  carried_tool_state_.assign(tools_.size(), {});

  // What this rank now holds, in the order of the records; then ordered by (key, id).
  ParticleStore q;
  q.next_id = p.next_id;
  std::vector<int> owner;
  std::vector<std::uint64_t> key;
  std::vector<std::vector<int>> ghost_ranks;
  std::vector<std::vector<double>> walls(nw);
  std::vector<CarriedLink> histories, bond_links;
  std::vector<double> history_values;
  BondStore received;
  for (const auto& buffer : in) {
    Reader r{buffer};
    while (!r.done()) {
      const int own = r.get<std::int32_t>();
      const int count = r.get<std::int32_t>();
      std::vector<int> ranks_of(static_cast<std::size_t>(count));
      for (int& x : ranks_of) x = r.get<std::int32_t>();
      owner.push_back(own);
      if (own == d.rank) ranks_of.erase(ranks_of.begin());  // the ranks that hold it as a ghost
      else ranks_of.clear();
      ghost_ranks.push_back(std::move(ranks_of));
      get_particle(r, q, key);
      if (own != d.rank) q.flags.back() |= ParticleStore::fixed | ParticleStore::ghost;
      for (std::size_t w = 0; w < nw; ++w) {
        walls[w].resize(walls[w].size() + hs);
        r.get(walls[w].data() + walls[w].size() - hs, hs);
      }
      const std::int64_t me = q.id.back();
      const int pairs = r.get<std::int32_t>();
      for (int k = 0; k < pairs; ++k) {
        const std::int64_t other = r.get<std::int64_t>();
        const bool first = r.get<std::uint8_t>() != 0;
        histories.push_back(CarriedLink{me, other, first, history_values.size()});
        history_values.resize(history_values.size() + hs);
        r.get(history_values.data() + history_values.size() - hs, hs);
      }
      const int bonds = r.get<std::int32_t>();
      for (int k = 0; k < bonds; ++k) {
        const std::int64_t other = r.get<std::int64_t>();
        const bool first = r.get<std::uint8_t>() != 0;
        bond_links.push_back(CarriedLink{me, other, first, received.radius.size()});
        get_bond(r, received);
      }
      for (std::size_t k = 0; k < tools_.size(); ++k) {
        const int contacts = r.get<std::int32_t>();
        if (contacts == 0) continue;
        ToolContactState& st = carried_tool_state_[k][me];
        st.contacts.resize(static_cast<std::size_t>(contacts));
        st.history.resize(static_cast<std::size_t>(contacts) * hs);
        for (int m = 0; m < contacts; ++m) {
          MeshContact& mc = st.contacts[static_cast<std::size_t>(m)];
          mc.triangle = static_cast<Index>(r.get<std::int64_t>());
          mc.feature = r.get<std::int64_t>();
          mc.point = r.vec();
          mc.normal = r.vec();
          mc.overlap = r.get<double>();
          r.get(st.history.data() + static_cast<std::size_t>(m) * hs, hs);
        }
      }
    }
  }
  add_bond_partners(q, owner, key, ghost_ranks, walls, bond_links);
  const std::size_t m = q.id.size();
  std::vector<Index> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](Index a, Index b) {
    const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
    return key[ua] != key[ub] ? key[ua] < key[ub] : q.id[ua] < q.id[ub];
  });
  q.permute(order);
  d.owner.resize(m);
  d.key.resize(m);
  std::vector<std::vector<int>> ghosts_of(m);
  for (std::size_t k = 0; k < m; ++k) {
    const auto from = static_cast<std::size_t>(order[k]);
    d.owner[k] = owner[from];
    d.key[k] = key[from];
    ghosts_of[k] = std::move(ghost_ranks[from]);
  }
  for (std::size_t w = 0; w < nw; ++w) {
    wall_history_[w].assign(m * hs, 0.0);
    for (std::size_t k = 0; k < m; ++k)
      std::copy_n(&walls[w][static_cast<std::size_t>(order[k]) * hs], hs, &wall_history_[w][k * hs]);
  }
  std::unordered_map<std::int64_t, Index> local;
  local.reserve(2 * m);
  for (std::size_t k = 0; k < m; ++k) local.emplace(q.id[k], static_cast<Index>(k));
  p = std::move(q);

  // Bonds whose two particles are both here, in the sender's orientation; renumber() then puts
  // them first < second (a re-sort may have turned a pair) and in order.
  std::vector<Index> first, second;
  std::vector<std::size_t> taken;
  for (const CarriedLink& c : bond_links) {
    const auto other = local.find(c.other);
    if (other == local.end()) continue;
    const Index a = local.at(c.anchor), o = other->second;
    first.push_back(c.anchor_first ? a : o);
    second.push_back(c.anchor_first ? o : a);
    taken.push_back(c.at);
  }
  BondStore& bonds = received;  // (its particles are set after keep(), which reorders them too)
  bonds.first.assign(bonds.radius.size(), 0);
  bonds.second.assign(bonds.radius.size(), 0);
  bonds.keep(taken);
  bonds.first = std::move(first);
  bonds.second = std::move(second);
  std::vector<Index> same(m);
  std::iota(same.begin(), same.end(), 0);
  bonds.renumber(same);
  bonds_ = std::move(bonds);

  // The carried contact history, by pair identity, for the list about to be built.
  carried_history_.clear();
  carried_values_.swap(history_values);
  for (const CarriedLink& c : histories)
    if (local.count(c.other))
      carried_history_.emplace(pair_key(c.anchor, c.other), CarriedHistory{c.anchor_first ? c.anchor : c.other, c.at});

  // The halo's lists, in local order on both sides.
  d.owned = 0;
  std::vector<std::vector<std::size_t>> send(static_cast<std::size_t>(d.ranks)), recv(static_cast<std::size_t>(d.ranks));
  for (std::size_t k = 0; k < m; ++k) {
    if (d.owner[k] == d.rank) {
      ++d.owned;
      for (int r : ghosts_of[k]) send[static_cast<std::size_t>(r)].push_back(k);
    } else {
      recv[static_cast<std::size_t>(d.owner[k])].push_back(k);
    }
  }
  d.send_to.clear();
  d.recv_from.clear();
  d.send_list.clear();
  d.recv_list.clear();
  for (int r = 0; r < d.ranks; ++r) {
    if (!send[static_cast<std::size_t>(r)].empty()) {
      d.send_to.push_back(r);
      d.send_list.push_back(std::move(send[static_cast<std::size_t>(r)]));
    }
    if (!recv[static_cast<std::size_t>(r)].empty()) {
      d.recv_from.push_back(r);
      d.recv_list.push_back(std::move(recv[static_cast<std::size_t>(r)]));
    }
  }
  d.send_buffer.resize(d.send_list.size());
  for (std::size_t k = 0; k < d.send_list.size(); ++k) d.send_buffer[k].resize(9 * d.send_list[k].size());
  d.recv_buffer.resize(d.recv_list.size());
  for (std::size_t k = 0; k < d.recv_list.size(); ++k) d.recv_buffer[k].resize(9 * d.recv_list[k].size());
  d.partitioned = true;
  stats_.ghosts = m - d.owned;
  // The particles now held are the prepared ones (prepare() is not due again for this).
  prepared_particles_ = m;
  inserted_unprepared_ = 0;
}

void Engine::add_bond_partners(ParticleStore& q, std::vector<int>& owner, std::vector<std::uint64_t>& key,
                               std::vector<std::vector<int>>& ghost_ranks, std::vector<std::vector<double>>& walls,
                               const std::vector<CarriedLink>& bond_links) {
  // A broken bond whose particles are farther apart than the halo would have both its particles
  // on no rank and be lost (one process keeps and draws it to the end). The rank that holds its
  // anchor asks for the other particle, and its owner sends it as a ghost: it then follows its
  // owner in the halo exchange like any ghost (it touches nothing here: it is too far).
  Distributed& d = *dist_;
  Communicator& comm = *d.comm;
  const std::size_t hs = static_cast<std::size_t>(hist_), nw = walls_.size();
  std::unordered_map<std::int64_t, std::size_t> held;
  held.reserve(2 * q.id.size());
  for (std::size_t k = 0; k < q.id.size(); ++k) held.emplace(q.id[k], k);
  std::vector<std::int64_t> missing;
  for (const CarriedLink& c : bond_links)
    if (!held.count(c.other)) missing.push_back(c.other);
  std::sort(missing.begin(), missing.end());
  missing.erase(std::unique(missing.begin(), missing.end()), missing.end());
  std::uint64_t any = missing.empty() ? 0 : 1;
  comm.sum(&any, 1);
  if (any == 0) return;  // (the common case: one sum a build)
  std::vector<char> asked;
  {
    Bytes b{asked};
    for (std::int64_t id : missing) b.put(id);
  }
  const std::vector<std::vector<char>> requests = comm.exchange(std::vector<std::vector<char>>(static_cast<std::size_t>(d.ranks), asked));
  std::vector<std::vector<char>> answers(static_cast<std::size_t>(d.ranks));
  for (int r = 0; r < d.ranks; ++r) {
    if (r == d.rank) continue;
    Reader in{requests[static_cast<std::size_t>(r)]};
    Bytes b{answers[static_cast<std::size_t>(r)]};
    while (!in.done()) {
      const auto id = in.get<std::int64_t>();
      const auto it = held.find(id);
      if (it == held.end() || owner[it->second] != d.rank) continue;  // not this rank's
      const std::size_t k = it->second;
      ghost_ranks[k].push_back(r);  // its halo sends it there from now on
      put_particle(b, q, k, key[k]);
    }
  }
  const std::vector<std::vector<char>> partners = comm.exchange(answers);
  for (int r = 0; r < d.ranks; ++r) {
    Reader in{partners[static_cast<std::size_t>(r)]};
    while (!in.done()) {
      get_particle(in, q, key);
      q.flags.back() |= ParticleStore::fixed | ParticleStore::ghost;
      owner.push_back(r);
      ghost_ranks.emplace_back();
      for (std::size_t w = 0; w < nw; ++w) walls[w].resize(walls[w].size() + hs, 0.0);  // (ghosts touch no wall here)
    }
  }
}

void Engine::rebuild_distributed(bool sort_due) {
  if (sort_due) ++stats_.sorts;
  // Wrapped into the periodic box, and what leaves counted over the ranks (domain.cpp).
  const std::vector<std::uint8_t> leaving = wrap_and_find_leaving();
  distribute(sort_due, leaving);
  ParticleStore& p = particles_;
  const std::size_t hs = static_cast<std::size_t>(hist_);
  neighbors_.build(p);
  // Pairs of two ghosts give forces to no particle of this rank.
  {
    std::size_t kept = 0;
    for (std::size_t k = 0; k < neighbors_.first.size(); ++k) {
      if (is_ghost(static_cast<std::size_t>(neighbors_.first[k])) && is_ghost(static_cast<std::size_t>(neighbors_.second[k])))
        continue;
      neighbors_.first[kept] = neighbors_.first[k];
      neighbors_.second[kept] = neighbors_.second[k];
      ++kept;
    }
    neighbors_.first.resize(kept);
    neighbors_.second.resize(kept);
  }
  pair_history_.assign(neighbors_.first.size() * hs, 0.0);
  pair_in_contact_.assign(neighbors_.first.size(), 0);
  if (hs > 0 && !carried_history_.empty())
    for (std::size_t k = 0; k < neighbors_.first.size(); ++k) {
      const std::int64_t a = p.id[static_cast<std::size_t>(neighbors_.first[k])];
      const auto it = carried_history_.find(pair_key(a, p.id[static_cast<std::size_t>(neighbors_.second[k])]));
      if (it == carried_history_.end()) continue;
      double* h = &pair_history_[k * hs];
      std::copy_n(&carried_values_[it->second.at], hs, h);
      if (it->second.first_id != a) law_->reverse_history(h);
      pair_in_contact_[k] = 1;
    }
  carried_history_.clear();
  carried_values_.clear();
}

}  // namespace firn::detail
