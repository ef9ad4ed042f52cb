#pragma once
// The engine behind firn::Simulation: its state (particles, laws, lists, contact history,
// walls, tools, the watchdogs' records) and the step's phases. A private header: the files of
// solver/src/engine share it, while firn/simulation.hpp shows only the API.
//   simulation.cpp     the public API, forwarding here
//   setup.cpp          adding particles' bonds, walls and tools; prepare(); the time step
//   step.cpp           the step as named phases, and the plain reference step
//   schedule.cpp       the threads' schedule of the production step (chunks, stamps, waits)
//   force_pass.cpp     pair, bond and wall forces and the per-particle sums
//   neighbors.cpp      list builds, contact-history carry-over, the automatic skin
//   tool_contacts.cpp  the tools' contact search, history matching and forces
//   watchdog.cpp       the state and energy watchdogs, the last good state
//   domain.cpp         the domain and the sinks: periodic wrapping, removal, their checks
//   insertion.cpp      built-in insertion: its events between steps and where the spheres go
//   state_io.cpp       the checkpoint's bytes (write_state, read_state)
//   distributed.cpp    a run over MPI ranks: the list build that moves particles between them
//   ranks.cpp          the halo phase, and the sums and queries over the ranks
#include <firn/simulation.hpp>

#include <chrono>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

namespace firn {

namespace passes {
struct ParticleEntries;  // solver/src/particle_passes.hpp
}

class ChunkQueue;  // chunk_queue.hpp

namespace detail {

struct Distributed;  // distributed.hpp

class Engine {
 public:
  explicit Engine(SimulationConfig config);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  // The API's operations (firn/simulation.hpp documents them).
  double timestep();
  void set_contact_law(std::unique_ptr<ContactLaw> law);
  /// The pairs closer than `distance` (m), or with factor > 0 closer than factor x (Ri + Rj).
  std::size_t add_bonds(const std::vector<Index>& group, double distance, const BondParameters& parameters,
                        double factor = 0.0);
  std::vector<int> intact_bond_count() const;
  Index add_wall(Wall wall);
  Index add_tool(Tool tool);
  Index add_sink(Sink sink);
  Index add_insertion(Insertion insertion);
  void prepare();
  TimeStepReport time_step_report() const;
  void run_steps(std::int64_t n);
  void run_reference_steps(std::int64_t n);
  const double* pair_history(std::size_t k) const;
  double kinetic_energy() const;
  double gravity_potential() const;  ///< -sum m g . x of the unwrapped positions (Simulation::gravity_potential)
  double max_speed() const;
  /// The fastest of the particles this rank holds (max_speed() is over the ranks), m/s.
  double local_max_speed() const;
  void write_state(StateWriter& out) const;
  void read_state(StateReader& in);

  // What the step's phases and their schedule share (the files of solver/src/engine).
  /// The forces and torques of this step. half_kick > 0 (a step without tools, whose forces
  /// come later) also gives each particle the second half kick, v += half_kick F / m, in the same pass.
  void compute_forces(bool advance_bonds = true, double half_kick = 0.0);
  /// What the threads of a force pass add up.
  struct ForcePassCounts {
    std::size_t touching = 0, broken = 0, wall_touching = 0;
    double bond_seconds = 0.0, wall_seconds = 0.0;  ///< thread 0's
  };
  /// One thread's share of a force pass's pairs, bonds and walls (every thread of a parallel
  /// region calls it; it adds what it counted to `counts`). reset_forces = false: the drift has
  /// already set every force to m g and torque to zero.
  /// stamp > 0: each chunk is marked done with it as it ends (see sums_pass), and the thread counts
  /// itself past the pass at its end.
  void pairs_pass(bool advance_bonds, bool reset_forces, ForcePassCounts& counts, std::uint64_t stamp = 0);
  /// One thread's share of the sums after pairs_pass (after a barrier): each particle adds its
  /// entries as second particle and against walls, then (half_kick > 0) gets the second half
  /// kick, then (drift) the next step's first half kick and drift, checked against drift_list
  /// (nullptr: not checked). Returns whether one of its particles moved too far.
  /// writers_stamp > 0: instead of a barrier after pairs_pass, each chunk first waits for its
  /// writers' pairs to be marked done with that stamp.
  bool sums_pass(ChunkQueue& queue, double half_kick, const NeighborList* drift_list, bool drift,
                 std::uint64_t writers_stamp = 0);
  /// The entries each particle adds to its force in the sums (phase 7): pairs, bonds, walls.
  passes::ParticleEntries particle_entries() const;
  /// Runs between 1 and `most` steps in one parallel region (see the .cpp); returns how many.
  std::int64_t advance(std::int64_t most);
  /// Moves the walls and tools by one step; returns whether one has now travelled far enough
  /// (half the skin since the last list) to need a new list.
  bool move_walls_and_tools();
  /// The step's bookkeeping after its forces: the walls' and tools' work, time and step counters.
  void end_step();
  /// Sets up the chunks a force pass's threads share, and its walls' sums: before its parallel region.
  void share_force_pass();
  /// Cuts the particles into chunk_start_'s chunks of about equal work (pairs, bonds, particles).
  void split_into_chunks();
  std::vector<std::size_t> chunk_start_;  ///< chunk c: particles [chunk_start_[c], chunk_start_[c + 1])
  /// The first chunk whose pairs or bonds reach a particle of chunk c (<= c): see sums_pass.
  std::vector<std::size_t> chunk_writers_from_;
  struct PassQueues;
  std::unique_ptr<PassQueues> queues_;
  /// After the force pass: the walls' reaction forces and the statistics (the tools' contacts are
  /// compute_tool_contacts').
  void finish_force_pass(const ForcePassCounts& counts, double seconds);
  /// The force pass's counts (and seconds) into stats_.
  void record_force_pass(const ForcePassCounts& counts, double seconds);
  /// After a step's end: the watchdogs at their steps, and the skin reviewed (rebuilt: this
  /// step built a new list, so the review waits).
  void between_steps(bool rebuilt);
  /// One step as its named phases, one particle at a time (step.cpp).
  void reference_step();
  /// The particles added since the last prepare() (ids from `first_id`) against the others, the
  /// walls and the tools: throws firn::Error naming the worst overlap beyond config_.max_start_overlap, or a
  /// particle behind an infinite plane (setup.cpp).
  void check_start_overlaps(std::int64_t first_id) const;
  std::int64_t prepared_next_id_ = 0;  ///< the particles' next_id at the last prepare()
  /// Over MPI ranks: spheres built-in insertion added to this rank since the last list build.
  std::size_t inserted_unprepared_ = 0;
  /// The order key of an inserted sphere until the next re-sort: after every other (distributed.hpp).
  static constexpr std::uint64_t inserted_key = ~std::uint64_t{0};
  /// Bond b's anchor: the local index of its particle of lower id (whose owner counts and writes it).
  std::size_t bond_anchor(std::size_t b) const;
  /// A contact's history or a bond carried by particle id at a list build (distributed.cpp).
  struct CarriedLink {
    std::int64_t anchor, other;
    bool anchor_first;
    std::size_t at;  ///< history or bond slot
  };
  /// Adds, as ghosts, the far particles of the broken bonds this rank's particles anchor.
  void add_bond_partners(ParticleStore& q, std::vector<int>& owner, std::vector<std::uint64_t>& key,
                         std::vector<std::vector<int>>& ghost_ranks, std::vector<std::vector<double>>& walls,
                         const std::vector<CarriedLink>& bond_links);
  /// Every rank's (position, radius) pairs, in rank order, on every rank.
  std::vector<std::pair<Vec3, double>> gather_over_ranks(const std::vector<std::pair<Vec3, double>>& mine) const;
  // The domain and the sinks (domain.cpp).
  /// At a list build: moves the particles by whole periods into the periodic box, and returns
  /// which particles leave (1: through a remove face or into a sink; counted there), or an empty
  /// vector when none does.
  std::vector<std::uint8_t> wrap_and_find_leaving();
  /// prepare()'s checks of the domain and the sinks: the particles added since the last prepare()
  /// (ids from `first_id`) inside the domain, no sink holding every particle, walls and tools that
  /// span the periodic axes. Throws firn::Error naming the particle, wall, tool or sink.
  void check_domain(std::int64_t first_id) const;
  /// The largest skin whose reach (2 rmax + skin) fits 3 times across every periodic axis
  /// (infinity without one), so that the nearest image is the only one in reach.
  double periodic_skin_limit() const;
  /// The periodic box for the pair and bond blocks, or nullptr without periodic axes.
  const PeriodicBox* periodic_or_null() const { return periodic_.any() ? &periodic_ : nullptr; }
  PeriodicBox periodic_;
  std::vector<Sink> sinks_;

  // Built-in insertion (insertion.cpp): events at start + k every, between steps (between_steps).
  std::vector<Insertion> insertions_;
  /// The step after which the insertion's next event comes (max(): none left).
  std::int64_t next_insertion_step(const Insertion& insertion) const;
  /// Steps from now to the next event of any insertion (at least 1; max(): none), where advance() stops.
  std::int64_t steps_to_insertion() const;
  /// The events due at this step: each places the spheres its rate owes (throws when far behind).
  void insert_due();
  void place(Insertion& insertion, std::size_t wanted);

  /// The watchdog: throws firn::Error naming the step, the particle and the likely
  /// cause when a position or velocity is not finite, or a particle runs away at
  /// more than runaway_factor x the speed the time step was checked for (and more
  /// than runaway_floor: nothing in snow-tool work moves at 100 m/s).
  static constexpr double runaway_factor = 100.0, runaway_floor = 100.0;
  void check_state() const;
  /// The energy watchdog, every energy_sample_every steps: throws BlowUp when the kinetic
  /// energy has grown tenfold in each of two blocks of energy_block samples in a row and
  /// more than half of that growth is not paid for by gravity, walls and tools (a slow
  /// numerical instability that stays below the runaway speed for a while).
  static constexpr int energy_sample_every = 100, energy_block = 5;
  void check_energy();
  void remember_good_state();
  [[noreturn]] void blow_up(std::size_t particle, const std::string& what) const;
  void index_by_particle();
  void build_tool_indexes(double rmax);  ///< each tool's grid, cells about a particle's reach
  /// The largest particle radius (0 without particles); over MPI ranks of all (every rank calls it).
  double largest_radius() const;
  /// Checkpoint fields that write_state and read_state share (simulation.cpp).
  template <class Stream, class Sim>
  static void mirrored_fields(Stream& s, Sim& sim);  // state_io.cpp
  /// A new neighbour list (and the wall and tool candidates) with skin new_skin (m; 0 keeps it).
  void rebuild_neighbors(double new_skin = 0.0);
  /// The end of every list build: the wall and tool candidates, the force entries' index, the
  /// counters (new_index: each old particle's new index after a re-sort, or empty).
  void finish_list_build(const std::vector<Index>& new_index, std::chrono::steady_clock::time_point t0);
  /// The automatic skin (config skin 0), from how far the particles, walls and tools have moved
  /// since the last build (balanced_skin). rebuilding: the skin of the list about to be built,
  /// between a quarter and twice the present one. Otherwise (a list that has lasted a while is
  /// reviewed) a smaller skin where the balance is below half the present one, else 0: keep it.
  /// Always between auto_skin_least and auto_skin_most x the largest radius.
  double choose_skin(bool rebuilding) const;
  /// The farthest a particle, wall or tool has moved since the last build, m.
  double largest_travel() const;
  /// Per thread: the touching candidates of the chunk it works on, as the law sees them. Cache-line aligned:
  /// the threads grow their vectors at the same time.
  struct alignas(64) WallScratch {
    std::vector<WallContact> contacts;
    std::vector<ContactResult> results;
    std::vector<std::size_t> candidate;  ///< each touching contact's slot in candidate_result_
  };
  /// The wall contacts of the candidates in slots [begin, end) (grouped by particle, as
  /// candidate_result_): their candidate_result_, and the sum of their forces on each wall into
  /// wall_force (one Vec3 per wall, set here); returns how many touch.
  std::size_t wall_contacts_of(std::size_t begin, std::size_t end, WallScratch& scratch, Vec3* wall_force);
  /// Per chunk and wall, the chunk's particles' forces on the wall (chunk c's at c * walls + w):
  /// each chunk's thread adds its own, and finish_force_pass adds the chunks' in turn.
  std::vector<Vec3> chunk_wall_force_;
  /// The tools' contacts: their geometry and history, the law, their forces on the particles
  /// (added to the summed forces) and the tools' reactions. compute_tool_contacts opens a parallel
  /// region for it; tool_pass_in_team is that pass for every thread of the region it is called in
  /// (Simulation::advance calls it inside its own), and ends with the threads met.
  void compute_tool_contacts();
  void tool_pass_in_team();
  void find_tool_candidates(const std::vector<Index>& new_index);

  // A run over several ranks (distributed.cpp; nullptr: one process).
  std::unique_ptr<Distributed> dist_;
  /// Whether the particles have been split over the ranks (the first list build does it).
  bool partitioned() const;
  /// Whether local particle i is a ghost (another rank owns it; distributed.hpp). Inline: the list
  /// builds ask it of every particle and wall.
  bool is_ghost(std::size_t i) const { return (particles_.flags[i] & ParticleStore::ghost) != 0; }
  /// Throws firn::Error for what a distributed run cannot do yet (built-in insertion, particles
  /// added after the split).
  void check_distributable() const;
  /// At a list build: every rank sends its particles (but those `leaving`) to their owners and as
  /// ghosts, with their contact history and bonds, and orders what it receives (distributed.hpp).
  void distribute(bool sort_due, const std::vector<std::uint8_t>& leaving);
  /// A list build of a distributed run: distribute(), the list without pairs of two ghosts, and
  /// the carried history put back.
  void rebuild_distributed(bool sort_due);
  /// The halo phase: the ghosts' positions and velocities from their owners.
  void exchange_halo();
  /// The halo phase, and whether a particle on any rank moved far enough for a new list.
  bool halo_phase(bool moved_far);
  /// The walls' reaction forces summed over the ranks.
  void reduce_wall_forces();
  struct CarriedHistory {
    std::int64_t first_id;  ///< the pair's first particle where the history was computed
    std::size_t at;         ///< its values in carried_values_
  };
  std::unordered_map<std::uint64_t, CarriedHistory> carried_history_;
  struct ToolTerm {
    std::size_t tool;
    Vec3 force, torque;
  };
  std::vector<ToolTerm> tool_terms_;
  /// The tools' per-triangle force sums over the ranks (every rank calls it before a tool frame).
  void sum_tool_triangle_forces();
  std::vector<double> carried_values_;
  /// Bonds made since the start (the same on every rank: made before the split). A rank drops a
  /// broken bond whose particles have gone to different ranks, so the total is counted here.
  std::size_t bonds_made_ = 0;
  // The API's counts and look-ups over the ranks (ranks.cpp).
  int dist_rank() const;
  int dist_ranks() const;
  enum class Count { particles, contacts, intact_bonds, bonds };
  std::size_t count_over_ranks(Count what) const;
  bool find_particle(std::int64_t id, Simulation::ParticleView& out) const;
  std::vector<Simulation::ParticleRow> particles_in(const PackingRegion& region) const;
  ParticleStore owned_particles(std::vector<int>* intact) const;
  BondStore owned_bonds() const;
  /// What the automatic skin weighs, over every rank.
  struct SkinInputs {
    double particles = 0, listed = 0, touching = 0, travel = 0, rmax = 0;
  };
  SkinInputs skin_inputs() const;
  /// This rank's listed pairs whose first particle it owns, and how many of them touch.
  struct OwnedPairs {
    std::size_t listed = 0, touching = 0;
  };
  OwnedPairs owned_pairs() const;

  SimulationConfig config_;
  ParticleStore particles_;
  MaterialTable materials_;
  std::unique_ptr<ContactLaw> law_;
  std::unique_ptr<BondLaw> bond_law_;
  BondStore bonds_;
  std::vector<Wall> walls_;
  NeighborList neighbors_;
  bool auto_skin_ = false;      ///< the scene left the skin to the solver (config skin 0)
  std::int64_t list_step_ = 0;  ///< step_ at the last list build
  std::vector<double> pair_history_;          ///< aligned with neighbors_
  std::vector<std::uint8_t> pair_in_contact_;  ///< aligned with neighbors_
  std::vector<std::vector<double>> wall_history_;  ///< per wall, per particle
  // What each pair and bond gives its two particles. The laws add what it gives particle i
  // (its first) straight into i's force: pairs and bonds are sorted by first, and each thread
  // takes all the pairs and bonds of a range of particles, so every sum keeps its order
  // whatever the threads. What it gives j is stored by particle: j's entries are
  // on_second[second_start[j] .. second_start[j + 1]), pair or bond k writes its entry at
  // second_slot[k], and j sums them in that fixed order, reading memory in sequence.
  struct ForcesByParticle {
    std::vector<ForceOnParticle> on_second;
    std::vector<std::size_t> first_start, second_start, second_slot;
    /// Indexes the pairs or bonds (first[k], second[k]) of `particles` particles; all entries zero.
    void index(std::size_t particles, const std::vector<Index>& first, const std::vector<Index>& second);
  };
  ForcesByParticle pair_forces_, bond_forces_;
  int threads_ = 1;
  // Wall candidates: (wall, particle) within reach + skin at the last list build,
  // so a step tests only those. Walls that move count toward the rebuild trigger.
  std::vector<Index> candidate_wall_, candidate_particle_;
  /// The candidates' results grouped by particle (as ForcesByParticle's entries): particle i's are
  /// candidate_result_[candidate_start_[i] .. candidate_start_[i + 1]); zero where it does not touch.
  std::vector<ContactResult> candidate_result_;
  std::vector<std::size_t> candidate_start_;
  std::vector<std::size_t> candidate_of_slot_;  ///< the candidate whose result is in each slot
  std::vector<WallScratch> wall_scratch_;
  std::vector<double> wall_travel_;  ///< distance each wall moved since the last build
  // Tools: per tool, the particles near it at the last list build, their candidate
  // triangles (CSR), and each one's contacts with their history, matched step to
  // step by mesh feature (or, when a contact slides onto a neighbouring triangle,
  // by the nearest normal).
  struct ToolContactState {
    std::vector<MeshContact> contacts;  ///< this step's, in the tool's body frame
    std::vector<double> history;        ///< history_size() doubles per contact
  };
  struct ToolCandidates {
    std::vector<Index> particle;
    std::vector<std::size_t> start;  ///< size particle.size() + 1
    std::vector<Index> triangle;
    std::vector<Eigen::Vector4d> bounds;  ///< each listed triangle's bounding sphere, beside it
    std::vector<ToolContactState> state;
    double travel = 0.0;  ///< how far any point of the tool moved since the last build
  };
  std::vector<Tool> tools_;
  std::vector<ToolCandidates> tool_candidates_;
  /// Per tool, the contact state each particle brought along at the last distribute(), by id.
  std::vector<std::unordered_map<std::int64_t, ToolContactState>> carried_tool_state_;
  std::vector<WallContact> tool_contacts_;
  std::vector<ContactResult> tool_results_;
  StepStats stats_;
  double time_ = 0.0;
  std::int64_t step_ = 0;
  bool prepared_ = false;
  bool law_ready_ = false;
  bool timestep_fixed_ = false;  ///< config_.timestep holds the step (always, without a fraction)
  bool prepared_once_ = false;
  std::size_t prepared_particles_ = 0;  ///< particles at the last prepare()
  const ContactLaw* prepared_law_ = nullptr;  ///< the law the last prepare() set up
  double checked_speed_ = 0.0;  ///< the speed prepare() checked the time step for, m/s  ///< law_->prepare() has seen the current materials
  int hist_ = 0;
  // The energy watchdog: work put in by walls and tools since the start (J), and the
  // last three blocks' largest kinetic energy, gravitational energy and work at their end.
  struct EnergyBlock {
    double kinetic, gravity, work;
    std::uint64_t particles;
  };
  double work_in_ = 0.0;
  /// Gravity's potential of the periodic wraps so far, sum of m g . (the shift of each wrap), so that
  /// the watchdog's potential is that of the unwrapped positions (a sphere wrapping along gravity
  /// does not seem to gain m g L); this rank's own particles.
  double wrapped_potential_ = 0.0;
  double block_kinetic_ = 0.0;
  int block_samples_ = 0;
  std::vector<EnergyBlock> energy_blocks_;
  ParticleStore last_good_;
  std::int64_t last_good_step_ = -1;
  double last_good_time_ = 0.0;
};


}  // namespace detail
}  // namespace firn
