#pragma once
// The Simulation owns the state (particles, materials, walls, contact history)
// and advances it with velocity Verlet. It knows nothing of scenes or files:
// callers step it and read it.
#include <firn/bond.hpp>
#include <firn/communicator.hpp>
#include <firn/contact.hpp>
#include <firn/domain.hpp>
#include <firn/insertion.hpp>
#include <firn/neighbor.hpp>
#include <firn/packing.hpp>
#include <firn/state_stream.hpp>
#include <firn/timestep.hpp>
#include <firn/tool.hpp>
#include <firn/wall.hpp>

#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace firn {

namespace detail {
class Engine;  // solver/src/engine/engine.hpp
}

struct SimulationConfig {
  double timestep = 1e-7;             ///< s; ignored when timestep_fraction > 0
  /// > 0: the step is this fraction of the critical step (time_step_report().critical),
  /// fixed by the first call of Simulation::timestep() (or prepare()) from what the
  /// simulation holds then: add particles, bonds and materials before.
  double timestep_fraction = 0.0;
  Vec3 gravity = Vec3::Zero();        ///< m/s^2
  double skin = 0.0;                  ///< m; 0 chooses it as the run goes (Simulation::choose_skin)
  int sort_every = 20;                ///< re-sort for locality (NeighborList::locality_order) every N list builds (0: never)
  double expected_speed = 0.0;        ///< m/s for the contact time-step limit; 0 derives it
  bool unsafe_timestep = false;       ///< allow a step above the critical one
  /// Particles added (at the start, or between runs: a heap being fed) may overlap another particle,
  /// a wall or a tool by at most this fraction of the smaller radius; prepare() refuses more, naming the
  /// particles and the overlap, as it does a particle that starts behind an infinite plane wall.
  /// Infinity: not checked (the solver's own default; the scene layer sets 0.01).
  double max_start_overlap = std::numeric_limits<double>::infinity();
  int threads = 0;                    ///< 0 leaves OpenMP's default
  /// The box the particles live in and what each face does (firn/domain.hpp); every face open
  /// (the default): unbounded. Particles that leave through a remove face are deleted at the next
  /// list build (within half the skin of the face).
  Domain domain;
  /// The ranks of a distributed run (firn/communicator.hpp), or nullptr: one process. Each rank
  /// then holds the particles it owns and ghosts of its neighbours' (flagged ghost).
  std::shared_ptr<Communicator> communicator;
};

/// A region that removes every particle whose centre enters it (at the next list build).
struct Sink {
  std::string name;
  PackingRegion region;
  std::size_t removed = 0;  ///< particles it removed since the start
};

/// Wall-clock seconds spent per phase, and counters.
struct StepStats {
  double neighbor = 0, pairs = 0, walls = 0, tools = 0, integrate = 0;
  std::size_t steps = 0, rebuilds = 0, sorts = 0;
  std::size_t pairs_listed = 0, pairs_touching = 0, wall_touching = 0, tool_touching = 0;
  std::size_t tool_candidates = 0;  ///< (particle, triangle) candidates of the tools at the last list build
  double bonds = 0;            ///< seconds in the bond pass (inside `pairs`' parallel region)
  std::size_t bonds_broken = 0;  ///< bonds broken since the start
  std::size_t removed = 0;       ///< particles removed since the start (remove faces and sinks)
  double halo = 0;               ///< seconds in the halo phase and the ranks' rebuild vote (a distributed run)
  std::size_t ghosts = 0;        ///< ghost particles at the last list build (a distributed run)
};

/// The watchdog stopped a run that blew up (see Simulation::check_state).
class BlowUp : public Error {
 public:
  using Error::Error;
};

/// A simulation: particles, materials, laws, bonds, walls and tools, advanced in time by
/// velocity Verlet (the step's phases: solver/src/engine/step.cpp). This is the API a scene
/// layer needs; the state and the step live in the engine behind it (solver/src/engine).
class Simulation {
 public:
  explicit Simulation(SimulationConfig config);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const SimulationConfig& config() const;
  /// The integration step (s); with config().timestep_fraction > 0 the first call fixes it
  /// (throws firn::Error when there is nothing to take the critical step from yet).
  double timestep();
  bool timestep_fixed() const;
  ParticleStore& particles();
  const ParticleStore& particles() const;
  MaterialTable& materials();
  const MaterialTable& materials() const;

  void set_contact_law(std::unique_ptr<ContactLaw> law);
  const ContactLaw* contact_law() const;

  void set_bond_law(std::unique_ptr<BondLaw> law);
  const BondLaw* bond_law() const;
  /// Bonds every pair of `group` particles whose centres are closer than `distance` (m);
  /// returns the number of bonds made.
  std::size_t add_bonds(const std::vector<Index>& group, double distance, const BondParameters& parameters);
  /// Bonds every pair of `group` particles whose centres are closer than `factor` x (Ri + Rj), the
  /// pair's own contact distance (the paper's 1.1 diameters, for spheres of any sizes); returns the count.
  std::size_t add_bonds_within(const std::vector<Index>& group, double factor, const BondParameters& parameters);
  const BondStore& bonds() const;
  /// Intact bonds per particle (for output).
  std::vector<int> intact_bond_count() const;

  Index add_wall(Wall wall);
  std::vector<Wall>& walls();
  const std::vector<Wall>& walls() const;

  /// Adds a sink; throws firn::Error for a region that is not valid.
  Index add_sink(Sink sink);
  const std::vector<Sink>& sinks() const;
  /// Adds a built-in insertion (firn/insertion.hpp); throws firn::Error for bad fields or a region
  /// too small for the rate.
  Index add_insertion(Insertion insertion);
  const std::vector<Insertion>& insertions() const;

  /// Adds a rigid mesh tool; its mesh is in its body frame (see Tool).
  Index add_tool(Tool tool);
  std::vector<Tool>& tools();
  const std::vector<Tool>& tools() const;

  /// Checks the set-up and the time step; throws firn::Error with the reason.
  /// Called by the first step; callable earlier (e.g. `firn check`).
  void prepare();
  TimeStepReport time_step_report() const;

  /// Advances by one step, or by n, with the production step (threads, lanes).
  void step();
  void run_steps(std::int64_t n);
  /// Advances by n steps with the plain reference step: one thread, one particle at a time,
  /// each phase in turn (the executable specification the production step is tested against).
  void run_reference_steps(std::int64_t n);

  double time() const;
  std::int64_t step_count() const;
  const StepStats& stats() const;
  int threads() const;

  double kinetic_energy() const;  ///< translational + rotational, J
  /// Gravity's potential energy, -sum m g . x, J, from an arbitrary zero (the origin); on periodic
  /// axes of the unwrapped positions (a sphere that wraps along gravity keeps falling, not gaining).
  double gravity_potential() const;
  double max_speed() const;       ///< m/s
  const NeighborList& neighbors() const;
  /// The particles at the last watchdog pass that found them sound (every 1000 steps
  /// and at every neighbour-list build),
  /// for the caller to write after a BlowUp; nullptr before the first pass.
  const ParticleStore* last_good_state() const;
  std::int64_t last_good_step() const;
  double last_good_time() const;
  /// History of the pair k of neighbors() (history_size() doubles).
  const double* pair_history(std::size_t k) const;

  // A distributed run (config().communicator): particles() holds this rank's own particles
  // and ghosts. The counts and look-ups below are over every rank, the same on each, and every
  // rank must call them at the same point of its script; for one process they are local.
  int rank() const;   ///< 0 for one process
  int ranks() const;  ///< 1 for one process
  std::size_t particle_count() const;     ///< particles (ghosts not counted)
  std::size_t contact_count() const;      ///< touching pairs (counted from the positions over ranks), walls, tools
  std::size_t intact_bonds() const;
  std::size_t bond_count() const;
  struct ParticleView {
    Vec3 position, velocity, angular_velocity;
    double radius;
  };
  /// Particle `id` from the rank that owns it; false when no rank holds it (removed).
  bool find_particle(std::int64_t id, ParticleView& out) const;
  /// Every particle whose centre is in `region`, from every rank, ordered by id: one exchange
  /// for all of them (a scene's measurement over many particles; not one find_particle each).
  struct ParticleRow {
    std::int64_t id;
    ParticleView view;
  };
  std::vector<ParticleRow> particles_in(const PackingRegion& region) const;
  /// This rank's own particles (no ghosts), and with `intact` each one's intact bonds.
  ParticleStore owned_particles(std::vector<int>* intact = nullptr) const;
  /// The bonds whose first particle this rank owns (their indices are particles()', ghosts
  /// included): each bond on one rank.
  BondStore owned_bonds() const;
  /// The tools' per-triangle force sums (Tool::triangle_force_sum) over the ranks, before a tool
  /// frame is written (each rank sums its own particles' contacts).
  void sum_tool_triangle_forces();

  /// The whole evolving state (particles, contact and bond history, neighbour and
  /// candidate lists, walls, tools, counters) for a checkpoint: read_state() of it
  /// continues the run bit for bit.
  void write_state(StateWriter& out) const;
  /// Restores write_state()'s bytes into a simulation set up the same way (materials,
  /// walls, tools and laws); throws firn::Error naming what does not match.
  void read_state(StateReader& in);

 private:
  std::unique_ptr<detail::Engine> engine_;
};

}  // namespace firn
