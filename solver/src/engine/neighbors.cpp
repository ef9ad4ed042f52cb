// List builds: the neighbour list, the wall and tool candidates, the contact history carried
// over, the per-particle index of the force entries, and the automatic skin.
#include "distributed.hpp"
#include "internal.hpp"

#include <algorithm>
#include <unordered_map>

namespace firn::detail {

double Engine::largest_travel() const {
  const ParticleStore& p = particles_;
  const std::vector<Vec3>& built_at = neighbors_.built_at();
  double far2 = 0.0;
  for (std::size_t i = 0; i < std::min(p.size(), built_at.size()); ++i)
    far2 = std::max(far2, (p.position[i] - built_at[i]).squaredNorm());
  double far = std::sqrt(far2);
  for (double travel : wall_travel_) far = std::max(far, travel);
  for (const ToolCandidates& tc : tool_candidates_) far = std::max(far, tc.travel);
  return far;
}

double Engine::choose_skin(bool rebuilding) const {
  const ParticleStore& p = particles_;
  const std::int64_t age = step_ - list_step_;
  if (!auto_skin_ || age <= 0 || (p.size() == 0 && !partitioned())) return 0.0;
  // (Over every rank: each takes the same decision.)
  const SkinInputs in = skin_inputs();
  if (in.particles == 0) return 0.0;
  const auto idle = static_cast<std::size_t>(in.listed - std::min(in.touching, in.listed));
  const double balanced = balanced_skin(config_.skin, static_cast<std::size_t>(in.particles), idle,
                                        in.travel / static_cast<double>(age));
  const double rmax = in.rmax;
  // Within its bounds, and short enough for the periodic axes (the limit wins over the least).
  const double most = std::min(auto_skin_most * rmax, periodic_skin_limit());
  const auto bounded = [&](double s) { return std::min(std::clamp(s, auto_skin_least * rmax, auto_skin_most * rmax), most); };
  if (rebuilding) return bounded(std::clamp(balanced, 0.25 * config_.skin, 2.0 * config_.skin));
  return balanced < 0.5 * config_.skin ? bounded(balanced) : 0.0;
}

void Engine::rebuild_neighbors(double new_skin) {
  const auto t0 = Clock::now();
  ParticleStore& p = particles_;
  // NaN positions always trigger a rebuild (NeighborList::moved_too_far), so this is where they show first.
  // (Checked against the skin of the list that is ending.)
  check_state();
  remember_good_state();
  if (new_skin > 0.0) config_.skin = neighbors_.skin = new_skin;
  list_step_ = step_;
  const std::size_t hs = static_cast<std::size_t>(hist_);
  std::vector<Index> new_index;  // new position of each particle when re-sorted; empty: unchanged
  if (dist_) {
    rebuild_distributed(config_.sort_every > 0 && neighbors_.builds() % static_cast<std::size_t>(config_.sort_every) == 0);
    finish_list_build(new_index, t0);
    return;
  }
  // The domain's work is done at list builds: between them a particle moves at most half the skin.
  const std::vector<std::uint8_t> leaving = wrap_and_find_leaving();
  const bool sort_due = config_.sort_every > 0 &&
                        neighbors_.builds() % static_cast<std::size_t>(config_.sort_every) == 0 && p.size() > 1;
  // Removing particles renumbers them as a re-sort does.
  const bool resort = sort_due || !leaving.empty();
  const auto live_history = [hs](const std::vector<double>& history, std::size_t k) {
    const double* h = &history[k * hs];
    return std::any_of(h, h + hs, [](double v) { return v != 0.0; });
  };
  // A re-sort renumbers the particles and the new list orders its pairs differently, so the history
  // of live contacts is remembered by particle identity. It can also reverse a pair (its second
  // particle now comes first), which the law's history must be told of.
  struct LiveContact {
    std::size_t slot;
    std::int64_t first_id;
  };
  std::unordered_map<std::uint64_t, LiveContact> live;
  if (hs > 0 && resort) {
    for (std::size_t k = 0; k < neighbors_.first.size(); ++k)
      if (live_history(pair_history_, k))
        live.emplace(pair_key(p.id[neighbors_.first[k]], p.id[neighbors_.second[k]]),
                     LiveContact{k, p.id[neighbors_.first[k]]});
  }
  std::vector<double> old_history;
  old_history.swap(pair_history_);
  std::vector<Index> old_first, old_second;  // the list that ends (without a re-sort: merged below)
  old_first.swap(neighbors_.first);
  old_second.swap(neighbors_.second);

  if (resort) {
    const std::size_t before = p.size();
    std::vector<Index> order;
    if (sort_due) {
      const double rmax = *std::max_element(p.radius.begin(), p.radius.end());
      order = NeighborList::locality_order(p, 2.0 * rmax + config_.skin);
      ++stats_.sorts;
    } else {
      order.resize(before);
      std::iota(order.begin(), order.end(), 0);
    }
    if (!leaving.empty())
      std::erase_if(order, [&](Index i) { return leaving[static_cast<std::size_t>(i)] != 0; });
    for (auto& wh : wall_history_) wh.resize(before * hs, 0.0);  // particles added since the last build: zero history
    p.permute(order);
    new_index.assign(before, -1);  // -1: removed
    for (std::size_t k = 0; k < order.size(); ++k) new_index[static_cast<std::size_t>(order[k])] = static_cast<Index>(k);
    if (bonds_.size() > 0) bonds_.renumber(new_index);
    for (auto& wh : wall_history_) {
      std::vector<double> moved(order.size() * hs);
      for (std::size_t k = 0; k < order.size(); ++k)
        std::copy_n(&wh[static_cast<std::size_t>(order[k]) * hs], hs, &moved[k * hs]);
      wh.swap(moved);
    }
    if (!leaving.empty()) {
      // What was counted as prepared is what is left of it (prepare() is not due again for this).
      prepared_particles_ -= std::min(prepared_particles_, before - order.size());
    }
  }
  neighbors_.build(p);
  pair_history_.assign(neighbors_.first.size() * hs, 0.0);
  // A pair is flagged in contact when it carries history over, so the flag says when to clear it.
  pair_in_contact_.assign(neighbors_.first.size(), 0);
  const auto carry = [&](std::size_t k, std::size_t old_k, bool reversed) {
    double* h = &pair_history_[k * hs];
    std::copy_n(&old_history[old_k * hs], hs, h);
    if (reversed) law_->reverse_history(h);
    pair_in_contact_[k] = 1;
  };
  if (!live.empty()) {
    for (std::size_t k = 0; k < neighbors_.first.size(); ++k) {
      auto it = live.find(pair_key(p.id[neighbors_.first[k]], p.id[neighbors_.second[k]]));
      if (it != live.end()) carry(k, it->second.slot, p.id[neighbors_.first[k]] != it->second.first_id);
    }
  } else if (hs > 0 && !resort) {
    // The same particle numbers, both lists sorted by (first, second): one pass over the two finds
    // every pair the old list also held (particles added since are numbered after all the others).
    std::size_t old_k = 0;
    const auto before = [](Index a1, Index a2, Index b1, Index b2) { return a1 < b1 || (a1 == b1 && a2 < b2); };
    for (std::size_t k = 0; k < neighbors_.first.size() && old_k < old_first.size(); ++k) {
      const Index i = neighbors_.first[k], j = neighbors_.second[k];
      while (old_k < old_first.size() && before(old_first[old_k], old_second[old_k], i, j)) ++old_k;
      if (old_k < old_first.size() && old_first[old_k] == i && old_second[old_k] == j &&
          live_history(old_history, old_k))
        carry(k, old_k, false);
    }
  }
  finish_list_build(new_index, t0);
}

void Engine::finish_list_build(const std::vector<Index>& new_index, Clock::time_point t0) {
  const ParticleStore& p = particles_;
  const std::size_t hs = static_cast<std::size_t>(hist_);
  for (auto& wh : wall_history_) wh.resize(p.size() * hs, 0.0);  // particles may have been added
  candidate_wall_.clear();
  candidate_particle_.clear();
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!is_ghost(i) && walls_[w].hit(p.position[i], p.radius[i] + config_.skin)) {  // a ghost's is its owner's
        candidate_wall_.push_back(static_cast<Index>(w));
        candidate_particle_.push_back(static_cast<Index>(i));
      }
  }
  index_by_particle();
  wall_travel_.assign(walls_.size(), 0.0);
  find_tool_candidates(new_index);
  ++stats_.rebuilds;
  stats_.pairs_listed = neighbors_.first.size();
  stats_.neighbor += seconds_since(t0);
}

void Engine::ForcesByParticle::index(std::size_t particles, const std::vector<Index>& first,
                                         const std::vector<Index>& second) {
  group_by_particle(particles, first, first_start);
  group_by_particle(particles, second, second_start, &second_slot);
  const ForceOnParticle zero{Vec3::Zero(), Vec3::Zero()};
  on_second.assign(second.size(), zero);
}

void Engine::index_by_particle() {
  // Both lists are sorted by first, so a particle's entries as first are a contiguous range.
  pair_forces_.index(particles_.size(), neighbors_.first, neighbors_.second);
  bond_forces_.index(particles_.size(), bonds_.first, bonds_.second);
  std::vector<std::size_t> slot_of_candidate;
  group_by_particle(particles_.size(), candidate_particle_, candidate_start_, &slot_of_candidate);
  candidate_result_.assign(candidate_particle_.size(), ContactResult{});
  candidate_of_slot_.resize(slot_of_candidate.size());
  for (std::size_t k = 0; k < slot_of_candidate.size(); ++k) candidate_of_slot_[slot_of_candidate[k]] = k;
  split_into_chunks();
}

}  // namespace firn::detail
