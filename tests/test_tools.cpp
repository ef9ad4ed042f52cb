// Mesh tools in the solver: the same contact as the analytic walls, one force at
// edges and vertices, motion (constant, turning, staged, functions, servo), and
// forces on the tool that balance the particles' momentum.
#include "physics_helpers.hpp"
#include "tool_helpers.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>

using namespace firn_test;
using firn::Index;
using firn::Vec3;

namespace {

constexpr double g = 9.81, R = 1e-3;

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }
double rel(const Vec3& a, const Vec3& b) { return (a - b).norm() / b.norm(); }

/// A sphere sliding and spinning on a floor that is either an analytic plane or a mesh.
std::unique_ptr<firn::Simulation> sphere_on(bool mesh_floor, firn::TriangleMesh floor, const Vec3& x0) {
  const firn::Material m = ice(0.3, 0.3, 0.1);
  auto sim = make_simulation("hertz_mindlin", config(2e-7, Vec3(0, 0, -g)), {{"rolling", "epsd2"}});
  const Index mat = sim->materials().add(m);
  if (mesh_floor)
    sim->add_tool(make_tool("floor", std::move(floor), mat));
  else
    sim->add_wall(plane_wall("floor", Vec3::Zero(), Vec3::UnitZ(), mat));
  // Start at the resting overlap, sliding and spinning.
  const double d0 = std::pow(sphere_mass(R, m.density) * g / (4.0 / 3.0 * young_eff(m, m) * std::sqrt(R)), 2.0 / 3.0);
  sim->particles().add(x0 - Vec3(0, 0, d0), R, m.density, mat, Vec3(0.02, 0.01, 0), Vec3(5, -3, 2));
  return sim;
}

}  // namespace

TEST_CASE("a sphere on a meshed plane moves as on the analytic plane, wherever it meets the triangulation",
          "[tools][contact]") {
  // Sliding and spinning across the fan's centre vertex (8 triangles), its edges and faces.
  struct Case {
    const char* what;
    firn::TriangleMesh mesh;
    Vec3 start;
  };
  std::vector<Case> cases;
  cases.push_back({"coarse plate, over the diagonal", plate_mesh(0.05, 1), Vec3(-2e-4, -2e-4, R)});
  cases.push_back({"fine plate (0.2 mm triangles)", plate_mesh(0.01, 50), Vec3(1e-5, 3e-5, R)});
  cases.push_back({"plate over a shared vertex", plate_mesh(0.01, 2), Vec3(0, 0, R)});
  for (auto& c : cases) {
    SECTION(c.what) {
      auto plane = sphere_on(false, firn::TriangleMesh{}, c.start);
      auto mesh = sphere_on(true, std::move(c.mesh), c.start);
      for (int k = 0; k < 5000; ++k) {
        plane->step();
        mesh->step();
        const auto& a = plane->particles();
        const auto& b = mesh->particles();
        const double scale = a.mass[0] * g;
        REQUIRE((a.force[0] - b.force[0]).norm() <= 1e-9 * scale);
        REQUIRE((a.torque[0] - b.torque[0]).norm() <= 1e-9 * scale * R);
      }
      CHECK(mesh->stats().tool_touching == 1);
      // The force the sphere puts on the tool is the one the plane feels.
      CHECK(rel(mesh->tools()[0].force, plane->walls()[0].force) < 1e-9);
    }
  }
}

namespace {

struct Bounce {
  Vec3 velocity, spin;
  double peak_force;
};

/// A sphere thrown at `target` along -direction at speed v onto a box [-0.01, 0.01]^3,
/// a mesh or (for a face) the analytic plane z = 0.01; frictionless so that the rebound
/// is along the normal.
Bounce bounce(bool mesh, const Vec3& target, const Vec3& direction, double v, double friction = 0.0) {
  const firn::Material m = ice(0.5, friction);
  auto sim = make_simulation("hertz_mindlin", config(5e-8));
  const Index mat = sim->materials().add(m);
  if (mesh)
    sim->add_tool(make_tool("box", box_mesh(Vec3::Constant(-0.01), Vec3::Constant(0.01)), mat));
  else
    sim->add_wall(plane_wall("top", Vec3(0, 0, 0.01), Vec3::UnitZ(), mat));
  const Vec3 n = direction.normalized();
  // The gap is not a whole number of steps: where the first touch falls would
  // otherwise be up to rounding, and the first step's damping force with it.
  const double gap = 2e-5 + 0.37 * v * 5e-8;
  sim->particles().add(target + (R + gap) * n, R, m.density, mat, -v * n);
  Bounce b{Vec3::Zero(), Vec3::Zero(), 0.0};
  bool touched = false;
  for (int k = 0; k < 200000; ++k) {
    sim->step();
    const double f = sim->particles().force[0].norm();
    b.peak_force = std::max(b.peak_force, f);
    if (f > 0) touched = true;
    if (touched && f == 0) break;
  }
  b.velocity = sim->particles().velocity[0];
  b.spin = sim->particles().angular_velocity[0];
  return b;
}

}  // namespace

TEST_CASE("a sphere rebounds off a meshed box as off the analytic plane, and off edges and corners with one force",
          "[tools][contact]") {
  const double v = 0.5;
  const Bounce plane = bounce(false, Vec3(0.003, -0.002, 0.01), Vec3::UnitZ(), v);
  const Bounce face = bounce(true, Vec3(0.003, -0.002, 0.01), Vec3::UnitZ(), v);
  const double e = plane.velocity.z() / v;
  std::cout << "box face: rebound " << face.velocity.transpose() << " m/s (plane " << plane.velocity.transpose()
            << "), e = " << e << ", peak force " << face.peak_force << " N (plane " << plane.peak_force << ")\n";
  CHECK(rel(face.velocity, plane.velocity) < 1e-9);
  CHECK(rel(face.peak_force, plane.peak_force) < 1e-9);
  // Edge and corner: Hertz against a sharp edge is not Hertz against a plane, but the
  // model treats every contact as sphere-plane with the distance to the closest point:
  // the same rebound along the same normal, not two or three summed forces.
  for (const Vec3& target : {Vec3(0.01, 0.0, 0.01), Vec3(0.01, 0.01, 0.01), Vec3(0.01, 0.004, 0.01),
                             Vec3(0.0, 0.0, 0.01)}) {
    const Vec3 n = (target.array() == 0.01).cast<double>().matrix().normalized();
    const Bounce b = bounce(true, target, n, v);
    std::cout << "box feature at " << target.transpose() << ": rebound " << b.velocity.transpose()
              << " m/s, peak " << b.peak_force << " N\n";
    CHECK(rel(b.velocity, e * v * n) < 1e-6);
    CHECK(rel(b.peak_force, plane.peak_force) < 1e-6);
  }
  // With friction and an oblique hit on the face: the same as the plane too.
  const Bounce plane_f = bounce(false, Vec3(0.002, 0.0, 0.01), Vec3(0.5, 0.2, 1.0), v, 0.3);
  const Bounce face_f = bounce(true, Vec3(0.002, 0.0, 0.01), Vec3(0.5, 0.2, 1.0), v, 0.3);
  CHECK(rel(face_f.velocity, plane_f.velocity) < 1e-9);
  CHECK(rel(face_f.spin, plane_f.spin) < 1e-9);
}

TEST_CASE("tools move at constant velocity, turn about their pivot, follow stages and functions of time",
          "[tools][motion]") {
  auto sim = make_simulation("hertz_mindlin", config(1e-4));
  const Index mat = sim->materials().add(ice());
  firn::Tool tool = make_tool("plate", plate_mesh(0.01, 1), mat, Vec3(1, 0, 0));
  tool.pivot_body = Vec3(0.01, 0, 0);  // a corner's edge midpoint: the plate swings about it
  const double w = 2.0;                // rad/s about z
  tool.set_motion(constant_motion(Vec3(0, 0, 0.1), Vec3(0, 0, w)), 0.0);
  sim->add_tool(std::move(tool));
  sim->run_steps(1000);  // 0.1 s
  const firn::Tool& t = sim->tools()[0];
  const double turn = w * sim->time();
  // The pivot moved up 10 mm; the plate's centre turned about it.
  CHECK((t.pivot() - Vec3(1.01, 0, 0.01)).norm() < 1e-12);
  const Vec3 centre_expected = Vec3(1.01, 0, 0.01) + Vec3(-0.01 * std::cos(turn), -0.01 * std::sin(turn), 0);
  CHECK((t.to_world(Vec3::Zero()) - centre_expected).norm() < 1e-12);
  CHECK((t.surface_velocity(t.to_world(Vec3::Zero())) -
         (Vec3(0, 0, 0.1) + Vec3(0, 0, w).cross(centre_expected - t.pivot())))
            .norm() < 1e-12);

  // Stages: 0.05 s down at 0.2 m/s, 0.05 s still, then a function of time.
  firn::ToolMotion down, hold, wave;
  down.name = "down";
  down.duration = 0.05;
  down.velocity = Vec3(0, 0, -0.2);
  hold.name = "hold";
  hold.duration = 0.05;
  wave.name = "wave";
  wave.velocity_of_time = [](double time) { return Vec3(std::cos(time), 0, 0); };
  sim->tools()[0].set_motion({down, hold, wave}, sim->time());
  const Vec3 before = sim->tools()[0].pivot();
  sim->run_steps(500);
  CHECK(sim->tools()[0].stage() == 0);
  sim->run_steps(500);
  CHECK(sim->tools()[0].stage() == 1);
  CHECK((sim->tools()[0].pivot() - before - Vec3(0, 0, -0.01)).norm() < 1e-12);
  const double t0 = sim->time();
  sim->run_steps(1000);
  CHECK(sim->tools()[0].stage() == 2);
  // x moved by the sum of cos(t_k) dt over the steps (t_k each step's start): about sin t1 - sin t0.
  const double moved = sim->tools()[0].pivot().x() - before.x();
  CHECK(std::abs(moved - (std::sin(sim->time()) - std::sin(t0))) < 1e-4);

  firn::ToolMotion bad;
  bad.kind = firn::ToolMotion::Kind::servo;
  bad.target_force = 10.0;
  CHECK_THROWS_WITH(sim->tools()[0].set_motion({bad}, 0.0), Catch::Contains("max_speed"));
}

namespace {

/// A granular bed of `nx` x `ny` x `nz` soft spheres settled in a box of walls, no lid.
std::unique_ptr<firn::Simulation> settled_bed(int nx, int ny, int nz, int threads = 1) {
  const firn::Material soft = ice(0.2, 0.4, 0.0, 1e8);
  auto sim = make_simulation("hertz_mindlin", config(2e-6, Vec3(0, 0, -g), threads));
  const Index mat = sim->materials().add(soft);
  const double spacing = 2.05 * R;
  const Vec3 lo = Vec3::Zero(), hi(nx * spacing, ny * spacing, 0.1);
  add_box(*sim, lo, hi, mat, /*lid=*/false);
  for (const auto& [x, r] : jittered_lattice(nx, ny, nz, lo, spacing, 0.9 * R, R, 7))
    sim->particles().add(x, r, soft.density, mat);
  sim->run_steps(15000);
  return sim;
}

}  // namespace

TEST_CASE("a servo plate settles on its target force on a granular bed", "[tools][servo]") {
  auto sim = settled_bed(6, 6, 4);
  const auto& p = sim->particles();
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.position[i].z() + p.radius[i]);
  const double side = 6 * 2.05 * R;
  firn::Tool plate = make_tool("plate", plate_mesh(0.5 * side - 1e-4, 4), 0, Vec3(0.5 * side, 0.5 * side, top + 2e-4));
  firn::ToolMotion servo;
  servo.kind = firn::ToolMotion::Kind::servo;
  servo.axis = -Vec3::UnitZ();
  servo.target_force = 0.5;  // N: about 12 kPa on the 12 mm square, 200 x the bed's weight
  servo.max_speed = 0.05;
  plate.set_motion({servo}, sim->time());
  sim->add_tool(std::move(plate));
  // No prepare between: the bed keeps its contacts. (add_tool re-prepares; fine here.)
  sim->run_steps(40000);
  sim->tools()[0].reset_means();
  sim->run_steps(5000);
  const double pushed = -sim->tools()[0].mean_force().dot(-Vec3::UnitZ());
  std::cout << "servo: target 0.5 N, mean over the last 5000 steps " << pushed << " N, plate at z = "
            << sim->tools()[0].pivot().z() << " m (bed top was " << top << ")\n";
  CHECK(rel(pushed, 0.5) < 0.02);
}

TEST_CASE("the impulse on a tool pushing a free bed equals the particles' momentum change", "[tools][momentum]") {
  const firn::Material m = ice(0.3, 0.5, 0.1, 1e8);
  auto sim = make_simulation("hertz_mindlin", config(1e-6), {{"rolling", "epsd2"}});
  const Index mat = sim->materials().add(m);
  for (const auto& [x, r] : jittered_lattice(6, 6, 3, Vec3::Zero(), 2.02 * R, 0.95 * R, R, 3))
    sim->particles().add(x, r, m.density, mat);
  // A turning, tilted box pushes into the bed from the side.
  firn::Tool box = make_tool("pusher", box_mesh(Vec3(-0.003, -0.01, -0.01), Vec3(0.003, 0.01, 0.01)), mat,
                             Vec3(-0.0042, 0.006, 0.003));
  box.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Vec3(0.3, 1, 0.2).normalized()));
  box.set_motion(constant_motion(Vec3(0.5, 0, 0), Vec3(0, 0, 3)), 0.0);
  box.track_triangle_forces = true;
  sim->add_tool(std::move(box));
  auto momentum = [&] {
    Vec3 s = Vec3::Zero();
    for (std::size_t i = 0; i < sim->particles().size(); ++i) s += sim->particles().mass[i] * sim->particles().velocity[i];
    return s;
  };
  sim->prepare();
  const Vec3 p0 = momentum();
  Vec3 impulse = Vec3::Zero(), previous = sim->tools()[0].force;
  Vec3 triangle_sum = Vec3::Zero();
  double peak = 0;
  for (int k = 0; k < 4000; ++k) {
    sim->step();
    const Vec3 f = sim->tools()[0].force;
    impulse += 0.5 * 1e-6 * (previous + f);  // velocity Verlet: each step kicks with half the old and new force
    previous = f;
    peak = std::max(peak, f.norm());
  }
  for (const Vec3& f : sim->tools()[0].mean_triangle_forces()) triangle_sum += f;
  const Vec3 dp = momentum() - p0;
  std::cout << "pusher: impulse on the tool " << impulse.transpose() << " N s, particles' momentum change "
            << dp.transpose() << " kg m/s, peak force " << peak << " N\n";
  REQUIRE(peak > 0);
  CHECK((dp + impulse).norm() < 1e-9 * dp.norm());
  // Per-triangle forces add up to the tool's force.
  CHECK((triangle_sum - sim->tools()[0].mean_force()).norm() < 1e-9 * sim->tools()[0].mean_force().norm());
}

TEST_CASE("tool contacts give the same results with 1 and 2 threads", "[tools][parallel]") {
  std::vector<Vec3> positions[2];
  Vec3 blade_force_sum[2], blade_torque_sum[2];
  for (int threads : {1, 2}) {
    const firn::Material m = ice(0.3, 0.5, 0.1, 1e8);
    auto sim = make_simulation("hertz_mindlin", config(1e-6, Vec3(0, 0, -g), threads));
    const Index mat = sim->materials().add(m);
    for (const auto& [x, r] : jittered_lattice(8, 8, 3, Vec3::Zero(), 2.02 * R, 0.9 * R, R, 5))
      sim->particles().add(x, r, m.density, mat);
    sim->add_tool(make_tool("floor", plate_mesh(0.02, 20), mat, Vec3(0.008, 0.008, -1e-5)));
    firn::Tool blade = make_tool("blade", box_mesh(Vec3(-0.001, -0.02, 0), Vec3(0.001, 0.02, 0.01)), mat,
                                 Vec3(-0.0015, 0.008, 0));
    blade.set_motion(constant_motion(Vec3(0.3, 0, 0)), 0.0);
    sim->add_tool(std::move(blade));
    sim->run_steps(3000);
    for (std::size_t i = 0; i < sim->particles().size(); ++i) positions[threads - 1].push_back(sim->particles().position[i]);
    blade_force_sum[threads - 1] = sim->tools()[1].force_sum;
    blade_torque_sum[threads - 1] = sim->tools()[1].torque_sum;
  }
  REQUIRE(positions[0].size() == positions[1].size());
  for (std::size_t i = 0; i < positions[0].size(); ++i) REQUIRE(positions[0][i] == positions[1][i]);
  CHECK(blade_force_sum[0].norm() > 0.0);  // the blade did push
  CHECK(blade_force_sum[0] == blade_force_sum[1]);
  CHECK(blade_torque_sum[0] == blade_torque_sum[1]);
}

TEST_CASE("a tool with thousands of contacts, its law shared among the threads, gives the same results with 1 and 2 threads",
          "[tools][parallel]") {
  // A layer of 66 x 66 spheres resting on a meshed plate, each sliding its own way: 4,356 tool
  // contacts, more than the 4096 from which the threads share the law's contacts.
  constexpr int side = 66;
  std::vector<Vec3> positions[2];
  Vec3 force_sum[2];
  std::size_t touching[2] = {0, 0};
  for (int threads : {1, 2}) {
    const firn::Material m = ice(0.3, 0.5, 0.1, 1e8);
    auto sim = make_simulation("hertz_mindlin", config(1e-6, Vec3(0, 0, -g), threads));
    const Index mat = sim->materials().add(m);
    const double spacing = 2.05 * R, lo = -0.5 * side * spacing;
    // At the resting overlap, so that the layer stays on the plate.
    const double d0 = std::pow(sphere_mass(R, m.density) * g / (4.0 / 3.0 * young_eff(m, m) * std::sqrt(R)), 2.0 / 3.0);
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i)
        sim->particles().add(Vec3(lo + (i + 0.5) * spacing, lo + (j + 0.5) * spacing, R - d0), R, m.density, mat,
                             Vec3(0.01 * std::sin(i + 3.0 * j), 0.01 * std::cos(2.0 * i - j), 0.0));
    sim->add_tool(make_tool("plate", plate_mesh(0.5 * side * spacing + 2 * R, 16), mat));
    sim->run_steps(200);
    for (std::size_t i = 0; i < sim->particles().size(); ++i) positions[threads - 1].push_back(sim->particles().position[i]);
    force_sum[threads - 1] = sim->tools()[0].force_sum;
    touching[threads - 1] = sim->stats().tool_touching;
  }
  CHECK(touching[0] >= 4096);
  CHECK(touching[0] == touching[1]);
  CHECK(force_sum[0].z() < 0.0);  // the layer's weight on the plate
  CHECK(force_sum[0] == force_sum[1]);
  REQUIRE(positions[0].size() == positions[1].size());
  for (std::size_t i = 0; i < positions[0].size(); ++i) REQUIRE(positions[0][i] == positions[1][i]);
}

TEST_CASE("adding particles or tools between stages keeps the contacts' history", "[tools][history]") {
  // A sphere on a plane, pulled sideways by a slope of gravity below the friction
  // limit: its tangential spring carries the pull. A re-preparation that forgot the
  // spring would let it slip (the friction force would start again from zero).
  const firn::Material m = ice(0.3, 0.5, 0.5, 1e8);
  const Vec3 gravity(2.0, 0, -g);  // tan = 0.2 < mu = mu_r = 0.5: it neither slides nor rolls
  auto sim = make_simulation("hertz_mindlin", config(1e-6, gravity), {{"rolling", "epsd2"}});
  const Index mat = sim->materials().add(m);
  sim->add_wall(plane_wall("floor", Vec3::Zero(), Vec3::UnitZ(), mat));
  sim->particles().add(Vec3(0, 0, R), R, m.density, mat);
  sim->run_steps(20000);
  const Vec3 before = sim->particles().force[0];
  const double x_before = sim->particles().position[0].x();
  sim->particles().add(Vec3(0.1, 0.1, 0.1), R, m.density, mat);  // far away
  sim->add_tool(make_tool("far plate", plate_mesh(0.01, 1), mat, Vec3(0.5, 0, 0)));
  sim->run_steps(2000);
  const std::size_t i = index_of(sim->particles(), 0);
  // Still held: the same force, and no slip beyond the spring's creep.
  CHECK((sim->particles().force[i] - before).norm() < 1e-3 * before.norm() + 1e-12);
  CHECK(std::abs(sim->particles().position[i].x() - x_before) < 1e-7);
}

TEST_CASE("a servo stage adds its velocity across the axis, and pushes with no resistance at its gain x the target",
          "[tools][servo]") {
  auto sim = make_simulation("hertz_mindlin", config(1e-4));
  sim->materials().add(ice());
  firn::Tool lid = make_tool("lid", plate_mesh(0.01, 1), 0);
  firn::ToolMotion servo;
  servo.kind = firn::ToolMotion::Kind::servo;
  servo.axis = -Vec3::UnitZ();
  servo.target_force = 1.0;
  servo.max_speed = 0.1;
  servo.velocity = Vec3(0.05, 0, 0.3);  // the part along the axis is ignored
  lid.set_motion({servo}, 0.0);
  sim->add_tool(std::move(lid));
  sim->run_steps(100);
  CHECK((sim->tools()[0].velocity() - Vec3(0.05, 0, -0.05)).norm() < 1e-12);  // default gain: half speed at a 100 % error
  CHECK((sim->tools()[0].pivot() - Vec3(0.05, 0, -0.05) * 0.01).norm() < 1e-12);
}

TEST_CASE("particles added between stages are re-sorted with the walls' contact history", "[tools][history]") {
  // A re-sort right after particles were added once read the walls' history past its end.
  const firn::Material m = ice(0.3, 0.5, 0.5, 1e8);
  auto cfg = config(1e-6, Vec3(2.0, 0, -g));  // tan = 0.2: it sticks, held by its wall springs
  cfg.sort_every = 1;                          // re-sort at every list build
  auto sim = make_simulation("hertz_mindlin", cfg, {{"rolling", "epsd2"}});
  const Index mat = sim->materials().add(m);
  sim->add_wall(plane_wall("floor", Vec3::Zero(), Vec3::UnitZ(), mat));
  sim->particles().add(Vec3(0.01, 0.01, R), R, m.density, mat);
  sim->run_steps(20000);
  const double x_before = sim->particles().position[index_of(sim->particles(), 0)].x();
  // Below and behind it in every coordinate: they sort before it, so its index moves.
  for (int k = 0; k < 50; ++k) sim->particles().add(Vec3(-0.05 - 0.003 * k, -0.05, R), R, m.density, mat);
  sim->run_steps(3000);
  const std::size_t i = index_of(sim->particles(), 0);
  CHECK(std::abs(sim->particles().position[i].x() - x_before) < 1e-7);
  for (std::size_t j = 0; j < sim->particles().size(); ++j) REQUIRE(sim->particles().position[j].allFinite());
}

TEST_CASE("particles added during a run are checked at the next step: skin, time step", "[history][stability]") {
  auto sim = make_simulation("hertz_mindlin", config(1e-7, Vec3(0, 0, -g)));
  const Index mat = sim->materials().add(ice());
  sim->add_wall(plane_wall("floor", Vec3::Zero(), Vec3::UnitZ(), mat));
  sim->run_steps(10);  // nothing to move yet: no skin chosen
  sim->particles().add(Vec3(0, 0, 2 * R), R, 917, mat);
  sim->run_steps(10);
  CHECK(sim->config().skin > 0);
  // A sphere 100 times smaller has a Rayleigh step 100 times shorter: the next step refuses.
  sim->particles().add(Vec3(0.01, 0, 2 * R), R / 100, 917, mat);
  CHECK_THROWS_WITH(sim->step(), Catch::Contains("critical"));
}
