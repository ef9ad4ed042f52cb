// The tools: candidates at list builds, each step's contact search and history matching, the
// law on the contacts, their forces on the particles and the tools' reactions.
#include "../parallel/exact_sum.hpp"
#include "distributed.hpp"
#include "internal.hpp"

#include <span>

namespace firn::detail {

void Engine::find_tool_candidates(const std::vector<Index>& new_index) {
  const ParticleStore& p = particles_;
  const std::size_t n = p.size();
  std::size_t listed = 0;
  for (std::size_t t = 0; t < tools_.size(); ++t) {
    const Tool& tool = tools_[t];
    ToolCandidates& old = tool_candidates_[t];
    // Where each particle's contact state was, in the new particle order.
    std::vector<std::int64_t> slot(n, -1);
    for (std::size_t c = 0; c < old.particle.size() && !dist_; ++c) {  // (distributed: carried by id)
      if (old.state[c].contacts.empty()) continue;
      auto i = static_cast<std::size_t>(old.particle[c]);
      if (!new_index.empty()) i = static_cast<std::size_t>(new_index[i]);
      if (i < n) slot[i] = static_cast<std::int64_t>(c);
    }
    ToolCandidates fresh;
    fresh.start.push_back(0);
    // The tool's bounding box in the world, grown by the reach: most particles skip the grid.
    const Vec3 lo = tool.mesh.lower(), hi = tool.mesh.upper();
    const Vec3 centre_body = 0.5 * (lo + hi);
    const double half_diagonal = 0.5 * (hi - lo).norm();
    const Vec3 centre = tool.to_world(centre_body);
    std::vector<Index> near;
    for (std::size_t i = 0; i < n; ++i) {
      if (is_ghost(i)) continue;  // its owner's contacts
      const double reach = p.radius[i] + config_.skin;
      if ((p.position[i] - centre).squaredNorm() > (half_diagonal + reach) * (half_diagonal + reach)) continue;
      near.clear();
      tool.mesh.triangles_near(tool.to_body(p.position[i]), reach, near);
      if (near.empty()) continue;
      fresh.particle.push_back(static_cast<Index>(i));
      fresh.triangle.insert(fresh.triangle.end(), near.begin(), near.end());
      for (Index t : near) fresh.bounds.push_back(tool.mesh.bounding_sphere(static_cast<std::size_t>(t)));
      fresh.start.push_back(fresh.triangle.size());
      fresh.state.emplace_back();
      if (slot[i] >= 0) fresh.state.back() = std::move(old.state[static_cast<std::size_t>(slot[i])]);
      if (dist_ && t < carried_tool_state_.size()) {
        const auto it = carried_tool_state_[t].find(p.id[i]);
        if (it != carried_tool_state_[t].end()) fresh.state.back() = std::move(it->second);
      }
    }
    listed += fresh.triangle.size();
    tool_candidates_[t] = std::move(fresh);
  }
  carried_tool_state_.clear();
  stats_.tool_candidates = listed;
}

void Engine::compute_tool_contacts() {
  const auto t0 = Clock::now();
  std::size_t candidates = 0;
  for (const ToolCandidates& tc : tool_candidates_) candidates += tc.particle.size();
#pragma omp parallel num_threads(threads_) if (candidates >= parallel_tool_candidates)
  tool_pass_in_team();
  stats_.tools += seconds_since(t0);
}

void Engine::tool_pass_in_team() {
  ParticleStore& p = particles_;
  const std::size_t hs = static_cast<std::size_t>(hist_);
  const int t = thread_id();
  const int team = static_cast<int>(team_size());
  TeamBarrier& barrier = queues_->barrier;
  // Whether the threads share the law's contacts, from the last pass's count: every thread reads it
  // before thread 0 gathers this pass's (and the split does not change the results).
  const bool share_law = tool_contacts_.size() >= parallel_tool_contacts;
  // Geometry and history matching, per candidate particle: each writes only its own state (and
  // reads the positions alone, so in Engine::advance this overlaps the sums).
  for (std::size_t k = 0; k < tools_.size(); ++k) {
    const Tool& tool = tools_[k];
    ToolCandidates& tc = tool_candidates_[k];
    const std::size_t ncand = tc.particle.size();
#pragma omp for schedule(dynamic, 64) nowait
    for (std::size_t c = 0; c < ncand; ++c) {
      const auto i = static_cast<std::size_t>(tc.particle[c]);
      ToolContactState& st = tc.state[c];
      thread_local std::vector<MeshContact> found;
      thread_local std::vector<double> history;
      thread_local std::vector<char> taken;
      found.clear();
      const std::span<const Index> candidates(tc.triangle.data() + tc.start[c], tc.start[c + 1] - tc.start[c]);
      sphere_mesh_contacts(tool.mesh, tool.to_body(p.position[i]), p.radius[i], candidates, found,
                           tc.bounds.data() + tc.start[c]);
      if (found.empty() && st.contacts.empty()) continue;
      // Carry each contact's history: same feature, else the old contact with the
      // nearest normal (the contact slid onto a neighbouring triangle).
      history.assign(found.size() * hs, 0.0);
      taken.assign(st.contacts.size(), 0);
      for (std::size_t q = 0; q < found.size() && hs > 0; ++q) {
        std::int64_t match = -1;
        for (std::size_t o = 0; o < st.contacts.size(); ++o)
          if (!taken[o] && st.contacts[o].feature == found[q].feature) match = static_cast<std::int64_t>(o);
        if (match < 0) {
          double best = 0.8;  // within about 37 degrees
          for (std::size_t o = 0; o < st.contacts.size(); ++o) {
            const double cosine = st.contacts[o].normal.dot(found[q].normal);
            if (!taken[o] && cosine > best) {
              best = cosine;
              match = static_cast<std::int64_t>(o);
            }
          }
        }
        if (match >= 0) {
          taken[static_cast<std::size_t>(match)] = 1;
          std::copy_n(&st.history[static_cast<std::size_t>(match) * hs], hs, &history[q * hs]);
        }
      }
      st.contacts.assign(found.begin(), found.end());
      st.history.assign(history.begin(), history.end());
    }
  }
  barrier.wait(team);  // the searches done (and in Engine::advance every particle's forces summed)
  // Gather in a fixed order (tool, particle, contact): the sums do not depend on threads.
  if (t == 0) {
    tool_contacts_.clear();
    for (std::size_t k = 0; k < tools_.size(); ++k) {
      const Tool& tool = tools_[k];
      ToolCandidates& tc = tool_candidates_[k];
      const Eigen::Matrix3d rotation = tool.orientation.toRotationMatrix();
      for (std::size_t c = 0; c < tc.particle.size(); ++c) {
        ToolContactState& st = tc.state[c];
        const Index i = tc.particle[c];
        for (std::size_t q = 0; q < st.contacts.size(); ++q) {
          const MeshContact& mc = st.contacts[q];
          tool_contacts_.push_back(WallContact{i, rotation * mc.normal, mc.overlap,
                                               tool.surface_velocity(tool.to_world(mc.point)),
                                               materials_.pair_index(p.material[i], tool.material),
                                               hs > 0 ? &st.history[q * hs] : nullptr});
        }
      }
    }
    tool_results_.resize(tool_contacts_.size());
  }
  // The contact law, one block per thread (its virtual call once per block) where there are
  // enough contacts to be worth sharing, else thread 0's at once.
  if (share_law) barrier.wait(team);
  const std::size_t sharers = share_law ? static_cast<std::size_t>(team) : 1;
  if (static_cast<std::size_t>(t) < sharers) {
    const std::size_t count = tool_contacts_.size();
    const std::size_t begin = count * static_cast<std::size_t>(t) / sharers;
    const std::size_t end = count * (static_cast<std::size_t>(t) + 1) / sharers;
    WallBlock block{&particles_, tool_contacts_.data() + begin, end - begin, tool_results_.data() + begin,
                    config_.timestep};
    if (block.count > 0) law_->wall_contacts(block);
  }
  if (share_law) barrier.wait(team);
  if (t == 0) {
    for (auto& tool : tools_) {
      tool.force.setZero();
      tool.torque.setZero();
      if (tool.track_triangle_forces && tool.triangle_force_sum.size() != tool.mesh.triangle_count())
        tool.reset_triangle_forces();
    }
    // Walk the contacts again in gather order to find each one's triangle.
    std::size_t q = 0;
    tool_terms_.clear();  // a distributed run's: (tool, force, torque) of each contact, summed over the ranks
    for (std::size_t k = 0; k < tools_.size(); ++k) {
      Tool& tool = tools_[k];
      const ToolCandidates& tc = tool_candidates_[k];
      const Vec3 pivot = tool.pivot();
      for (std::size_t c = 0; c < tc.particle.size(); ++c) {
        for (const MeshContact& mc : tc.state[c].contacts) {
          const WallContact& wc = tool_contacts_[q];
          const ContactResult& res = tool_results_[q];
          ++q;
          const auto i = static_cast<std::size_t>(wc.particle);
          p.force[i] += res.force;
          p.torque[i] += res.rolling_torque;
          // On the tool: -force at the contact point, and minus the rolling part of i's torque.
          const double lever = p.radius[i] - wc.overlap;
          const Vec3 rolling = res.rolling_torque + lever * wc.normal.cross(res.force);
          const Vec3 point = p.position[i] - lever * wc.normal;
          const Vec3 torque = (point - pivot).cross(res.force) + rolling;
          tool.force -= res.force;
          tool.torque -= torque;
          if (partitioned()) tool_terms_.push_back(ToolTerm{k, -res.force, -torque});
          if (tool.track_triangle_forces) tool.triangle_force_sum[static_cast<std::size_t>(mc.triangle)] -= res.force;
        }
      }
    }
    if (partitioned()) {
      // Exact sums (parallel/exact_sum.hpp): the same bits at any rank count, so a servo steers alike.
      std::vector<double> sums(6 * tools_.size());
      exact_sums(*dist_->comm, sums.size(), [&](auto add) {
        for (const ToolTerm& term : tool_terms_)
          for (int a = 0; a < 3; ++a) {
            add(6 * term.tool + static_cast<std::size_t>(a), term.force[a]);
            add(6 * term.tool + 3 + static_cast<std::size_t>(a), term.torque[a]);
          }
      }, sums.data());
      for (std::size_t k = 0; k < tools_.size(); ++k) {
        tools_[k].force = Vec3(sums[6 * k], sums[6 * k + 1], sums[6 * k + 2]);
        tools_[k].torque = Vec3(sums[6 * k + 3], sums[6 * k + 4], sums[6 * k + 5]);
      }
    }
    for (auto& tool : tools_) {
      tool.force_sum += tool.force;
      tool.torque_sum += tool.torque;
      ++tool.summed_steps;
      if (tool.track_triangle_forces) ++tool.triangle_steps;
    }
    stats_.tool_touching = tool_contacts_.size();
  }
  barrier.wait(team);
}

}  // namespace firn::detail
