// sim:run: stepping in chunks between events, firing outputs, records and
// callbacks at their due times, the progress line; and the check-mode report.
#include "scene/binding_util.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <ostream>
#include <sstream>

namespace firn::scene {

// Events fire at the first step whose time is within 1% of a step of the due
// time or past it, so that accumulated rounding never skips a due time.
constexpr double due_tolerance = 0.01;
// The most particle frames (one file each) a sim:run may write.
constexpr double max_frames_per_run = 1e5;

Schedule::Schedule(double every, double now, double dt)
    : every_(every),
      tolerance_(due_tolerance * dt),
      dt_(dt),
      next_(static_cast<std::int64_t>(std::ceil((now - tolerance_) / every))) {}

bool Schedule::due(double now) const { return static_cast<double>(next_) * every_ <= now + tolerance_; }

void Schedule::fired(double now) {
  next_ = std::max(next_, static_cast<std::int64_t>(std::floor((now + tolerance_) / every_)) + 1);
}

std::int64_t Schedule::steps_until_due(double now) const {
  const double steps = (static_cast<double>(next_) * every_ - now) / dt_ - due_tolerance;
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(steps)));
}

std::int64_t Schedule::plan_until(double end) {
  const auto last = static_cast<std::int64_t>(std::floor((end + tolerance_) / every_));
  const std::int64_t count = std::max<std::int64_t>(0, last - next_ + 1);
  next_ = std::max(next_, last + 1);
  return count;
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string format_quantity(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", x);
  return text;
}

std::string format_duration(double seconds) {
  char text[32];
  if (seconds < 120) std::snprintf(text, sizeof text, "%.0f s", seconds);
  else if (seconds < 7200) std::snprintf(text, sizeof text, "%.0f min %02.0f s", std::floor(seconds / 60), std::fmod(seconds, 60));
  else std::snprintf(text, sizeof text, "%.0f h %02.0f min", std::floor(seconds / 3600), std::fmod(seconds / 60, 60));
  return text;
}

/// About every 2 s of wall time: simulated time, % done, rates and time left. Particle-steps
/// are counted chunk by chunk: a callback may add particles between chunks (a heap being fed).
class ProgressLine {
 public:
  ProgressLine(std::ostream& out, std::int64_t total_steps, double end_time)
      : out_(out), total_(total_steps), end_time_(end_time) {}

  /// `steps` steps of `particles` particles were done.
  void add_chunk(std::int64_t steps, std::size_t particles) {
    done_ += steps;
    particle_steps_ += static_cast<double>(steps) * static_cast<double>(particles);
  }

  /// `bonds`: intact and total, shown when the scene has bonds; `removed`: particles removed by the
  /// domain and the sinks, shown once there are some.
  void update(double time, std::size_t intact = 0, std::size_t bonds = 0, std::size_t removed = 0) {
    if (seconds_since(last_) < interval_) return;
    last_ = Clock::now();
    const double elapsed = seconds_since(start_);
    const double rate = static_cast<double>(done_) / elapsed;
    const double left = rate > 0 ? static_cast<double>(total_ - done_) / rate : 0.0;
    char percent[16];
    std::snprintf(percent, sizeof percent, "%.1f%%", 100.0 * static_cast<double>(done_) / static_cast<double>(total_));
    out_ << "firn: t = " << format_quantity(time) << " of " << format_quantity(end_time_) << " s (" << percent
         << "), " << format_quantity(rate) << " steps/s, " << format_quantity(particle_steps_ / elapsed)
         << " particle-steps/s, " << format_duration(left) << " left";
    if (bonds > 0) out_ << ", bonds broken " << bonds - intact << " of " << bonds;
    if (removed > 0) out_ << ", " << removed << " particles removed";
    out_ << std::endl;
  }

  void finish(double time) {
    const double elapsed = seconds_since(start_);
    const double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0.0;
    const double particle_rate = elapsed > 0 ? particle_steps_ / elapsed : 0.0;
    out_ << "firn: ran " << done_ << " steps to t = " << format_quantity(time) << " s in " << format_quantity(elapsed)
         << " s (" << format_quantity(rate) << " steps/s, " << format_quantity(particle_rate)
         << " particle-steps/s)" << std::endl;
  }

 private:
  static constexpr double interval_ = 2.0;
  std::ostream& out_;
  std::int64_t total_, done_ = 0;
  double end_time_, particle_steps_ = 0.0;
  Clock::time_point start_ = Clock::now(), last_ = Clock::now();
};

}  // namespace

std::filesystem::path prepared_output_dir(SceneSim& sim) {
  const std::filesystem::path dir = sim.output_dir();
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw Error("cannot create output folder '" + dir.string() + "': " + error.message());
  sim.context.note_output_dir(dir);
  return dir;
}

namespace {

constexpr std::size_t few_particles_a_rank = 2000;

double column_value(SceneSim& sim, const Record& record, RecordColumn& column) {
  const Simulation& s = *sim.simulation;
  using Source = RecordColumn::Source;
  switch (column.source) {
    case Source::time: return s.time();
    case Source::step: return static_cast<double>(s.step_count());
    case Source::kinetic_energy: return s.kinetic_energy();
    case Source::bonds_intact: return static_cast<double>(s.intact_bonds());
    case Source::bonds_broken: return static_cast<double>(s.bond_count() - s.intact_bonds());
    case Source::max_speed: return s.max_speed();
    case Source::particles: return static_cast<double>(s.particle_count());
    case Source::removed: return static_cast<double>(s.stats().removed);
    case Source::contacts: return static_cast<double>(s.contact_count());
    case Source::tool: {
      const Tool& tool = s.tools().at(static_cast<std::size_t>(column.tool));
      if (column.quantity == 'x') return tool.pivot()[column.component];
      if (column.quantity == 'v') return tool.velocity()[column.component];
      // Mean over the steps since this column's last row.
      const ForceMeans means = tool.means_since(column.last_row);
      return (column.quantity == 'f' ? means.force : means.torque)[column.component];
    }
    case Source::function: break;
  }
  lua_State* L = sim.context.L;
  lua_rawgeti(L, LUA_REGISTRYINDEX, column.function_ref);
  try {
    protected_call(L, 0, 1);
  } catch (const LuaError& e) {
    if (sim.context.checkpoints->interrupted()) throw;
    throw LuaError(record.where + ": sim:record column '" + column.name + "', called at t = " +
                   format_quantity(s.time()) + " s (step " + std::to_string(s.step_count()) + "): " + e.what());
  }
  const bool is_number = lua_type(L, -1) == LUA_TNUMBER;
  const double value = lua_tonumber(L, -1);
  const std::string got = describe_value(L, -1);
  lua_pop(L, 1);
  if (!is_number)
    throw ArgError("record column '" + column.name + "' (sim:record at " + record.where + ") returned " + got +
                   ", not a number");
  return value;
}

void append_row(SceneSim& sim, Record& record) {
  std::vector<double> row;
  row.reserve(record.columns.size());
  for (auto& column : record.columns) row.push_back(column_value(sim, record, column));  // (on every rank)
  if (sim.simulation->rank() != 0) return;  // rank 0 writes the records
  if (!record.table) {
    std::vector<std::string> names;
    for (const auto& column : record.columns) names.push_back(column.name);
    record.table = std::make_unique<io::CsvTable>(prepared_output_dir(sim) / record.file, std::move(names));
  }
  record.table->append(row);
}

void flush_records(SceneSim& sim) {
  for (auto& record : sim.records)
    if (record.table) record.table->flush();
}

/// The box an infinite wall is drawn across: the particles' (over the ranks), widened by 5 % of its
/// largest side and two of the largest radii; with no particles, the tools' and walls' anchor points.
std::pair<Vec3, Vec3> wall_extent(const SceneSim& sim) {
  const Simulation& s = *sim.simulation;
  const ParticleStore& p = s.particles();
  constexpr double inf = std::numeric_limits<double>::infinity();
  // lo, -hi and the largest radius, so that one min and one max reduce them over the ranks
  double least[3] = {inf, inf, inf}, most[4] = {-inf, -inf, -inf, 0.0};
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & ParticleStore::ghost) continue;
    for (int k = 0; k < 3; ++k) {
      least[k] = std::min(least[k], p.position[i][k]);
      most[k] = std::max(most[k], p.position[i][k]);
    }
    most[3] = std::max(most[3], p.radius[i]);
  }
  if (const auto& ranks = sim.context.options.communicator) {
    ranks->min(least, 3);
    ranks->max(most, 4);
  }
  Vec3 lo(least[0], least[1], least[2]), hi(most[0], most[1], most[2]);
  if (!(lo.x() <= hi.x())) {  // no particles
    const auto include = [&](const Vec3& x) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    };
    for (const Tool& tool : s.tools()) include(tool.position);
    for (const Wall& wall : s.walls()) include(wall.kind == Wall::Kind::plane ? wall.plane.point : wall.cylinder.point);
  }
  const double pad = std::max({0.05 * (hi - lo).maxCoeff(), 2.0 * most[3], 1e-3});
  return {lo - Vec3::Constant(pad), hi + Vec3::Constant(pad)};
}

/// Fires what is due at the current time: records and the particle frame
/// observe the state first, then the callbacks may change it.
void fire_due_events(SceneSim& sim) {
  const Simulation& s = *sim.simulation;
  const double now = s.time();
  // Index loops: a column function or callback may declare more records or callbacks.
  for (std::size_t k = 0; k < sim.records.size(); ++k) {
    Record& record = sim.records[k];
    if (!record.schedule.due(now)) continue;
    record.schedule.fired(now);
    append_row(sim, record);
  }
  if (sim.output && sim.output->schedule.due(now)) {
    ParticleOutput& output = *sim.output;
    output.schedule.fired(now);
    if (!output.writer) {
      output.writer = std::make_unique<io::ParticleSeriesWriter>(prepared_output_dir(sim), "particles", output.fields);
      output.writer->set_piece(s.rank(), s.ranks());
    }
    // Split over ranks, each rank writes its own particles and the bonds whose anchor (the particle
    // of lower id) it owns (bond_count is the same on every rank: each writes its piece of every frame).
    const bool split = sim.context.options.communicator != nullptr;
    const bool bonded = s.bond_count() > 0;
    std::vector<int> intact;
    ParticleStore mine;
    if (split) mine = s.owned_particles(bonded ? &intact : nullptr);
    else if (bonded) intact = s.intact_bond_count();
    output.writer->write(split ? mine : s.particles(), now, bonded ? &intact : nullptr);
    if (bonded) {
      if (!output.bond_writer) {
        output.bond_writer = std::make_unique<io::BondSeriesWriter>(prepared_output_dir(sim), "bonds");
        output.bond_writer->set_piece(s.rank(), s.ranks());
      }
      const BondStore own = split ? s.owned_bonds() : BondStore{};
      output.bond_writer->write(s.particles(), split ? own : s.bonds(), now, s.config().domain.periodic_box());
    }
    auto& tools = sim.simulation->tools();
    output.tool_writers.resize(tools.size());
    sim.simulation->sum_tool_triangle_forces();  // (over the ranks; every rank)
    for (std::size_t t = 0; t < tools.size(); ++t) {
      if (s.rank() != 0) {  // rank 0 writes the tools
        tools[t].reset_triangle_forces();
        continue;
      }
      if (!output.tool_writers[t])
        output.tool_writers[t] = std::make_unique<io::ToolSeriesWriter>(prepared_output_dir(sim), tools[t].name);
      output.tool_writers[t]->write(tools[t], now);
    }
    if (!s.walls().empty()) {
      const auto [lo, hi] = wall_extent(sim);  // (over the ranks; every rank)
      if (s.rank() == 0) {  // rank 0 writes the walls
        if (!output.wall_writer) output.wall_writer = std::make_unique<io::WallSeriesWriter>(prepared_output_dir(sim));
        output.wall_writer->write(s.walls(), lo, hi, now);
      }
    }
    flush_records(sim);
  }
  lua_State* L = sim.context.L;
  for (std::size_t k = 0; k < sim.callbacks.size(); ++k) {
    Callback& callback = sim.callbacks[k];
    if (!callback.schedule.due(now)) continue;
    callback.schedule.fired(now);
    lua_rawgeti(L, LUA_REGISTRYINDEX, callback.function_ref);
    lua_rawgeti(L, LUA_REGISTRYINDEX, sim.self_ref);
    try {
      protected_call(L, 1, 0);
    } catch (const LuaError& e) {
      if (sim.context.checkpoints->interrupted()) throw;  // an interrupt, not the callback's error
      throw LuaError(callback.where + ": sim:every callback, called at t = " + format_quantity(now) + " s (step " +
                     std::to_string(s.step_count()) + "): " + e.what());
    }
  }
}

std::int64_t steps_to_next_event(const SceneSim& sim) {
  const double now = sim.simulation->time();
  std::int64_t steps = INT64_MAX;
  if (sim.output) steps = std::min(steps, sim.output->schedule.steps_until_due(now));
  for (const auto& record : sim.records) steps = std::min(steps, record.schedule.steps_until_due(now));
  for (const auto& callback : sim.callbacks) steps = std::min(steps, callback.schedule.steps_until_due(now));
  return steps;
}

/// After a blow-up: the particles at the last sound watchdog pass, as DIR/last_good.pvd;
/// returns the sentence that says where, or why not.
std::string write_last_good_state(SceneSim& sim) {
  const Simulation& s = *sim.simulation;
  const ParticleStore* good = s.last_good_state();
  if (!good) return " (no sound state was saved: the watchdog saves one every 1000 steps)";
  try {
    io::ParticleSeriesWriter writer(prepared_output_dir(sim), "last_good");
    const std::filesystem::path file = writer.write(*good, s.last_good_time());
    std::ostringstream o;
    o << ". The last sound state (step " << s.last_good_step() << ", t = " << format_quantity(s.last_good_time())
      << " s) is in " << file.string();
    return o.str();
  } catch (const std::exception& e) {
    return std::string(" (the last sound state could not be written: ") + e.what() + ")";
  }
}

struct RunningFlag {
  explicit RunningFlag(bool& flag) : flag_(flag) { flag_ = true; }
  ~RunningFlag() { flag_ = false; }
  bool& flag_;
};

std::string join(const std::vector<std::string>& items) {
  std::string text;
  for (const auto& item : items) text += (text.empty() ? "" : ", ") + item;
  return text.empty() ? "none" : text;
}

std::string option_text(const OptionValue& value) {
  if (const double* x = std::get_if<double>(&value)) return format_number(*x);
  if (const bool* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  return "\"" + std::get<std::string>(value) + "\"";
}

void report_stage(SceneSim& sim, std::int64_t steps, const std::string& where) {
  std::ostream& out = sim.context.out;
  const Simulation& s = *sim.simulation;
  const double dt = s.config().timestep;
  const double start = sim.planned_time, end = start + static_cast<double>(steps) * dt;

  std::vector<std::string> materials, walls, tools, options;
  for (const auto& m : s.materials().all()) materials.push_back(m.name);
  for (const auto& w : s.walls()) walls.push_back(w.name);
  for (const auto& t : s.tools())
    tools.push_back(t.name + " (" + std::to_string(t.mesh.triangle_count()) + " triangles, " +
                    std::to_string(t.stages().size()) + " stage(s))");
  for (const auto& [name, value] : sim.contact_options) options.push_back(name + " = " + option_text(value));
  const TimeStepReport ts = s.time_step_report();

  out << "check: " << where << ": sim:run, simulation " << sim.number << ", run " << sim.runs << "\n"
      << "  particles: " << s.particles().size() << " (materials: " << join(materials) << "), bonds: "
      << s.bonds().size() << (s.bond_law() ? " (" + s.bond_law()->name() + ")" : std::string()) << "\n"
      << "  walls: " << s.walls().size() << " (" << join(walls) << "), tools: " << s.tools().size() << " ("
      << join(tools) << ")\n"
      << "  domain: " << s.config().domain.describe() << ", sinks: " << s.sinks().size() << "\n"
      << "  contact law: " << sim.contact << (options.empty() ? "" : " with ") << (options.empty() ? "" : join(options))
      << "\n"
      << "  time step: " << format_quantity(ts.chosen) << " s = " << format_quantity(ts.fraction())
      << " x critical " << format_quantity(ts.critical) << " s, limited by " << ts.limited_by << " (rayleigh "
      << format_quantity(ts.rayleigh) << " s, contact " << format_quantity(ts.contact) << " s at "
      << format_quantity(ts.speed) << " m/s, bonds " << format_quantity(ts.bond) << " s)\n"
      << "  run: " << format_quantity(static_cast<double>(steps) * dt) << " s = " << steps << " steps, t = "
      << format_quantity(start) << " to " << format_quantity(end) << " s\n";
  if (sim.output) {
    const auto& f = sim.output->fields;
    std::vector<std::string> fields{"id", "radius"};
    if (f.velocity) fields.push_back("velocity");
    if (f.angular_velocity) fields.push_back("angular_velocity");
    if (f.force) fields.push_back("force");
    if (f.material) fields.push_back("material");
    const std::int64_t frames = sim.output->schedule.plan_until(end);
    out << "  output: " << (sim.output_dir() / "particles.pvd").string() << " every "
        << format_quantity(sim.output->schedule.every()) << " s, " << frames << " frames (" << join(fields) << ")";
    if (s.bond_count() > 0) out << ", bonds.pvd (broken, break_time, stress_ratio, normal_force, shear_force, ...)";
    for (const auto& t : s.tools()) out << ", " << io::ToolSeriesWriter::series_name(t.name) << ".pvd";
    if (!s.walls().empty()) out << ", walls.pvd";
    out << "\n";
  }
  for (auto& record : sim.records) {
    std::vector<std::string> columns;
    for (const auto& c : record.columns) columns.push_back(c.name);
    const std::int64_t rows = record.schedule.plan_until(end);
    out << "  record: " << (sim.output_dir() / record.file).string() << " every "
        << format_quantity(record.schedule.every()) << " s, " << rows << " rows (" << join(columns) << ")\n";
  }
  for (auto& callback : sim.callbacks) {
    const std::int64_t calls = callback.schedule.plan_until(end);
    out << "  callback: function at " << callback.where << ", every " << format_quantity(callback.schedule.every()) << " s, "
        << calls << " calls\n";
  }
  out << std::flush;
  sim.planned_time = end;
  sim.planned_steps += steps;
}

}  // namespace

void run_stage(SceneSim& sim, std::int64_t steps, const std::string& where) {
  SceneContext& context = sim.context;
  if (sim.running) throw ArgError("cannot run a simulation from inside its own running sim:run");
  if (sim.runs == 0) context.check_sets_declared("before the first sim:run");
  Simulation& s = *sim.simulation;
  for (std::size_t t = 0; t < s.tools().size(); ++t) {
    check_tool_size(sim, t);
    s.tools()[t].track_triangle_forces = sim.output.has_value();  // per-triangle sums only for the output
  }
  sim.prepare();  // refuses a bad time step before anything is written
  if (sim.output) {
    // At most a frame a step; a run that would write more files than anyone can open is a mistake.
    const double every = std::max(sim.output->schedule.every(), s.config().timestep);
    const double frames = std::floor(static_cast<double>(steps) * s.config().timestep / every) + 1;
    if (frames > max_frames_per_run)
      throw ArgError("sim:output (at " + sim.output->where + ") every " + format_quantity(sim.output->schedule.every()) +
                     " s would write about " + format_quantity(frames) + " frames (files) in this run of " +
                     format_quantity(static_cast<double>(steps) * s.config().timestep) + " s, more than " +
                     format_quantity(max_frames_per_run) + ": give a larger every");
  }
  ++sim.runs;
  if (context.options.check_only) {
    report_stage(sim, steps, where);
    return;
  }
  Checkpoints& checkpoints = *context.checkpoints;
  checkpoints.run_started();
  if (checkpoints.skips_finished_run()) {  // resuming: this run finished before the checkpoint
    checkpoints.skip_finished_run(sim, where);
    return;
  }
  RunningFlag running(sim.running);
  RunSpan span{s.step_count(), s.step_count() + steps};
  const bool resumed = checkpoints.resumes_here();
  if (resumed) span = checkpoints.resume_run(sim, where);
  const double dt = s.config().timestep;
  context.outcome.timestep_fraction = std::max(context.outcome.timestep_fraction, s.time_step_report().fraction());
  if (sim.runs == 1 && !resumed) {
    const TimeStepReport ts = s.time_step_report();
    context.progress << "firn: " << s.particle_count() << " particles, " << s.bond_count() << " bonds; time step "
                     << format_quantity(ts.chosen) << " s = " << format_quantity(ts.fraction()) << " x critical "
                     << format_quantity(ts.critical) << " s (limited by " << ts.limited_by << ")\n";
    if (s.config().domain.bounded()) context.progress << "firn: domain " << s.config().domain.describe() << "\n";
    // Too many ranks for the particles: a rank of n particles has about 7 n^(2/3) ghosts of 1 mm
    // snow (docs/cluster.md's model), as many as its own particles near 2,000.
    const std::size_t per_rank = s.particle_count() / static_cast<std::size_t>(s.ranks());
    if (s.ranks() > 1 && per_rank < few_particles_a_rank)
      context.warnings << "firn: warning: " << s.particle_count() << " particles over " << s.ranks()
                       << " MPI ranks is " << per_rank << " a rank: below about " << few_particles_a_rank
                       << " a rank each rank holds about as many ghosts as particles, and the exchange "
                          "costs more than the ranks save; run fewer ranks (docs/cluster.md)\n";
  }
  if (!resumed) fire_due_events(sim);  // a resumed run's events at its start had fired
  const std::int64_t left = span.last_step - s.step_count();
  if (context.options.verbose)
    context.progress << "firn: sim:run at " << where << ": simulation " << sim.number << ", run " << sim.runs << ", "
                     << left << " steps of " << format_quantity(dt) << " s, t = " << format_quantity(s.time())
                     << " to " << format_quantity(s.time() + static_cast<double>(left) * dt) << " s, "
                     << s.particle_count() << " particles" << std::endl;
  ProgressLine progress(context.progress, left, s.time() + static_cast<double>(left) * dt);
  // Chunks of about 0.2 s of wall time keep the progress line and the clock checks cheap. (Over MPI
  // ranks every rank steps the chunks rank 0 chose, so that they meet between chunks to agree on
  // checkpoints and interrupts; the particles of the rate are counted once, here, over the ranks.)
  const std::size_t all_particles = context.options.communicator ? s.particle_count() : 0;
  std::int64_t chunk = 1;
  while (s.step_count() < span.last_step) {
    const std::int64_t n = std::min({span.last_step - s.step_count(), chunk, steps_to_next_event(sim)});
    const Clock::time_point started = Clock::now();
    const std::size_t particles = context.options.communicator ? all_particles : s.particles().size();
    try {
      s.run_steps(n);
    } catch (const BlowUp& e) {
      context.outcome.blew_up = true;
      throw Error(std::string(e.what()) + write_last_good_state(sim));
    }
    const double elapsed = seconds_since(started);
    context.outcome.steps += n;
    context.outcome.particle_steps += static_cast<double>(n) * static_cast<double>(particles);
    context.outcome.stepping_seconds += elapsed;
    progress.add_chunk(n, particles);
    const double wanted = elapsed > 0 ? 0.2 * static_cast<double>(n) / elapsed : 2.0 * static_cast<double>(chunk);
    chunk = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::min(wanted, 2.0 * static_cast<double>(chunk) + 1)));
    if (Communicator* ranks = context.options.communicator.get()) {
      double chosen = ranks->rank() == 0 ? static_cast<double>(chunk) : 0.0;
      ranks->max(&chosen, 1);
      chunk = static_cast<std::int64_t>(chosen);
    }
    fire_due_events(sim);
    // (The counts over all the ranks: a rank's own store misses the bonds of the others.)
    const std::size_t bonds = s.bond_count();
    progress.update(s.time(), bonds > 0 ? s.intact_bonds() : 0, bonds, s.stats().removed);
    if (s.step_count() < span.last_step) checkpoints.between_chunks(sim, span, where);
  }
  flush_records(sim);
  progress.finish(s.time());
  checkpoints.run_finished();
}

void report_check_summary(SceneContext& context) {
  std::ostream& out = context.out;
  std::vector<std::string> plugins;
  const auto files = context.plugins.discover();
  for (const auto& name : context.plugins.loaded()) {
    const auto file = std::find_if(files.begin(), files.end(), [&](const PluginFile& f) { return f.name == name; });
    plugins.push_back(name + (file == files.end() ? " (built in)" : " (" + file->path.string() + ")"));
  }
  int runs = 0;
  std::int64_t steps = 0;
  for (const auto& sim : context.sims) runs += sim.runs, steps += sim.planned_steps;
  out << "check: plugins loaded: " << join(plugins) << "\n"
      << "check: results it reports: " << join(context.result_names) << "\n"
      << "check: ok, " << context.sims.size() << " simulation(s), " << runs << " run(s), " << steps
      << " steps in all; nothing was stepped or written\n"
      << std::flush;
}

}  // namespace firn::scene
