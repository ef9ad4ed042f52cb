// Solver checkpoints: Simulation::write_state() at step N, read_state() into a
// simulation set up the same way, and the two runs go on bit for bit (positions,
// velocities, forces, contact and bond history, tools, counters); read_state()
// refuses a checkpoint of another set-up, or a cut one, with a firn::Error that
// says why.
#include "bond_helpers.hpp"
#include "physics_helpers.hpp"
#include "tool_helpers.hpp"

#include <catch2/catch.hpp>

#include <cstdlib>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>

using firn::Index;
using firn::Vec3;
using namespace firn_test;

namespace {

constexpr double g = 9.81;

bool verbose() { return std::getenv("FIRN_TEST_VERBOSE") != nullptr; }

std::string show(const Vec3& v) {
  std::ostringstream o;
  o.precision(17);
  o << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return o.str();
}

/// The first quantity in which two simulations' evolving state differs (exact
/// comparison, no tolerance), or "" when none does.
std::string first_difference(const firn::Simulation& a, const firn::Simulation& b) {
  std::ostringstream o;
  o.precision(17);
  if (a.step_count() != b.step_count()) return "step_count()";
  if (a.time() != b.time()) {
    o << "time(): " << a.time() << " vs " << b.time();
    return o.str();
  }
  const firn::ParticleStore &p = a.particles(), &q = b.particles();
  if (p.size() != q.size()) return "particle count";
  auto vec = [&](const char* what, std::size_t i, const Vec3& x, const Vec3& y) {
    if (x == y) return false;
    o << "particle " << i << " (id " << p.id[i] << ") " << what << ": " << show(x) << " vs " << show(y);
    return true;
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.id[i] != q.id[i]) {
      o << "particle order: index " << i << " holds id " << p.id[i] << " vs " << q.id[i];
      return o.str();
    }
    if (vec("position", i, p.position[i], q.position[i]) || vec("velocity", i, p.velocity[i], q.velocity[i]) ||
        vec("angular velocity", i, p.angular_velocity[i], q.angular_velocity[i]) ||
        vec("force", i, p.force[i], q.force[i]) || vec("torque", i, p.torque[i], q.torque[i]))
      return o.str();
  }
  for (std::size_t w = 0; w < a.walls().size(); ++w) {
    const firn::Wall &x = a.walls()[w], &y = b.walls()[w];
    if (x.plane.point != y.plane.point || x.cylinder.point != y.cylinder.point) return "wall '" + x.name + "' position";
    if (x.force != y.force) return "wall '" + x.name + "' force: " + show(x.force) + " vs " + show(y.force);
  }
  for (std::size_t t = 0; t < a.tools().size(); ++t) {
    const firn::Tool &x = a.tools()[t], &y = b.tools()[t];
    const std::string tool = "tool '" + x.name + "' ";
    if (x.position != y.position) return tool + "position: " + show(x.position) + " vs " + show(y.position);
    if (x.orientation.coeffs() != y.orientation.coeffs()) return tool + "orientation";
    if (x.velocity() != y.velocity()) return tool + "velocity: " + show(x.velocity()) + " vs " + show(y.velocity());
    if (x.angular_velocity() != y.angular_velocity()) return tool + "angular velocity";
    if (x.stage() != y.stage()) return tool + "stage";
    if (x.force != y.force) return tool + "force: " + show(x.force) + " vs " + show(y.force);
    if (x.torque != y.torque) return tool + "torque: " + show(x.torque) + " vs " + show(y.torque);
    if (x.force_sum != y.force_sum) return tool + "force_sum: " + show(x.force_sum) + " vs " + show(y.force_sum);
    if (x.torque_sum != y.torque_sum) return tool + "torque_sum";
    if (x.summed_steps != y.summed_steps) return tool + "summed_steps";
    if (x.triangle_steps != y.triangle_steps || x.triangle_force_sum != y.triangle_force_sum)
      return tool + "triangle force sums";
  }
  const firn::BondStore &s = a.bonds(), &r = b.bonds();
  if (s.size() != r.size()) return "bond count";
  for (std::size_t k = 0; k < s.size(); ++k) {
    const std::string bond = "bond " + std::to_string(k) + " ";
    if (s.first[k] != r.first[k] || s.second[k] != r.second[k]) return bond + "particles";
    if (s.broken[k] != r.broken[k] || s.break_time[k] != r.break_time[k]) return bond + "broken / break_time";
    if (s.normal_force[k] != r.normal_force[k] || s.shear_force[k] != r.shear_force[k]) return bond + "force";
    if (s.twist_moment[k] != r.twist_moment[k] || s.bend_moment[k] != r.bend_moment[k]) return bond + "moment";
    if (s.stress_ratio[k] != r.stress_ratio[k]) return bond + "stress_ratio";
  }
  if (a.neighbors().first != b.neighbors().first || a.neighbors().second != b.neighbors().second)
    return "neighbour list";
  const firn::StepStats &x = a.stats(), &y = b.stats();
  if (x.steps != y.steps || x.rebuilds != y.rebuilds || x.sorts != y.sorts) return "stats: steps, rebuilds or sorts";
  if (x.pairs_listed != y.pairs_listed || x.pairs_touching != y.pairs_touching || x.wall_touching != y.wall_touching ||
      x.tool_touching != y.tool_touching || x.tool_candidates != y.tool_candidates ||
      x.bonds_broken != y.bonds_broken)
    return "stats: contact or bond counters";
  return "";
}

std::string checkpoint(const firn::Simulation& sim) {
  firn::StateWriter out;
  sim.write_state(out);
  return out.bytes();
}

void restore(firn::Simulation& sim, const std::string& bytes) {
  firn::StateReader in(bytes, "test checkpoint");
  sim.read_state(in);
  REQUIRE(in.at_end());
}

/// Steps a and b side by side `steps` times; returns the step after the checkpoint at
/// which they first differ, and what differs (0 and "" when they never do).
std::pair<std::int64_t, std::string> lockstep(firn::Simulation& a, firn::Simulation& b, std::int64_t steps,
                                              const std::function<void(std::int64_t)>& each = {}) {
  std::string diff = first_difference(a, b);
  if (!diff.empty()) return {0, "right after read_state: " + diff};
  for (std::int64_t k = 1; k <= steps; ++k) {
    a.step();
    b.step();
    if (each) each(k);
    diff = first_difference(a, b);
    if (!diff.empty()) return {k, diff};
  }
  return {0, ""};
}

/// Pairs of the neighbour list whose contact history (tangential and rolling springs) is not zero.
std::size_t pairs_with_history(const firn::Simulation& sim) {
  const int hs = sim.contact_law()->history_size();
  std::size_t count = 0;
  for (std::size_t k = 0; k < sim.neighbors().first.size(); ++k) {
    const double* h = sim.pair_history(k);
    for (int c = 0; c < hs; ++c)
      if (h[c] != 0.0) {
        ++count;
        break;
      }
  }
  return count;
}

// ---------------------------------------------------------------------------------------------
// 1. Settling
// ---------------------------------------------------------------------------------------------

/// 360 soft ice spheres with friction and rolling resistance dropped from a jittered
/// lattice into a box of plane walls whose lid comes down slowly (it never reaches
/// them, but its travel triggers list builds); re-sorted every 3rd list build. One
/// thread: two only add contention on a shared test machine (thread determinism is
/// test_parallel.cpp's).
std::unique_ptr<firn::Simulation> settling_scene() {
  const firn::Material m = ice(0.2, 0.5, 0.1, 1e7);
  auto cfg = config(1e-5, Vec3(0, 0, -g), 1);
  cfg.sort_every = 3;
  auto sim = make_simulation("hertz_mindlin", cfg, {{"rolling", std::string("epsd2")}});
  const Index mat = sim->materials().add(m);
  const double spacing = 1.1e-3;
  const int nx = 6, ny = 6, nz = 10;
  add_box(*sim, Vec3::Zero(), spacing * Vec3(nx, ny, nz + 2), mat);
  sim->walls()[5].velocity = Vec3(0, 0, -0.01);  // the lid
  for (const auto& [x, r] : jittered_lattice(nx, ny, nz, Vec3::Zero(), spacing, 0.4e-3, 0.5e-3, 11))
    sim->particles().add(x, r, m.density, mat);
  return sim;
}

// ---------------------------------------------------------------------------------------------
// 2. Bonded sample under a tool
// ---------------------------------------------------------------------------------------------

constexpr double press_speed = 0.05;      // m/s
constexpr double press_duration = 2.0e-3;  // s: the first stage; the servo follows

/// 216 bonded ice spheres (a 6 x 6 x 6 jittered lattice, weak bonds that break in
/// compression too) on an analytic floor, under gravity; a meshed plate comes down on
/// them at constant speed, then a servo takes over (its 20 N target is far above what
/// the sample carries: it goes on at about half speed, set by the force), and bonds
/// break. A small skin rebuilds (and re-sorts) the list often. The plate sums its
/// per-triangle forces.
std::unique_ptr<firn::Simulation> bonded_scene() {
  const firn::Material m = ice(0.3, 0.5, 0.1, 1e8);
  auto cfg = config(1e-6, Vec3(0, 0, -g), 1);
  cfg.sort_every = 2;
  cfg.skin = 1e-5;
  auto sim = make_simulation("hertz_mindlin", cfg, {{"rolling", std::string("epsd2")}});
  const Index mat = sim->materials().add(m);
  auto& p = sim->particles();
  const double s0 = 1e-3, rmin = 0.46e-3, rmax = 0.49e-3;
  for (const auto& [x, r] : jittered_lattice(6, 6, 6, Vec3(0, 0, 0.02e-3), s0, rmin, rmax, 99))
    p.add(x, r, m.density, mat);
  std::vector<Index> all(p.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<Index>(i);
  sim->set_bond_law(make_bond_law({{"compression_breaks", true}}));
  firn::BondParameters bp;
  bp.radius_ratio = 0.5;
  bp.normal_strength = bp.shear_strength = 2e5;
  bp.damping = 0.1;
  sim->add_bonds(all, 1.1 * (rmin + rmax), bp);
  sim->add_wall(plane_wall("floor", Vec3::Zero(), Vec3::UnitZ(), mat));
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.position[i].z() + p.radius[i]);
  firn::Tool plate = make_tool("plate", plate_mesh(4e-3, 6), mat, Vec3(3e-3, 3e-3, top + 2e-5));
  firn::ToolMotion press;
  press.name = "press";
  press.velocity = Vec3(0, 0, -press_speed);
  press.duration = press_duration;
  firn::ToolMotion servo;
  servo.name = "hold";
  servo.kind = firn::ToolMotion::Kind::servo;
  servo.axis = -Vec3::UnitZ();
  servo.target_force = 20.0;  // N
  servo.max_speed = press_speed;
  plate.set_motion({press, servo}, 0.0);
  plate.track_triangle_forces = true;
  sim->add_tool(std::move(plate));
  return sim;
}

// ---------------------------------------------------------------------------------------------
// 3. Mismatches
// ---------------------------------------------------------------------------------------------

struct SmallScene {
  double dt = 1e-5;
  int extra_walls = 0;
  int extra_tools = 0;
  bool extra_material = false;
  std::string tool_name = "plate";
};

/// A few spheres on a floor wall under a plate tool, with hertz_mindlin.
std::unique_ptr<firn::Simulation> small_scene(const SmallScene& s = {}) {
  const firn::Material m = ice(0.2, 0.5, 0.1, 1e7);
  auto sim = make_simulation("hertz_mindlin", config(s.dt, Vec3(0, 0, -g)), {{"rolling", std::string("epsd2")}});
  const Index mat = sim->materials().add(m);
  if (s.extra_material) sim->materials().add(ice());
  sim->add_wall(plane_wall("floor", Vec3::Zero(), Vec3::UnitZ(), mat));
  for (int k = 0; k < s.extra_walls; ++k)
    sim->add_wall(plane_wall("side " + std::to_string(k), Vec3(-0.01, 0, 0), Vec3::UnitX(), mat));
  for (const auto& [x, r] : jittered_lattice(3, 3, 2, Vec3::Zero(), 1.1e-3, 0.4e-3, 0.5e-3, 5))
    sim->particles().add(x, r, m.density, mat);
  sim->add_tool(make_tool(s.tool_name, plate_mesh(3e-3, 2), mat, Vec3(1.5e-3, 1.5e-3, 3e-3)));
  for (int k = 0; k < s.extra_tools; ++k)
    sim->add_tool(make_tool("other " + std::to_string(k), plate_mesh(1e-3, 1), mat, Vec3(0.1, 0, 0)));
  return sim;
}

}  // namespace

TEST_CASE("a settling run resumed from write_state() at step N goes on bit for bit", "[checkpoint]") {
  const std::int64_t before = 3000, after = 3000;
  auto a = settling_scene();
  a->run_steps(before);
  const std::string bytes = checkpoint(*a);
  const firn::StepStats at_checkpoint = a->stats();
  const std::size_t with_history = pairs_with_history(*a);
  INFO("at the checkpoint: " << a->stats().pairs_touching << " pairs touching, " << with_history
                             << " with history, " << a->stats().wall_touching << " wall contacts, "
                             << at_checkpoint.rebuilds << " list builds, " << at_checkpoint.sorts << " sorts");
  // The restored history matters: contacts carry tangential and rolling springs, and
  // the spheres touch the walls (whose history the checkpoint also holds).
  REQUIRE(with_history > 50);
  REQUIRE(a->stats().wall_touching > 20);
  // The list was rebuilt and re-sorted during the first part (beyond prepare()'s build).
  REQUIRE(at_checkpoint.rebuilds >= 3);
  REQUIRE(at_checkpoint.sorts >= 2);

  // B: set up the same way and prepared (as the scene runner does before it resumes).
  auto b = settling_scene();
  b->prepare();
  restore(*b, bytes);
  REQUIRE(b->time() == a->time());
  REQUIRE(b->step_count() == before);

  // Control C: the same restore, then a new contact law, so that its next step
  // re-prepares from scratch and forgets every spring. It must not reproduce A's
  // step, or the exact comparison would prove nothing about the history.
  auto c = settling_scene();
  c->prepare();
  restore(*c, bytes);
  c->set_contact_law(make_law("hertz_mindlin", {{"rolling", std::string("epsd2")}}));
  std::size_t control_differs = 0;

  const auto [step, diff] = lockstep(*a, *b, after, [&](std::int64_t k) {
    if (k != 1) return;
    c->step();
    const auto& p = a->particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      control_differs += c->particles().velocity[index_of(c->particles(), p.id[i])] != p.velocity[i];
  });
  INFO("first difference " << step << " steps after the checkpoint: " << diff);
  CHECK(diff.empty());
  CHECK(b->step_count() == before + after);
  CHECK(b->time() == a->time());
  CHECK(control_differs > 50);
  // The list was rebuilt and re-sorted after the checkpoint too.
  CHECK(a->stats().rebuilds > at_checkpoint.rebuilds + 1);
  CHECK(a->stats().sorts > at_checkpoint.sorts);
  if (verbose())
    std::cerr << "checkpoint settling: " << with_history << " pairs with history at step " << before
              << "; without the history " << control_differs << " particles differ after one step; builds "
              << at_checkpoint.rebuilds << " -> " << a->stats().rebuilds << ", sorts " << at_checkpoint.sorts << " -> "
              << a->stats().sorts << "\n";
}

TEST_CASE("a bonded sample pressed by a tool resumes bit for bit, through a stage change and bond breaks",
          "[checkpoint]") {
  const std::int64_t before = 1500, after = 1500;
  auto a = bonded_scene();
  a->run_steps(before);
  const std::string bytes = checkpoint(*a);
  const std::size_t broken_before = a->stats().bonds_broken;
  const firn::StepStats at_checkpoint = a->stats();
  const Vec3 force_at_checkpoint = a->tools()[0].force;
  INFO("at the checkpoint: " << a->bonds().size() << " bonds, " << broken_before << " broken, plate force "
                             << show(force_at_checkpoint) << ", " << a->stats().tool_touching
                             << " tool contacts, stage " << a->tools()[0].stage() << ", " << at_checkpoint.rebuilds
                             << " list builds, " << at_checkpoint.sorts << " sorts");
  REQUIRE(a->tools()[0].stage() == 0);    // still pressing at constant speed
  REQUIRE(a->time() < press_duration);
  REQUIRE(a->stats().tool_touching > 0);  // the plate touches the sample
  REQUIRE(a->stats().wall_touching > 0);  // which stands on the floor
  REQUIRE(at_checkpoint.sorts >= 2);

  auto b = bonded_scene();
  b->prepare();
  restore(*b, bytes);
  bool servo_seen = false;
  const auto [step, diff] = lockstep(*a, *b, after, [&](std::int64_t) { servo_seen |= a->tools()[0].stage() == 1; });
  INFO("first difference " << step << " steps after the checkpoint: " << diff);
  CHECK(diff.empty());
  CHECK(servo_seen);  // the run went through the stage change after the checkpoint
  const std::size_t broken_after = a->stats().bonds_broken;
  CHECK(broken_after > broken_before + 5);  // bonds broke after the checkpoint
  CHECK(a->bonds().broken == b->bonds().broken);
  CHECK(a->bonds().break_time == b->bonds().break_time);
  CHECK(a->tools()[0].force == b->tools()[0].force);
  CHECK(a->tools()[0].torque == b->tools()[0].torque);
  CHECK(a->tools()[0].force_sum == b->tools()[0].force_sum);
  CHECK(a->tools()[0].torque_sum == b->tools()[0].torque_sum);
  CHECK(a->tools()[0].summed_steps == b->tools()[0].summed_steps);
  CHECK(a->tools()[0].mean_triangle_forces() == b->tools()[0].mean_triangle_forces());
  CHECK(a->stats().rebuilds > at_checkpoint.rebuilds);
  CHECK(a->stats().sorts > at_checkpoint.sorts);
  if (verbose())
    std::cerr << "checkpoint bonded: " << a->bonds().size() << " bonds, broken " << broken_before << " at step "
              << before << ", " << broken_after << " at step " << before + after << "; plate force "
              << show(force_at_checkpoint) << " -> " << show(a->tools()[0].force) << ", stage "
              << a->tools()[0].stage() << "; builds " << at_checkpoint.rebuilds << " -> " << a->stats().rebuilds
              << ", sorts " << at_checkpoint.sorts << " -> " << a->stats().sorts << "\n";
}

// Simulation::read_state() asks only for a simulation set up the same way (materials,
// walls, tools and laws): it prepares the contact law and the tool grids itself.
TEST_CASE("a checkpoint restored into a simulation never prepared goes on bit for bit", "[checkpoint]") {
  auto a = small_scene();
  a->run_steps(200);
  const std::string bytes = checkpoint(*a);
  auto b = small_scene();
  restore(*b, bytes);
  const auto [step, diff] = lockstep(*a, *b, 200);
  INFO("first difference " << step << " steps after the checkpoint: " << diff);
  CHECK(diff.empty());
}

TEST_CASE("read_state() refuses a checkpoint of another set-up, or a cut one, and says why", "[checkpoint]") {
  auto a = small_scene();
  a->run_steps(200);
  const std::string bytes = checkpoint(*a);
  auto into = [&](const SmallScene& s, const std::string& data) {
    return [s, data] {
      auto b = small_scene(s);
      b->prepare();
      firn::StateReader in(data, "cp.firn");
      b->read_state(in);
    };
  };
  SmallScene same;
  REQUIRE_NOTHROW(into(same, bytes)());

  SmallScene walls;
  walls.extra_walls = 1;
  REQUIRE_THROWS_AS(into(walls, bytes)(), firn::Error);
  REQUIRE_THROWS_WITH(into(walls, bytes)(), Catch::Contains("the checkpoint has 1 walls, the simulation 2"));

  SmallScene tools;
  tools.extra_tools = 2;
  REQUIRE_THROWS_AS(into(tools, bytes)(), firn::Error);
  REQUIRE_THROWS_WITH(into(tools, bytes)(), Catch::Contains("the checkpoint has 1 tools, the simulation 3"));

  SmallScene dt;
  dt.dt = 2e-5;
  REQUIRE_THROWS_AS(into(dt, bytes)(), firn::Error);
  REQUIRE_THROWS_WITH(into(dt, bytes)(), Catch::Contains("another time step"));

  SmallScene materials;
  materials.extra_material = true;
  REQUIRE_THROWS_WITH(into(materials, bytes)(), Catch::Contains("the checkpoint has 1 materials, the simulation 2"));

  SmallScene renamed;
  renamed.tool_name = "blade";
  REQUIRE_THROWS_WITH(into(renamed, bytes)(), Catch::Contains("tool 'plate' where the simulation has 'blade'"));

  // Every message names the stream and calls it unreadable.
  REQUIRE_THROWS_WITH(into(walls, bytes)(), Catch::StartsWith("cp.firn: unreadable checkpoint"));

  SECTION("the last 10 bytes cut off") {
    const std::string cut = bytes.substr(0, bytes.size() - 10);
    REQUIRE_THROWS_AS(into(same, cut)(), firn::Error);
    REQUIRE_THROWS_WITH(into(same, cut)(), Catch::Contains("unreadable checkpoint"));
  }
  SECTION("cut anywhere") {
    // Inside a count, an array, a tag or a value: never a read past the end.
    for (std::size_t keep : {std::size_t{0}, std::size_t{7}, std::size_t{30}, bytes.size() / 3, bytes.size() / 2,
                             bytes.size() - 100, bytes.size() - 1}) {
      INFO("kept " << keep << " of " << bytes.size() << " bytes");
      REQUIRE_THROWS_WITH(into(same, bytes.substr(0, keep))(), Catch::Contains("unreadable checkpoint"));
    }
  }
}


TEST_CASE("state stream sections: CRC-32C, and a flipped bit refused naming its section", "[checkpoint]") {
  // The standard check value of CRC-32C, and a buffer long enough for the 8-byte steps.
  CHECK(firn::crc32c("123456789", 9) == 0xE3069283u);
  std::string long_text(1000, 'x');
  for (std::size_t k = 0; k < long_text.size(); ++k) long_text[k] = static_cast<char>(k * 7 + 3);
  std::uint32_t bytewise = 0;  // the same CRC fed one byte at a time
  for (char c : long_text) bytewise = firn::crc32c(&c, 1, bytewise);
  CHECK(firn::crc32c(long_text.data(), long_text.size()) == bytewise);

  firn::StateWriter out;
  out.tag("start");
  out.section("first");
  out.value(1.5);
  out.text("hello");
  out.end_section();
  out.section("second");
  out.array(std::vector<double>(100, 2.0));
  out.end_section();
  out.tag("end");
  const std::string good = out.bytes();
  auto read_all = [](const std::string& bytes) {
    firn::StateReader in(bytes, "test.firn");
    in.tag("start");
    firn::StateReader(in).check_sections("end");
    in.section("first");
    CHECK(in.value<double>() == 1.5);
    CHECK(in.text() == "hello");
    in.end_section();
    in.section("second");
    std::vector<double> v;
    in.array(v);
    CHECK(v.size() == 100);
    in.end_section();
    in.tag("end");
    CHECK(in.at_end());
  };
  REQUIRE_NOTHROW(read_all(good));
  // Every bit inside a section's data: refused by check_sections, naming that section.
  const std::size_t second_at = good.find("section second");
  for (std::size_t byte = good.find("hello") - 12; byte < good.size() - 20; byte += 37) {
    if (byte >= second_at - 8 && byte < second_at + 30) continue;  // the tag and length between the sections
    std::string bad = good;
    bad[byte] = static_cast<char>(bad[byte] ^ 0x10);
    const std::string section = byte < second_at ? "first" : "second";
    INFO("byte " << byte << " of " << good.size());
    try {
      read_all(bad);
      FAIL("a flipped bit was read");
    } catch (const firn::Error& e) {
      const std::string message = e.what();
      INFO(message);
      CHECK(message.find("test.firn: damaged checkpoint: section '" + section + "'") != std::string::npos);
    }
  }
}
