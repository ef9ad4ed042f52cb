#include <firn/simulation.hpp>

#include "chunk_queue.hpp"
#include "team_barrier.hpp"
#include "particle_passes.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <type_traits>
#include <unordered_map>

#ifdef FIRN_WITH_OPENMP
#include <omp.h>
#endif

namespace firn {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_between(Clock::time_point t0, Clock::time_point t1) { return std::chrono::duration<double>(t1 - t0).count(); }
double seconds_since(Clock::time_point t0) { return seconds_between(t0, Clock::now()); }

/// Groups items by the particle each belongs to: particle i's slots are start[i] .. start[i + 1],
/// and (when asked) item k's slot is slot[k], each particle's items kept in item order.
void group_by_particle(std::size_t particles, const std::vector<Index>& owner, std::vector<std::size_t>& start,
                       std::vector<std::size_t>* slot = nullptr) {
  start.assign(particles + 1, 0);
  for (Index i : owner) ++start[static_cast<std::size_t>(i) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  if (!slot) return;
  slot->resize(owner.size());
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < owner.size(); ++k) (*slot)[k] = fill[static_cast<std::size_t>(owner[k])]++;
}

int thread_count() {
#ifdef FIRN_WITH_OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}
int thread_id() {
#ifdef FIRN_WITH_OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

/// Threads in the calling parallel region (1 outside one).
std::size_t team_size() {
#ifdef FIRN_WITH_OPENMP
  return static_cast<std::size_t>(omp_get_num_threads());
#else
  return 1;
#endif
}

// The passes of a step are cut into chunks of a fixed size, shared by the threads through a
// ChunkQueue each (chunk_queue.hpp): since the chunks do not depend on the number of threads,
// neither do the results. The particle passes (drift, pairs and bonds as first, sums) share one
// set of chunks, so a thread that does a particle's pairs also drifts it and sums its forces:
// its data stay in that thread's caches (chunks of pairs cut apart from chunks of particles had 4 %
// of the particles change thread between passes, each a transfer between cores: docs/benchmarks.md).
constexpr std::size_t work_per_chunk = 1024;  // listed pairs + bonds + particles
// Below these sizes a loop runs on one thread: waking the others for a parallel region costs tens
// of microseconds on a virtual machine, more than the loop (the tool pass and the kick after a
// rebuild, outside Simulation::advance's region), and sharing the law's tool contacts costs a
// block's setup per thread.
constexpr std::size_t parallel_tool_candidates = 256;  // spheres near a tool: the mesh searches
constexpr std::size_t parallel_tool_contacts = 4096;   // the contact law on them
constexpr std::size_t parallel_kick_particles = 32768; // the second half kick
// The automatic skin (config skin 0), in units of the largest radius: where it starts (no motion
// seen yet), and its bounds. Below the least, rebuilds would come too often for a model of their
// cost to hold. The most is the start, the skin every scene had before it was automatic: a larger
// one would also let a sphere jump farther in one step before check_state stops the run.
constexpr double auto_skin_start = 0.3, auto_skin_least = 0.02, auto_skin_most = auto_skin_start;
// How often (in steps, a multiple of energy_sample_every) a list that has lasted is reviewed for a
// smaller skin: a packing at rest lists pairs it will not touch for thousands of steps.
constexpr std::int64_t skin_review_every = 1000;

std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  if (a > b) std::swap(a, b);
  return static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint64_t>(b);
}

}  // namespace

Simulation::Simulation(SimulationConfig config) : config_(std::move(config)) {
  if (config_.timestep_fraction < 0.0 || !std::isfinite(config_.timestep_fraction))
    throw Error("timestep_fraction must be >= 0, got " + std::to_string(config_.timestep_fraction));
  if (config_.timestep_fraction > 1.0 && !config_.unsafe_timestep)
    throw Error("timestep_fraction " + std::to_string(config_.timestep_fraction) +
                " is above the critical step (1): the run would be unstable; set unsafe_timestep = true to force it");
  timestep_fixed_ = config_.timestep_fraction == 0.0;
  if (timestep_fixed_ && (!(config_.timestep > 0.0) || !std::isfinite(config_.timestep)))
    throw Error("timestep must be > 0 s, got " + std::to_string(config_.timestep));
  if (!config_.gravity.allFinite()) throw Error("gravity is not finite");
  if (config_.skin < 0.0) throw Error("skin must be >= 0 m");
  threads_ = config_.threads > 0 ? config_.threads : thread_count();
  neighbors_.threads = threads_;
  wall_scratch_.resize(static_cast<std::size_t>(std::max(threads_, 1)));
  queues_ = std::make_unique<PassQueues>();
}

Simulation::~Simulation() = default;

/// The chunk queues of a step's passes (drift, then the force pass's pairs, bonds and walls, and its sums).
struct Simulation::PassQueues {
  ChunkQueue drift, pairs;
  ChunkQueue sums[2];  ///< alternate steps' (Simulation::advance sets one up while the threads may still use the other)
  ChunkQueue kick;     ///< a step with tools: the second half kick after the tool pass, and the next drift
  TeamBarrier barrier;  ///< between the passes of advance()'s steps (it remembers when the cores were wanted)
  /// A step without tools has no barrier between its pairs and its sums: a chunk's sums wait
  /// only for the pairs of the chunks that write its entries or read its particles (its
  /// `writers`), each marked done with the step's stamp.
  struct alignas(64) Stamp {
    std::atomic<std::uint64_t> value{0};
  };
  std::unique_ptr<Stamp[]> pairs_done;
  std::size_t stamps = 0;
  std::uint64_t next_stamp = 1;  ///< the stamp of advance()'s next step (thread 0 counts)
  alignas(64) std::atomic<int> threads_past_pairs{0};  ///< threads whose pairs (and counts) are done
};

void Simulation::split_into_chunks() {
  const std::size_t n = particles_.size();
  const auto& pairs = pair_forces_.first_start;
  const auto& bonds = bond_forces_.first_start;
  const bool indexed = pairs.size() == n + 1 && bonds.size() == n + 1;
  // The work of particles [0, i): their pairs and bonds as first, and themselves.
  const auto work_before = [&](std::size_t i) { return i + (indexed ? pairs[i] + bonds[i] : 0); };
  const std::size_t total = work_before(n);
  const std::size_t chunks = std::max<std::size_t>(1, (total + work_per_chunk - 1) / work_per_chunk);
  chunk_start_.assign(1, 0);
  for (std::size_t c = 1; c < chunks; ++c) {
    std::size_t lo = chunk_start_.back(), hi = n;  // the first particle with work_before >= total c / chunks
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (work_before(mid) < total * c / chunks) lo = mid + 1; else hi = mid;
    }
    chunk_start_.push_back(lo);
  }
  chunk_start_.push_back(n);
  // Chunk c's writers: the chunks whose pairs or bonds have a second particle in c (they write its
  // entries and read its positions and velocities) are among chunk_writers_from_[c] .. c, since a
  // pair's first particle comes before its second.
  const std::size_t count = chunk_start_.size() - 1;
  chunk_writers_from_.resize(count);
  std::vector<std::size_t> chunk_of(n);
  for (std::size_t c = 0; c < count; ++c) {
    chunk_writers_from_[c] = c;
    std::fill(chunk_of.begin() + static_cast<std::ptrdiff_t>(chunk_start_[c]),
              chunk_of.begin() + static_cast<std::ptrdiff_t>(chunk_start_[c + 1]), c);
  }
  const auto note_writers = [&](const std::vector<Index>& first, const std::vector<Index>& second) {
    for (std::size_t k = 0; k < first.size(); ++k) {
      std::size_t& from = chunk_writers_from_[chunk_of[static_cast<std::size_t>(second[k])]];
      from = std::min(from, chunk_of[static_cast<std::size_t>(first[k])]);
    }
  };
  if (indexed) {
    note_writers(neighbors_.first, neighbors_.second);
    note_writers(bonds_.first, bonds_.second);
  } else {
    chunk_writers_from_.assign(count, 0);  // not indexed yet: every chunk before
  }
  if (queues_->stamps != count) {
    queues_->pairs_done = std::make_unique<PassQueues::Stamp[]>(count);
    queues_->stamps = count;
  }
}

void Simulation::share_force_pass() {
  chunk_wall_force_.resize((chunk_start_.size() - 1) * walls_.size());
  queues_->pairs.reset(chunk_start_.size() - 1, threads_);
  queues_->sums[0].reset(chunk_start_.size() - 1, threads_);
}

int Simulation::threads() const { return threads_; }

void Simulation::set_contact_law(std::unique_ptr<ContactLaw> law) {
  law_ = std::move(law);
  prepared_ = false;
  law_ready_ = false;
}

void Simulation::set_bond_law(std::unique_ptr<BondLaw> law) { bond_law_ = std::move(law); }

std::size_t Simulation::add_bonds(const std::vector<Index>& group, double distance, const BondParameters& parameters) {
  parameters.validate();
  const ParticleStore& p = particles_;
  if (group.empty() || !(distance > 0)) return 0;
  std::vector<char> member(p.size(), 0);
  for (Index i : group) member.at(static_cast<std::size_t>(i)) = 1;
  double rmin = std::numeric_limits<double>::infinity();
  for (Index i : group) rmin = std::min(rmin, p.radius[static_cast<std::size_t>(i)]);
  // A list with skin = distance - 2 rmin holds every pair closer than `distance`.
  NeighborList candidates;
  candidates.skin = std::max(0.0, distance - 2.0 * rmin);
  candidates.build(p);
  std::size_t made = 0;
  for (std::size_t k = 0; k < candidates.first.size(); ++k) {
    const Index i = candidates.first[k], j = candidates.second[k];
    if (!member[static_cast<std::size_t>(i)] || !member[static_cast<std::size_t>(j)]) continue;
    const double length = (p.position[i] - p.position[j]).norm();
    if (length >= distance) continue;
    bonds_.add(i, j, length, std::min(p.radius[i], p.radius[j]), parameters);
    ++made;
  }
  // Keep the store ordered by first particle (threads take slices of it).
  std::vector<Index> identity(p.size());
  std::iota(identity.begin(), identity.end(), 0);
  bonds_.renumber(identity);
  prepared_ = false;
  return made;
}

std::vector<int> Simulation::intact_bond_count() const {
  std::vector<int> count(particles_.size(), 0);
  for (std::size_t b = 0; b < bonds_.size(); ++b)
    if (!bonds_.broken[b]) {
      ++count[static_cast<std::size_t>(bonds_.first[b])];
      ++count[static_cast<std::size_t>(bonds_.second[b])];
    }
  return count;
}

Index Simulation::add_wall(Wall wall) {
  if (wall.kind == Wall::Kind::plane) {
    if (!(wall.plane.normal.norm() > 0)) throw Error("wall '" + wall.name + "': normal must not be zero");
    wall.plane.normal.normalize();
    wall.plane.axis_u -= wall.plane.axis_u.dot(wall.plane.normal) * wall.plane.normal;
    if (wall.plane.half_u > 0 && !(wall.plane.axis_u.norm() > 0))
      throw Error("wall '" + wall.name + "': axis_u must not be parallel to the normal");
    if (wall.plane.axis_u.norm() > 0) wall.plane.axis_u.normalize();
  } else {
    if (!(wall.cylinder.axis.norm() > 0)) throw Error("wall '" + wall.name + "': axis must not be zero");
    if (!(wall.cylinder.radius > 0)) throw Error("wall '" + wall.name + "': radius must be > 0");
    wall.cylinder.axis.normalize();
  }
  walls_.push_back(std::move(wall));
  prepared_ = false;
  return static_cast<Index>(walls_.size() - 1);
}

Index Simulation::add_tool(Tool tool) {
  if (tool.name.empty()) tool.name = "tool " + std::to_string(tools_.size() + 1);
  if (tool.mesh.triangle_count() == 0) throw Error("tool '" + tool.name + "' has no triangles");
  if (!tool.position.allFinite() || !tool.orientation.coeffs().allFinite())
    throw Error("tool '" + tool.name + "': its placement is not finite");
  tool.orientation.normalize();
  tools_.push_back(std::move(tool));
  prepared_ = false;
  return static_cast<Index>(tools_.size() - 1);
}

double Simulation::timestep() {
  if (timestep_fixed_) return config_.timestep;
  if (law_ && !law_ready_) {  // the contact limit needs the law's material tables
    law_->prepare(materials_);
    law_ready_ = true;
  }
  const TimeStepReport r = time_step_report();
  if (!std::isfinite(r.critical))
    throw Error("timestep_fraction: the critical step is not known yet (" + r.limited_by +
                "): add the particles and bonds before the first call that needs the time step");
  config_.timestep = config_.timestep_fraction * r.critical;
  timestep_fixed_ = true;
  return config_.timestep;
}

TimeStepReport Simulation::time_step_report() const {
  TimeStepReport r;
  r.chosen = timestep_fixed_ ? config_.timestep : 0.0;
  const double inf = std::numeric_limits<double>::infinity();
  r.rayleigh = inf;
  r.contact = inf;
  const ParticleStore& p = particles_;
  if (p.size() == 0) {
    r.critical = inf;
    r.limited_by = "nothing (no particles)";
    return r;
  }
  // Smallest particle of each material in use: it has the shortest Rayleigh step and contact.
  const std::size_t nmat = materials_.size();
  std::vector<double> rmin(nmat, inf);
  for (std::size_t i = 0; i < p.size(); ++i) {
    auto& m = rmin[static_cast<std::size_t>(p.material[i])];
    m = std::min(m, p.radius[i]);
  }
  double speed = config_.expected_speed;
  if (speed <= 0.0) {
    // Derived: the fastest particle or wall now, or a free fall over the packing's height.
    double lo = inf, hi = -inf;
    const double g = config_.gravity.norm();
    const Vec3 down = g > 0 ? Vec3(config_.gravity / g) : Vec3::UnitZ();
    for (const auto& x : p.position) {
      lo = std::min(lo, x.dot(down));
      hi = std::max(hi, x.dot(down));
    }
    speed = std::max(max_speed(), std::sqrt(2.0 * g * (hi - lo)));
    for (const auto& w : walls_) speed = std::max(speed, w.velocity.norm());
    for (const auto& t : tools_) speed = std::max(speed, t.top_speed(time_));
    speed = std::max(speed, 0.01);
  }
  r.speed = speed;
  for (std::size_t a = 0; a < nmat; ++a) {
    if (rmin[a] == inf) continue;
    const Material& ma = materials_[static_cast<Index>(a)];
    r.rayleigh = std::min(r.rayleigh, rayleigh_time_step(ma, rmin[a]));
    if (!law_ready_) continue;
    const double mass = ma.density * 4.0 / 3.0 * pi * std::pow(rmin[a], 3);
    for (std::size_t b = 0; b < nmat; ++b) {
      if (rmin[b] == inf) continue;
      const double mb = materials_[static_cast<Index>(b)].density * 4.0 / 3.0 * pi * std::pow(rmin[b], 3);
      const double reff = rmin[a] * rmin[b] / (rmin[a] + rmin[b]);
      const double meff = mass * mb / (mass + mb);
      r.contact = std::min(r.contact, contact_stability_limit(law_->contact_duration(
                                          materials_.pair_index(static_cast<Index>(a), static_cast<Index>(b)), reff,
                                          meff, speed)));
    }
    auto against_body = [&](Index material) {
      r.contact = std::min(r.contact, contact_stability_limit(law_->contact_duration(
                                          materials_.pair_index(static_cast<Index>(a), material), rmin[a], mass, speed)));
    };
    for (const auto& w : walls_) against_body(w.material);
    for (const auto& t : tools_) against_body(t.material);
  }
  // Bonds: the largest w^2 of M^-1/2 K M^-1/2 (K the linearised bond springs) is at
  // most the largest row sum of the norms of its 3x3 blocks (block Gershgorin). Per
  // particle, a translation row and a rotation row; a, the lever of the contact point.
  r.bond = inf;
  if (bonds_.size() > 0) {
    std::vector<double> row_t(p.size(), 0.0), row_r(p.size(), 0.0);
    for (std::size_t b = 0; b < bonds_.size(); ++b) {
      if (bonds_.broken[b]) continue;
      const std::size_t i = static_cast<std::size_t>(bonds_.first[b]), j = static_cast<std::size_t>(bonds_.second[b]);
      const double rb = bonds_.radius[b], area = pi * rb * rb, inertia = 0.25 * pi * rb * rb * rb * rb;
      const double polar = 2.0 * inertia, kn = bonds_.kn[b], ks = bonds_.ks[b], len = bonds_.rest_length[b];
      const double kt = std::max(kn, ks) * area, ksa = ks * area;
      const double a[2] = {0.5 * (len + p.radius[i] - p.radius[j]), 0.5 * (len + p.radius[j] - p.radius[i])};
      const std::size_t ix[2] = {i, j};
      const double sm[2] = {std::sqrt(p.inv_mass[i]), std::sqrt(p.inv_mass[j])};
      const double si[2] = {std::sqrt(p.inv_inertia[i]), std::sqrt(p.inv_inertia[j])};
      const double cross = std::max(ks * polar, std::abs(ksa * a[0] * a[1] - kn * inertia));
      for (int s = 0; s < 2; ++s) {
        const int o = 1 - s;
        row_t[ix[s]] += kt * sm[s] * (sm[s] + sm[o]) + ksa * sm[s] * (a[s] * si[s] + a[o] * si[o]);
        row_r[ix[s]] += std::max(ks * polar, ksa * a[s] * a[s] + kn * inertia) * si[s] * si[s] +
                        cross * si[s] * si[o] + ksa * a[s] * si[s] * (sm[s] + sm[o]);
      }
    }
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double omega2 = std::max(row_t[i], row_r[i]);
      if (omega2 > 0) r.bond = std::min(r.bond, 2.0 / std::sqrt(omega2));
    }
  }
  r.critical = std::min({r.rayleigh, r.contact, r.bond});
  r.limited_by = r.critical == r.rayleigh ? "rayleigh" : r.critical == r.contact ? "contact" : "bond";
  return r;
}

void Simulation::prepare() {
  const ParticleStore& p = particles_;
  const auto nmat = static_cast<Index>(materials_.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.material[i] < 0 || p.material[i] >= nmat)
      throw Error("particle " + std::to_string(i) + " has material id " + std::to_string(p.material[i]) +
                  " but only " + std::to_string(nmat) + " materials are defined");
  for (const auto& w : walls_)
    if (w.material < 0 || w.material >= nmat) throw Error("wall '" + w.name + "' has an undefined material");
  for (const auto& t : tools_)
    if (t.material < 0 || t.material >= nmat) throw Error("tool '" + t.name + "' has an undefined material");
  if (p.size() > 0 && !law_) throw Error("no contact law set: the scene must name one (e.g. contact = \"hertz_mindlin\")");
  if (bonds_.size() > 0 && !bond_law_)
    throw Error("the scene has bonds but no bond law (e.g. \"parallel_bond\")");
  if (law_) law_->prepare(materials_);
  law_ready_ = law_ != nullptr;
  timestep();
  const int history_size = law_ ? law_->history_size() : 0;
  // Prepared before with the same law: particles, walls or tools were added between
  // stages. The contacts keep their history (a heap being filled must not lose its
  // friction springs at every insertion), and the forces of the last step stand.
  const bool again = prepared_once_ && law_.get() == prepared_law_ && history_size == hist_;
  hist_ = history_size;

  const TimeStepReport r = time_step_report();
  checked_speed_ = r.speed;
  if (r.fraction() > 1.0 && !config_.unsafe_timestep) {
    std::ostringstream o;
    o << "time step " << r.chosen << " s is " << r.fraction() << " x the critical step " << r.critical
      << " s (limited by the " << r.limited_by << " limit; Rayleigh " << r.rayleigh << " s, contact "
      << r.contact << " s at " << r.speed << " m/s, bonds " << r.bond << " s): the run would be unstable. "
      << "Reduce the time step, or set unsafe_timestep = true to force it";
    throw Error(o.str());
  }
  if (config_.skin == 0.0 && p.size() > 0) {
    auto_skin_ = true;
    config_.skin = auto_skin_start * *std::max_element(p.radius.begin(), p.radius.end());
  }
  neighbors_.skin = config_.skin;

  const std::size_t hs = static_cast<std::size_t>(hist_);
  if (again) {
    wall_history_.resize(walls_.size());
    for (auto& wh : wall_history_) wh.resize(p.size() * hs, 0.0);
    tool_candidates_.resize(tools_.size());
  } else {
    wall_history_.assign(walls_.size(), std::vector<double>(p.size() * hs, 0.0));
    tool_candidates_.assign(tools_.size(), ToolCandidates{});
    pair_history_.clear();
    neighbors_.first.clear();
    neighbors_.second.clear();
  }
  build_tool_indexes();
  prepared_ = true;
  prepared_once_ = true;
  prepared_particles_ = p.size();
  prepared_law_ = law_.get();
  rebuild_neighbors();
  if (again) return;  // new particles start their first half kick with zero force: a dt/2 lag
  compute_forces(/*advance_bonds=*/false);
  // That pass only gives the forces for the first half kick: its spring
  // increments would count the first step twice.
  std::fill(pair_history_.begin(), pair_history_.end(), 0.0);
  for (auto& wh : wall_history_) std::fill(wh.begin(), wh.end(), 0.0);
  for (auto& tc : tool_candidates_)
    for (auto& st : tc.state) std::fill(st.history.begin(), st.history.end(), 0.0);
  for (auto& t : tools_) {
    t.reset_means();
    t.reset_triangle_forces();
  }
}

void Simulation::build_tool_indexes() {
  const ParticleStore& p = particles_;
  if (tools_.empty() || p.size() == 0) return;
  // Cells about a particle's reach: a query then visits a few cells.
  const double rmax = *std::max_element(p.radius.begin(), p.radius.end());
  for (auto& t : tools_) t.mesh.build_index(2.0 * (rmax + config_.skin));
}

void Simulation::blow_up(std::size_t i, const std::string& what) const {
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

void Simulation::check_state() const {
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

void Simulation::remember_good_state() {
  if (last_good_step_ == step_ && last_good_.size() == particles_.size()) return;
  last_good_ = particles_;  // a copy per watchdog pass, for the record after a blow-up
  last_good_step_ = step_;
  last_good_time_ = time_;
}

double Simulation::largest_travel() const {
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

double Simulation::choose_skin(bool rebuilding) const {
  const ParticleStore& p = particles_;
  const std::int64_t age = step_ - list_step_;
  if (!auto_skin_ || age <= 0 || p.size() == 0) return 0.0;
  const std::size_t listed = neighbors_.first.size();
  const std::size_t idle = listed - std::min(stats_.pairs_touching, listed);
  const double balanced =
      balanced_skin(config_.skin, p.size(), idle, largest_travel() / static_cast<double>(age));
  const double rmax = *std::max_element(p.radius.begin(), p.radius.end());
  const auto bounded = [&](double s) { return std::clamp(s, auto_skin_least * rmax, auto_skin_most * rmax); };
  if (rebuilding) return bounded(std::clamp(balanced, 0.25 * config_.skin, 2.0 * config_.skin));
  return balanced < 0.5 * config_.skin ? bounded(balanced) : 0.0;
}

void Simulation::rebuild_neighbors(double new_skin) {
  const auto t0 = Clock::now();
  ParticleStore& p = particles_;
  // NaN positions always trigger a rebuild (NeighborList::moved_too_far), so this is where they show first.
  // (Checked against the skin of the list that is ending.)
  check_state();
  remember_good_state();
  if (new_skin > 0.0) config_.skin = neighbors_.skin = new_skin;
  list_step_ = step_;
  const std::size_t hs = static_cast<std::size_t>(hist_);
  const bool resort = config_.sort_every > 0 &&
                      neighbors_.builds() % static_cast<std::size_t>(config_.sort_every) == 0 && p.size() > 1;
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

  std::vector<Index> new_index;  // new position of each particle when re-sorted; empty: unchanged
  if (resort) {
    const double rmax = *std::max_element(p.radius.begin(), p.radius.end());
    const std::vector<Index> order = NeighborList::locality_order(p, 2.0 * rmax + config_.skin);
    p.permute(order);
    new_index.resize(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) new_index[static_cast<std::size_t>(order[k])] = static_cast<Index>(k);
    if (bonds_.size() > 0) bonds_.renumber(new_index);
    for (auto& wh : wall_history_) {
      wh.resize(p.size() * hs, 0.0);  // particles added since the last build: zero history
      std::vector<double> moved(wh.size());
      for (std::size_t k = 0; k < order.size(); ++k)
        std::copy_n(&wh[static_cast<std::size_t>(order[k]) * hs], hs, &moved[k * hs]);
      wh.swap(moved);
    }
    ++stats_.sorts;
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
  for (auto& wh : wall_history_) wh.resize(p.size() * hs, 0.0);  // particles may have been added
  candidate_wall_.clear();
  candidate_particle_.clear();
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    for (std::size_t i = 0; i < p.size(); ++i)
      if (walls_[w].hit(p.position[i], p.radius[i] + config_.skin)) {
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

void Simulation::ForcesByParticle::index(std::size_t particles, const std::vector<Index>& first,
                                         const std::vector<Index>& second) {
  group_by_particle(particles, first, first_start);
  group_by_particle(particles, second, second_start, &second_slot);
  const ForceOnParticle zero{Vec3::Zero(), Vec3::Zero()};
  on_second.assign(second.size(), zero);
}

void Simulation::index_by_particle() {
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

void Simulation::compute_forces(bool advance_bonds, double half_kick) {
  const auto t0 = Clock::now();
  ForcePassCounts counts;
  share_force_pass();
#pragma omp parallel num_threads(threads_)
  {
    pairs_pass(advance_bonds, /*reset_forces=*/true, counts);
#pragma omp barrier
    sums_pass(queues_->sums[0], half_kick, /*drift_list=*/nullptr, /*drift=*/false);
  }
  finish_force_pass(counts, seconds_since(t0));
  if (!tools_.empty()) compute_tool_contacts();
}

void Simulation::pairs_pass(bool advance_bonds, bool reset_forces, ForcePassCounts& counts, std::uint64_t stamp) {
  ParticleStore& p = particles_;
  const std::size_t n = p.size();
  const std::size_t nbonds = bond_law_ ? bonds_.size() : 0;
  const std::size_t hs = static_cast<std::size_t>(hist_);
  const std::size_t ncand = law_ ? candidate_particle_.size() : 0;
  std::size_t touching = 0, broken = 0, wall_touching = 0;
  // Each pair, bond and wall contact writes its own result; every particle then sums its
  // results in a fixed order (sums_pass). No thread writes where another does, and the sums do
  // not depend on the number of threads.
  const int t = thread_id();
  // Chunks of particles with their pairs and bonds as first, so the pair law can add to
  // particle i's force while no other thread does.
  queues_->pairs.run(t, [&](std::size_t c) {
    const std::size_t first_particle = chunk_start_[c], end_particle = chunk_start_[c + 1];
    if (reset_forces)
      for (std::size_t i = first_particle; i < end_particle; ++i) passes::reset_force(p, i, config_.gravity);
    const std::size_t begin = n > 0 ? pair_forces_.first_start[first_particle] : 0;
    const std::size_t end = n > 0 ? pair_forces_.first_start[end_particle] : 0;
    if (law_ && end > begin) {
      PairBlock block{&p,
                      neighbors_.first.data() + begin,
                      neighbors_.second.data() + begin,
                      end - begin,
                      pair_history_.data() + begin * hs,
                      pair_in_contact_.data() + begin,
                      p.force.data(),
                      p.torque.data(),
                      pair_forces_.on_second.data(),
                      pair_forces_.second_slot.data() + begin,
                      config_.timestep};
      law_->particle_pairs(block);
      touching += block.touching;
    }
    if (nbonds > 0) {
      const auto tb = Clock::now();
      // prepare()'s pass gives the forces of the bonds' present state: no increment.
      const double bond_dt = advance_bonds ? config_.timestep : 0.0;
      // The bonds of the same particles as first: bonds_ is sorted by first too.
      BondBlock block{&p,
                      &bonds_,
                      bond_forces_.first_start[first_particle],
                      bond_forces_.first_start[end_particle],
                      p.force.data(),
                      p.torque.data(),
                      bond_forces_.on_second.data(),
                      bond_forces_.second_slot.data(),
                      bond_dt,
                      time_ + bond_dt};
      bond_law_->bonds(block);
      broken += block.newly_broken;
      if (t == 0) counts.bond_seconds += seconds_since(tb);
    }
    if (ncand > 0) {  // the same particles' wall candidates
      const auto tw = Clock::now();
      wall_touching += wall_contacts_of(candidate_start_[first_particle], candidate_start_[end_particle],
                                        wall_scratch_[static_cast<std::size_t>(t)],
                                        chunk_wall_force_.data() + c * walls_.size());
      if (t == 0) counts.wall_seconds += seconds_since(tw);
    }
    if (stamp > 0) queues_->pairs_done[c].value.store(stamp, std::memory_order_release);
  });
#pragma omp atomic
  counts.touching += touching;
#pragma omp atomic
  counts.broken += broken;
#pragma omp atomic
  counts.wall_touching += wall_touching;
  if (stamp > 0) queues_->threads_past_pairs.fetch_add(1, std::memory_order_release);
}

bool Simulation::sums_pass(ChunkQueue& queue, double half_kick, const NeighborList* drift_list, bool drift,
                           std::uint64_t writers_stamp) {
  ParticleStore& p = particles_;
  const std::size_t nbonds = bond_law_ ? bonds_.size() : 0;
  const std::size_t ncand = law_ ? candidate_particle_.size() : 0;
  const double dt = config_.timestep;
  // Each particle adds its entries (as second particle, against walls) to what gravity, the
  // pairs and bonds as first gave it.
  const passes::ParticleEntries entries{pair_forces_.on_second.data(),
                                        pair_forces_.second_start.data(),
                                        nbonds > 0 ? bond_forces_.on_second.data() : nullptr,
                                        bond_forces_.second_start.data(),
                                        ncand > 0 ? candidate_result_.data() : nullptr,
                                        candidate_start_.data()};
  bool moved = false;
  queue.run(thread_id(), [&](std::size_t c) {
    const std::size_t begin = chunk_start_[c], end = chunk_start_[c + 1];
    if (writers_stamp > 0)
      for (std::size_t w = chunk_writers_from_[c]; w <= c; ++w)
        wait_until([&] { return queues_->pairs_done[w].value.load(std::memory_order_acquire) == writers_stamp; });
    passes::run([&](auto in_lanes) FIRN_LAMBDA_INLINE {
      if (drift)  // and the next step's first half kick and drift, while the particles are at hand
        moved |= passes::sum_kick_and_drift<in_lanes>(p, begin, end, entries, 0.5 * dt, dt, config_.gravity, drift_list);
      else
        passes::sum_and_kick<in_lanes>(p, begin, end, entries, half_kick);
    });
  });
  return moved;
}

void Simulation::finish_force_pass(const ForcePassCounts& counts, double seconds) {
  const std::size_t nwalls = walls_.size();
  for (auto& wall : walls_) wall.force.setZero();
  if (law_ && !candidate_particle_.empty())
    for (std::size_t c = 0; c + 1 < chunk_start_.size(); ++c)  // chunks in turn: sums that do not depend on the threads
      for (std::size_t w = 0; w < nwalls; ++w) walls_[w].force -= chunk_wall_force_[c * nwalls + w];
  stats_.wall_touching = counts.wall_touching;
  stats_.pairs_touching = counts.touching;
  stats_.bonds_broken += counts.broken;
  stats_.bonds += counts.bond_seconds;
  stats_.walls += counts.wall_seconds;
  stats_.pairs += seconds - counts.wall_seconds;
}

void Simulation::find_tool_candidates(const std::vector<Index>& new_index) {
  const ParticleStore& p = particles_;
  const std::size_t n = p.size();
  std::size_t listed = 0;
  for (std::size_t t = 0; t < tools_.size(); ++t) {
    const Tool& tool = tools_[t];
    ToolCandidates& old = tool_candidates_[t];
    // Where each particle's contact state was, in the new particle order.
    std::vector<std::int64_t> slot(n, -1);
    for (std::size_t c = 0; c < old.particle.size(); ++c) {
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
    }
    listed += fresh.triangle.size();
    tool_candidates_[t] = std::move(fresh);
  }
  stats_.tool_candidates = listed;
}

void Simulation::compute_tool_contacts() {
  const auto t0 = Clock::now();
  std::size_t candidates = 0;
  for (const ToolCandidates& tc : tool_candidates_) candidates += tc.particle.size();
#pragma omp parallel num_threads(threads_) if (candidates >= parallel_tool_candidates)
  tool_pass_in_team();
  stats_.tools += seconds_since(t0);
}

void Simulation::tool_pass_in_team() {
  ParticleStore& p = particles_;
  const std::size_t hs = static_cast<std::size_t>(hist_);
  const int t = thread_id();
  const int team = static_cast<int>(team_size());
  TeamBarrier& barrier = queues_->barrier;
  // Whether the threads share the law's contacts, from the last pass's count: every thread reads it
  // before thread 0 gathers this pass's (and the split does not change the results).
  const bool share_law = tool_contacts_.size() >= parallel_tool_contacts;
  // Geometry and history matching, per candidate particle: each writes only its own state (and
  // reads the positions alone, so in Simulation::advance this overlaps the sums).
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
  barrier.wait(team);  // the searches done (and in Simulation::advance every particle's forces summed)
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
          tool.force -= res.force;
          tool.torque -= (point - pivot).cross(res.force) + rolling;
          if (tool.track_triangle_forces) tool.triangle_force_sum[static_cast<std::size_t>(mc.triangle)] -= res.force;
        }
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

std::size_t Simulation::wall_contacts_of(std::size_t begin, std::size_t end, WallScratch& scratch,
                                         Vec3* wall_force) {
  const ParticleStore& p = particles_;
  const std::size_t hs = static_cast<std::size_t>(hist_);
  scratch.contacts.clear();
  scratch.candidate.clear();
  for (std::size_t s = begin; s < end; ++s) {
    const std::size_t k = candidate_of_slot_[s];
    const std::size_t i = static_cast<std::size_t>(candidate_particle_[k]);
    const std::size_t w = static_cast<std::size_t>(candidate_wall_[k]);
    double* h = hs > 0 ? &wall_history_[w][i * hs] : nullptr;
    const auto hit = walls_[w].hit(p.position[i], p.radius[i]);
    if (!hit) {
      candidate_result_[s] = ContactResult{};
      if (h) std::fill(h, h + hs, 0.0);  // separated: forget the history
      continue;
    }
    scratch.contacts.push_back(WallContact{static_cast<Index>(i), hit->normal, hit->overlap, walls_[w].velocity,
                                           materials_.pair_index(p.material[i], walls_[w].material), h});
    scratch.candidate.push_back(s);
  }
  const std::size_t count = scratch.contacts.size();
  scratch.results.resize(count);
  if (count > 0) {
    WallBlock block{&p, scratch.contacts.data(), count, scratch.results.data(), config_.timestep};
    law_->wall_contacts(block);
  }
  std::fill(wall_force, wall_force + walls_.size(), Vec3::Zero());
  for (std::size_t c = 0; c < count; ++c) {
    candidate_result_[scratch.candidate[c]] = scratch.results[c];
    const std::size_t w = static_cast<std::size_t>(candidate_wall_[candidate_of_slot_[scratch.candidate[c]]]);
    wall_force[w] += scratch.results[c].force;
  }
  return count;
}

bool Simulation::move_walls_and_tools() {
  const double dt = config_.timestep;
  bool moved_far = false;
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    walls_[w].translate(dt * walls_[w].velocity);
    wall_travel_[w] += dt * walls_[w].velocity.norm();
    moved_far |= wall_travel_[w] > 0.5 * config_.skin;
  }
  for (std::size_t t = 0; t < tools_.size(); ++t) {
    tools_[t].update_velocity(time_);
    tool_candidates_[t].travel += tools_[t].advance(dt);
    moved_far |= tool_candidates_[t].travel > 0.5 * config_.skin;
  }
  return moved_far;
}

void Simulation::end_step() {
  const double dt = config_.timestep;
  // Work the walls and tools did on the particles this step (for the energy watchdog).
  for (const Wall& w : walls_) work_in_ -= dt * w.force.dot(w.velocity);
  for (const Tool& t : tools_) work_in_ -= dt * (t.force.dot(t.velocity()) + t.torque.dot(t.angular_velocity()));
  time_ += dt;
  ++step_;
  ++stats_.steps;
}

void Simulation::step() { advance(1); }

void Simulation::run_steps(std::int64_t count) {
  while (count > 0) count -= advance(count);
}

std::int64_t Simulation::advance(std::int64_t most) {
  // Particles added since (a callback feeding a heap) are checked like the first ones:
  // the time step, the skin, their contacts.
  if (!prepared_ || particles_.size() != prepared_particles_) prepare();
  ParticleStore& p = particles_;
  const std::size_t n = p.size();
  const double dt = config_.timestep, half = 0.5 * dt;
  // Velocity Verlet: kick with the forces of the last step and drift, checking the neighbour
  // list's rebuild trigger; then the new forces, and the second half kick as each particle sums
  // its forces. One parallel region runs several steps: a step's sums, second half kick, and the
  // next step's first half kick and drift are one pass over each chunk, and the threads meet
  // once a step, before the pairs (the rebuild trigger); each chunk's sums then wait only for the
  // pairs of its writers (sums_pass). With tools, whose forces come after the sums, the threads
  // also meet after the pairs, and the second half kick and the next drift are a pass of their
  // own after the tool pass: four barriers. The region ends at a rebuild and at a watchdog step.
  const std::int64_t to_watchdog = energy_sample_every - step_ % energy_sample_every;
  const std::int64_t steps = std::min(most, to_watchdog);
  const bool tool_step = !tools_.empty();
  const double second_kick = tool_step ? 0.0 : half;
  const NeighborList* list = neighbors_.built_for(p) ? &neighbors_ : nullptr;
  // Walls and tools move first: they do not depend on the particles, and whether one moved
  // far enough to need a new list is then known before the forces.
  bool wall_moved_far = move_walls_and_tools();
  if (chunk_start_.empty() || chunk_start_.back() != n) split_into_chunks();  // particles added since the last index
  const std::size_t chunks = chunk_start_.size() - 1;
  share_force_pass();
  queues_->drift.reset(chunks, threads_);
  queues_->threads_past_pairs.store(0, std::memory_order_relaxed);
  const std::uint64_t stamp_base = queues_->next_stamp;  // the stamps of this call's steps: stamp_base + s
  queues_->next_stamp += static_cast<std::uint64_t>(steps);
  // Written during one step and read after the next barrier, so every thread takes the same
  // decision: `moved` rotates through three flags. The master clears the one two steps ahead: with
  // no barrier between a step's pairs and sums, a thread may set the next step's flag before the
  // master is past this step's barrier.
  int moved[3] = {0, 0, 0};
  std::int64_t rebuild_at = -1;  // the step (of this call) that left the region for a rebuild
  ForcePassCounts counts;
  // Thread 0's clock: the particle passes (kicks, drift, sums) count as integrate, the pairs,
  // bonds and walls as finish_force_pass says.
  auto particles_since = Clock::now(), forces_since = particles_since;
  TeamBarrier& barrier = queues_->barrier;
  double force_seconds = 0.0;
  // Thread 0, while the others finish the step's last pass: step s ends, step s + 1 begins.
  const auto next_step = [&] {
    end_step();
    wall_moved_far = move_walls_and_tools();
    queues_->pairs.reset(chunks, threads_);
  };
#pragma omp parallel num_threads(threads_)
  {
    const int t = thread_id();
    const int team = static_cast<int>(team_size());
    bool moved_mine = false;
    queues_->drift.run(t, [&](std::size_t c) {
      const std::size_t begin = chunk_start_[c], end = chunk_start_[c + 1];
      passes::run([&](auto in_lanes) FIRN_LAMBDA_INLINE {
        moved_mine |= passes::kick_and_drift<in_lanes>(p, begin, end, half, dt, config_.gravity, list);
      });
    });
    for (std::int64_t s = 0;; ++s) {
      if (moved_mine) {
#pragma omp atomic
        moved[s % 3] |= 1;
      }
      barrier.wait(team);
      // Every thread sees the same flags here. After it the master sets up what the threads use
      // only after the next one (which waits for the master): the `moved` flag two steps ahead
      // (last read after the previous barrier) and the next step's sums queue (last used in the
      // step before this one).
      if (t == 0) {
        forces_since = Clock::now();
        stats_.integrate += seconds_between(particles_since, forces_since);
      }
      if (wall_moved_far || moved[s % 3] || !list) {
        if (t == 0) rebuild_at = s;
        break;
      }
      if (t == 0) {
        moved[(s + 2) % 3] = 0;
        queues_->sums[(s + 1) % 2].reset(chunks, threads_);  // the next step's (last used in the one before)
        if (tool_step) queues_->kick.reset(chunks, threads_);
      }
      const std::uint64_t stamp = stamp_base + static_cast<std::uint64_t>(s);
      // Without tools the sums follow the pairs chunk by chunk (sums_pass); with tools, whose pass
      // needs every sum, after a barrier.
      pairs_pass(/*advance_bonds=*/true, /*reset_forces=*/false, counts, tool_step ? 0 : stamp);
      if (tool_step) barrier.wait(team);
      const bool last = s + 1 == steps;
      if (t == 0) {
        particles_since = Clock::now();
        force_seconds = seconds_between(forces_since, particles_since);
      }
      if (!tool_step) {
        moved_mine = sums_pass(queues_->sums[s % 2], second_kick, list, /*drift=*/!last, stamp);
        if (last) break;
        if (t == 0) {
          // The step's counts, wall sums and pairs queue are complete once every thread is past its pairs.
          wait_until([&] { return queues_->threads_past_pairs.load(std::memory_order_acquire) == team; });
          queues_->threads_past_pairs.store(0, std::memory_order_relaxed);
          finish_force_pass(counts, force_seconds);
          counts = ForcePassCounts{};
          next_step();
        }
        continue;
      }
      sums_pass(queues_->sums[s % 2], /*half_kick=*/0.0, /*drift_list=*/nullptr, /*drift=*/false);
      if (t == 0) {
        finish_force_pass(counts, force_seconds);
        counts = ForcePassCounts{};
      }
      const auto tools_since = Clock::now();  // (the tool pass waits for every thread's sums)
      if (t == 0) stats_.integrate += seconds_between(particles_since, tools_since);
      tool_pass_in_team();
      if (t == 0) {
        particles_since = Clock::now();
        stats_.tools += seconds_between(tools_since, particles_since);
      }
      moved_mine = false;
      queues_->kick.run(t, [&](std::size_t c) {
        const std::size_t begin = chunk_start_[c], end = chunk_start_[c + 1];
        passes::run([&](auto in_lanes) FIRN_LAMBDA_INLINE {
          moved_mine |= passes::kick_then_drift<in_lanes>(p, begin, end, half, dt, config_.gravity, list, !last);
        });
      });
      if (last) break;
      if (t == 0) next_step();
    }
  }
  std::int64_t done = steps;
  if (rebuild_at >= 0) {
    rebuild_neighbors(choose_skin(/*rebuilding=*/true));
    compute_forces(/*advance_bonds=*/true, second_kick);
    done = rebuild_at + 1;
  } else {
    stats_.integrate += seconds_since(particles_since);
    if (!tool_step) finish_force_pass(counts, force_seconds);  // a step with tools did it in the region
  }
  if (tool_step && rebuild_at >= 0) {  // the forces of compute_forces, with the tools': no kick yet
    const auto tk = Clock::now();
#pragma omp parallel for schedule(static) num_threads(threads_) if (n >= parallel_kick_particles)
    for (std::size_t i = 0; i < n; ++i)
      if (!(p.flags[i] & ParticleStore::fixed)) passes::kick(p, i, half);
    stats_.integrate += seconds_since(tk);
  }
  end_step();
  if (step_ % 1000 == 0) {  // a pass over the particles: cheap every 1000 steps
    check_state();
    remember_good_state();
  }
  if (step_ % energy_sample_every == 0) check_energy();
  if (rebuild_at < 0 && step_ % skin_review_every == 0) {
    const double smaller = choose_skin(/*rebuilding=*/false);
    if (smaller > 0.0) rebuild_neighbors(smaller);  // between steps: the forces of this one stand
  }
  return done;
}

void Simulation::check_energy() {
  const ParticleStore& p = particles_;
  block_kinetic_ = std::max(block_kinetic_, kinetic_energy());
  if (++block_samples_ < energy_block) return;
  double gravity = 0.0, mass = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    gravity -= p.mass[i] * config_.gravity.dot(p.position[i]);
    mass += p.mass[i];
  }
  energy_blocks_.push_back(EnergyBlock{block_kinetic_, gravity, work_in_, p.size()});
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

double Simulation::kinetic_energy() const {
  const ParticleStore& p = particles_;
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    e += 0.5 * p.mass[i] * p.velocity[i].squaredNorm() +
         0.5 * p.angular_velocity[i].squaredNorm() / p.inv_inertia[i];
  return e;
}

double Simulation::max_speed() const {
  double v2 = 0.0;
  for (const auto& v : particles_.velocity) v2 = std::max(v2, v.squaredNorm());
  return std::sqrt(v2);
}

const double* Simulation::pair_history(std::size_t k) const {
  return hist_ > 0 ? &pair_history_[k * static_cast<std::size_t>(hist_)] : nullptr;
}

}  // namespace firn

namespace firn {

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
void Simulation::mirrored_fields(Stream& s, Sim& sim) {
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
  s.value(sim.block_kinetic_);
  s.value(sim.block_samples_);
  s.array(sim.energy_blocks_);
}


void Simulation::write_state(StateWriter& out) const {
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
  out.tag("end of simulation");
}

void Simulation::read_state(StateReader& in) {
  in.tag("simulation");
  auto expect = [&](std::uint64_t saved, std::size_t here, const char* what) {
    if (saved != here)
      in.fail(std::string("the checkpoint has ") + std::to_string(saved) + " " + what + ", the scene " +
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
  in.tag("end of simulation");
  hist_ = history;
  // What prepare() derives from the set-up, for a simulation restored without one.
  if (law_) law_->prepare(materials_);
  build_tool_indexes();
  index_by_particle();
  prepared_ = was_prepared;
  prepared_once_ = true;
  law_ready_ = law_ != nullptr;
  prepared_particles_ = prepared_particles;
  prepared_law_ = law_.get();
}

}  // namespace firn
