// The domain (firn/domain.hpp): periodic axes (the neighbour list between nearest images,
// momentum, contacts and bonds across a periodic face as inside), remove faces and sinks (the
// particles go with their bonds and contacts, counted, the reference step and checkpoints
// agreeing), and the errors for a domain that cannot work.
#include "bond_helpers.hpp"
#include "physics_helpers.hpp"
#include "tool_helpers.hpp"

#include <firn/state_stream.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <random>

using firn::Domain;
using firn::DomainFace;
using firn::Index;
using firn::Vec3;
using namespace firn_test;

namespace {

/// A domain [0, size]^3 whose faces are `x`, `y` and `z` (each for both faces of its axis).
Domain box_domain(const Vec3& size, DomainFace x, DomainFace y, DomainFace z) {
  Domain d;
  d.min = Vec3::Zero();
  d.max = size;
  d.faces = {x, x, y, y, z, z};
  return d;
}

Vec3 momentum(const firn::ParticleStore& p) {
  Vec3 m = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) m += p.mass[i] * p.velocity[i];
  return m;
}

double momentum_scale(const firn::ParticleStore& p) {
  double s = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) s += p.mass[i] * p.velocity[i].norm();
  return s;
}

/// 6 x 6 x 6 spheres of 0.45-0.5 mm radius close together in a box 6.12 mm wide, periodic on every
/// axis (or on `periodic_axes` of them), moving at up to 0.5 m/s: they collide across the faces.
std::unique_ptr<firn::Simulation> periodic_gas(int threads, int periodic_axes = 3) {
  auto cfg = config(1e-7, Vec3::Zero(), threads);
  const double spacing = 1.02e-3, width = 6 * spacing;
  const auto face = [&](int a) { return a < periodic_axes ? DomainFace::periodic : DomainFace::open; };
  cfg.domain = box_domain(Vec3::Constant(width), face(0), face(1), face(2));
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(ice(0.5, 0.3));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (const auto& [x, r] : jittered_lattice(6, 6, 6, Vec3::Zero(), spacing, 0.45e-3, 0.5e-3, 11))
    sim->particles().add(x, r, 917.0, mat, Vec3(u(rng), u(rng), u(rng)));
  return sim;
}

/// Two bonded spheres of radius r, 2 r + gap apart along x, the pair's midpoint at `middle`, in a
/// domain 10 mm wide periodic on x, moving apart and across at the given speeds.
std::unique_ptr<firn::Simulation> bonded_pair_at(double middle, double speed) {
  auto cfg = config(2e-8);
  cfg.sort_every = 0;
  cfg.domain = box_domain(Vec3(10e-3, 10e-3, 10e-3), DomainFace::periodic, DomainFace::open, DomainFace::open);
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(ice());
  const double r = 0.5e-3, rest = 2 * r + 0.02e-3;
  const auto wrap = [&](double x) { return x < 0 ? x + 10e-3 : x >= 10e-3 ? x - 10e-3 : x; };
  sim->particles().add(Vec3(wrap(middle + 0.5 * rest), 5e-3, 5e-3), r, 917.0, mat, Vec3(speed, 0.3 * speed, 0));
  sim->particles().add(Vec3(wrap(middle - 0.5 * rest), 5e-3, 5e-3), r, 917.0, mat, Vec3(-speed, 0, 0.2 * speed));
  sim->set_bond_law(make_bond_law());
  firn::BondParameters bond;
  bond.young = 9e8;
  bond.normal_strength = bond.shear_strength = 1e12;  // never breaks here
  REQUIRE(sim->add_bonds({0, 1}, rest * 1.01, bond) == 1);
  return sim;
}

/// Bonded spheres on a lattice, periodic on x, falling with random velocities onto a domain floor
/// that removes what falls through it (z min) and a sink under part of them.
std::unique_ptr<firn::Simulation> draining_column(int threads, int sort_every) {
  auto cfg = config(5e-7, Vec3(0, 0, -9.81), threads);
  cfg.sort_every = sort_every;
  const double spacing = 1.05e-3, width = 6 * spacing;
  cfg.domain = box_domain(Vec3(width, 20e-3, 20e-3), DomainFace::periodic, DomainFace::open, DomainFace::open);
  cfg.domain.faces[4] = DomainFace::remove;  // z min: the floor of the domain
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(ice(0.3, 0.3, 0.0, 1e8));
  std::vector<Index> all;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (const auto& [x, r] : jittered_lattice(6, 4, 6, Vec3(0, 6e-3, 2e-3), spacing, 0.45e-3, 0.5e-3, 5)) {
    all.push_back(static_cast<Index>(sim->particles().size()));
    sim->particles().add(x, r, 917.0, mat, Vec3(0.05 + u(rng), u(rng), -0.2 + u(rng)));
  }
  sim->set_bond_law(make_bond_law());
  firn::BondParameters bond;
  bond.young = 1e8;
  bond.normal_strength = bond.shear_strength = 5e4;
  sim->add_bonds(all, 1.1 * spacing, bond);
  firn::Sink sink;
  sink.name = "pit";
  sink.region = firn::PackingRegion::box(Vec3(-1, 8.5e-3, -1), Vec3(1, 1, 1.2e-3));
  sim->add_sink(sink);
  return sim;
}

}  // namespace

TEST_CASE("a periodic neighbour list holds every pair between nearest images", "[domain][neighbor]") {
  for (int axes = 1; axes <= 3; ++axes) {
    auto sim = periodic_gas(1, axes);
    firn::NeighborList list;
    list.skin = 0.3e-3;
    list.periodic = sim->config().domain.periodic_box();
    list.build(sim->particles());
    std::vector<std::pair<Index, Index>> built;
    for (std::size_t k = 0; k < list.first.size(); ++k) built.emplace_back(list.first[k], list.second[k]);
    const auto expected = firn::NeighborList::brute_force(sim->particles(), list.skin, list.periodic);
    CHECK(built == expected);
    // Across the faces there are more pairs than without the images.
    CHECK(expected.size() > firn::NeighborList::brute_force(sim->particles(), list.skin).size());
  }
}

TEST_CASE("momentum is conserved in a periodic box, and the particles stay in it", "[domain][periodic]") {
  auto sim = periodic_gas(2);
  const Vec3 before = momentum(sim->particles());
  const double scale = momentum_scale(sim->particles());
  sim->run_steps(3000);
  const firn::ParticleStore& p = sim->particles();
  CHECK((momentum(p) - before).norm() < 1e-12 * scale);
  CHECK(sim->stats().pairs_touching > 0);
  // Wrapped at every list build: within half a skin of the box between them.
  const double slack = 0.5 * sim->config().skin;
  const double width = sim->config().domain.max.x();
  for (const Vec3& x : p.position) {
    CHECK(x.minCoeff() >= -slack);
    CHECK(x.maxCoeff() <= width + slack);
  }
  // Some of the touching pairs touch across a face: far apart in the box, close as images.
  const firn::PeriodicBox box = sim->config().domain.periodic_box();
  const firn::NeighborList& list = sim->neighbors();
  std::size_t across = 0;
  for (std::size_t k = 0; k < list.first.size(); ++k) {
    const auto i = static_cast<std::size_t>(list.first[k]), j = static_cast<std::size_t>(list.second[k]);
    const Vec3 d = p.position[i] - p.position[j];
    across += d.cwiseAbs().maxCoeff() > 0.5 * width && box.nearest_image(d).norm() < p.radius[i] + p.radius[j];
  }
  CHECK(across > 0);
}

TEST_CASE("a bond across a periodic face gives the force it gives inside the box", "[domain][periodic][bond]") {
  auto inside = bonded_pair_at(5e-3, 0.01);
  auto across = bonded_pair_at(0.1e-3, 0.01);  // the pair straddles x = 0
  inside->run_steps(400);
  across->run_steps(400);
  const firn::BondStore &a = inside->bonds(), &b = across->bonds();
  REQUIRE(a.size() == 1);
  REQUIRE(b.size() == 1);
  CHECK(a.normal_force[0] < 0.0);  // in tension: they move apart
  CHECK(b.normal_force[0] == Approx(a.normal_force[0]).epsilon(1e-9));
  CHECK((b.shear_force[0] - a.shear_force[0]).norm() <= 1e-9 * a.shear_force[0].norm());
  CHECK((b.bend_moment[0] - a.bend_moment[0]).norm() <= 1e-9 * a.bend_moment[0].norm() + 1e-30);
  for (std::size_t i = 0; i < 2; ++i)
    CHECK((across->particles().velocity[i] - inside->particles().velocity[i]).norm() <=
          1e-9 * inside->particles().velocity[i].norm());
}

TEST_CASE("spheres that collide across a periodic face bounce as they do inside", "[domain][periodic]") {
  const auto collide = [](double middle) {
    auto cfg = config(1e-7);
    cfg.sort_every = 0;  // the particles keep their numbers
    cfg.domain = box_domain(Vec3(10e-3, 10e-3, 10e-3), DomainFace::periodic, DomainFace::periodic, DomainFace::open);
    auto sim = make_simulation("hertz_mindlin", cfg);
    const Index mat = sim->materials().add(ice(0.5));
    const auto wrap = [](double x) { return x < 0 ? x + 10e-3 : x >= 10e-3 ? x - 10e-3 : x; };
    sim->particles().add(Vec3(wrap(middle - 0.6e-3), 5e-3, 5e-3), 0.5e-3, 917.0, mat, Vec3(0.2, 0.05, 0));
    sim->particles().add(Vec3(wrap(middle + 0.6e-3), 5.1e-3, 5e-3), 0.5e-3, 917.0, mat, Vec3(-0.2, 0, 0));
    sim->run_steps(20000);
    return sim;
  };
  auto inside = collide(5e-3);
  auto across = collide(0.0);
  for (std::size_t i = 0; i < 2; ++i) {
    const Vec3 v = inside->particles().velocity[i];
    CHECK(v.x() * (i == 0 ? 1 : -1) < 0.0);  // they bounced
    CHECK((across->particles().velocity[i] - v).norm() <= 1e-9 * v.norm());
  }
}

TEST_CASE("particles that leave through a remove face or enter a sink are removed with their bonds",
          "[domain][remove]") {
  auto sim = draining_column(2, 5);
  const std::size_t start = sim->particles().size();
  sim->run_steps(25000);
  const firn::ParticleStore& p = sim->particles();
  const firn::BondStore& bonds = sim->bonds();
  const std::size_t removed = sim->stats().removed;
  CHECK(removed > 0);
  CHECK(p.size() + removed == start);
  CHECK(sim->sinks()[0].removed > 0);
  CHECK(sim->sinks()[0].removed < removed);  // the floor took the rest
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    CHECK(bonds.first[b] < bonds.second[b]);
    CHECK(static_cast<std::size_t>(bonds.second[b]) < p.size());
  }
  // No particle that should have gone is still there (beyond half a skin of travel).
  for (const Vec3& x : p.position) CHECK(x.z() > -0.5 * sim->config().skin);
  // Ids are not reused: every one left is unique.
  std::vector<std::int64_t> ids(p.id.begin(), p.id.end());
  std::sort(ids.begin(), ids.end());
  CHECK(std::adjacent_find(ids.begin(), ids.end()) == ids.end());
}

TEST_CASE("removal and periodic wrapping: the reference step and a checkpoint agree bit for bit",
          "[domain][reference][checkpoint]") {
  auto production = draining_column(2, 3);
  auto reference = draining_column(1, 3);
  production->run_steps(20000);
  reference->run_reference_steps(20000);
  REQUIRE(production->stats().removed > 0);
  REQUIRE(production->particles().size() == reference->particles().size());
  const firn::ParticleStore &p = production->particles(), &q = reference->particles();
  std::size_t differ = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    differ += p.position[i] != q.position[i] || p.velocity[i] != q.velocity[i] || p.id[i] != q.id[i];
  CHECK(differ == 0);
  CHECK(production->sinks()[0].removed == reference->sinks()[0].removed);
  CHECK(production->bonds().size() == reference->bonds().size());

  // A checkpoint now, read into a simulation set up the same way, continues the same.
  firn::StateWriter out;
  production->write_state(out);
  auto resumed = draining_column(2, 3);
  firn::StateReader in(out.bytes(), "test checkpoint");
  resumed->read_state(in);
  production->run_steps(10000);
  resumed->run_steps(10000);
  CHECK(resumed->stats().removed == production->stats().removed);
  CHECK(resumed->sinks()[0].removed == production->sinks()[0].removed);
  REQUIRE(resumed->particles().size() == production->particles().size());
  differ = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    differ += resumed->particles().position[i] != p.position[i] || resumed->particles().velocity[i] != p.velocity[i];
  CHECK(differ == 0);
}

TEST_CASE("a domain that cannot work is refused with the reason", "[domain][errors]") {
  SECTION("periodic on one face only") {
    Domain d = box_domain(Vec3::Constant(1e-2), DomainFace::open, DomainFace::open, DomainFace::open);
    d.faces[0] = DomainFace::periodic;
    CHECK_THROWS_WITH(d.validate(), Catch::Contains("periodic on one face only"));
  }
  SECTION("an empty box") {
    Domain d = box_domain(Vec3(1e-2, 0, 1e-2), DomainFace::open, DomainFace::remove, DomainFace::open);
    auto cfg = config(1e-7);
    cfg.domain = d;
    CHECK_THROWS_WITH(firn::Simulation(cfg), Catch::Contains("needs min < max"));
  }
  SECTION("a particle added outside") {
    auto cfg = config(1e-7);
    cfg.domain = box_domain(Vec3::Constant(1e-2), DomainFace::open, DomainFace::open, DomainFace::remove);
    auto sim = make_simulation("hertz_mindlin", cfg);
    const Index mat = sim->materials().add(ice());
    sim->particles().add(Vec3(5e-3, 5e-3, 5e-3), 0.5e-3, 917, mat);
    sim->particles().add(Vec3(5e-3, 5e-3, 12e-3), 0.5e-3, 917, mat);
    CHECK_THROWS_WITH(sim->prepare(), Catch::Contains("particle 2 at") && Catch::Contains("beyond its z max face"));
  }
  SECTION("a periodic axis narrower than three reaches") {
    auto cfg = config(1e-7);
    cfg.domain = box_domain(Vec3(2.5e-3, 1e-2, 1e-2), DomainFace::periodic, DomainFace::open, DomainFace::open);
    auto sim = make_simulation("hertz_mindlin", cfg);
    const Index mat = sim->materials().add(ice());
    sim->particles().add(Vec3(1e-3, 5e-3, 5e-3), 0.5e-3, 917, mat);
    CHECK_THROWS_WITH(sim->prepare(), Catch::Contains("periodic x axis is 0.0025 m long, less than 3 times"));
  }
  SECTION("a wall across a periodic axis, a finite one too short, a tool that does not span it") {
    auto cfg = config(1e-7);
    cfg.domain = box_domain(Vec3::Constant(1e-2), DomainFace::periodic, DomainFace::open, DomainFace::open);
    auto sim = make_simulation("hertz_mindlin", cfg);
    const Index mat = sim->materials().add(ice());
    sim->particles().add(Vec3(5e-3, 5e-3, 5e-3), 0.5e-3, 917, mat);
    sim->add_wall(plane_wall("side", Vec3::Zero(), Vec3::UnitX(), mat));
    CHECK_THROWS_WITH(sim->prepare(), Catch::Contains("wall 'side' faces across the periodic x axis"));
    sim->walls().clear();
    firn::Wall floor = plane_wall("floor", Vec3(5e-3, 5e-3, 0), Vec3::UnitZ(), mat);
    floor.plane.axis_u = Vec3::UnitX();
    floor.plane.half_u = 4e-3;
    floor.plane.half_v = 1e-2;
    sim->add_wall(floor);
    CHECK_THROWS_WITH(sim->prepare(), Catch::Contains("wall 'floor' spans 0.008 m of the periodic x axis"));
    sim->walls().clear();
    sim->add_wall(plane_wall("floor", Vec3::Zero(), Vec3::UnitZ(), mat));
    sim->add_tool(make_tool("blade", box_mesh(Vec3(1e-3, 0, 0), Vec3(9e-3, 1e-3, 3e-3)), mat, Vec3(0, 7e-3, 1e-3)));
    CHECK_THROWS_WITH(sim->prepare(), Catch::Contains("tool 'blade'") && Catch::Contains("periodic x axis"));
  }
  SECTION("a sink that holds every particle") {
    auto sim = make_simulation("hertz_mindlin", config(1e-7));
    const Index mat = sim->materials().add(ice());
    sim->particles().add(Vec3(5e-3, 5e-3, 5e-3), 0.5e-3, 917, mat);
    firn::Sink sink;
    sink.name = "everything";
    sink.region = firn::PackingRegion::box(Vec3::Constant(-1), Vec3::Constant(1));
    sim->add_sink(sink);
    CHECK_THROWS_WITH(sim->prepare(), Catch::Contains("sink 'everything'") && Catch::Contains("holds every one"));
  }
}

TEST_CASE("pairs within a distance between nearest images are the brute force's", "[domain][packing]") {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  firn::PeriodicBox box;
  box.origin = Vec3(-1, 2, 0);
  box.length[0] = 5.0;
  box.length[1] = 4.0;
  std::vector<Vec3> centres;
  for (int k = 0; k < 400; ++k) centres.emplace_back(-1 + 5 * u(rng), 2 + 4 * u(rng), 3 * u(rng));
  const double distance = 0.5;
  std::vector<std::pair<Index, Index>> expected;
  for (std::size_t i = 0; i < centres.size(); ++i)
    for (std::size_t j = i + 1; j < centres.size(); ++j)
      if (box.nearest_image(centres[i] - centres[j]).norm() < distance)
        expected.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
  CHECK(firn::pairs_within(centres, distance, box) == expected);
  CHECK(firn::pairs_within(centres, distance).size() < expected.size());
}

TEST_CASE("a packing settled periodic across x and y has no wall layer", "[domain][packing]") {
  const double d = 1e-3;
  firn::PackingRequest request;
  request.region = firn::PackingRegion::box(Vec3::Zero(), Vec3(7 * d, 7 * d, 6 * d));
  request.method = firn::PackingMethod::settling;
  request.diameter = d;
  request.target_density = 450;
  request.seed = 4;
  const firn::PackingResult walled = firn::generate_packing(request);
  request.periodic.length[0] = request.periodic.length[1] = 7 * d;
  const firn::PackingResult periodic = firn::generate_packing(request);
  // The target is met either way; what the settling reached before removal shows the walls' loss.
  CHECK(periodic.achieved_density == Approx(450).epsilon(0.01));
  CHECK(periodic.deposited_solid_fraction > walled.deposited_solid_fraction + 0.02);
  // No overlap between nearest images, every centre inside the period.
  for (std::size_t i = 0; i < periodic.centres.size(); ++i) {
    const Vec3& x = periodic.centres[i];
    CHECK((x.x() >= 0 && x.x() < 7 * d && x.y() >= 0 && x.y() < 7 * d));
    for (std::size_t j = i + 1; j < periodic.centres.size(); ++j)
      CHECK(request.periodic.nearest_image(x - periodic.centres[j]).norm() >= d * (1 - 1e-9));
  }
  // A flat profile across x: the slab at the faces holds as many as the slab in the middle.
  const auto slab_counts = [&](const firn::PackingResult& r) {
    std::array<int, 7> count{};
    for (const Vec3& x : r.centres) ++count[static_cast<std::size_t>(std::min(6.0, std::floor(x.x() / d)))];
    return count;
  };
  const auto flat = slab_counts(periodic), walls = slab_counts(walled);
  const double mean = static_cast<double>(periodic.centres.size()) / 7.0;
  for (int c : flat) CHECK(std::abs(c - mean) < 0.25 * mean);
  // Against the walls the first slab is a layer of spheres touching the wall: their centres are
  // all half a diameter in, the slab's count is set by that layer, not the bulk.
  CHECK(std::abs(flat[0] - flat[3]) <= std::abs(walls[0] - walls[3]) + 0.25 * mean);
}

TEST_CASE("a periodic packing that cannot be made is refused with the reason", "[domain][packing][errors]") {
  firn::PackingRequest request;
  request.region = firn::PackingRegion::box(Vec3::Zero(), Vec3(7e-3, 7e-3, 4e-3));
  request.diameter = 1e-3;
  request.target_density = 450;
  request.periodic.length[0] = 7e-3;
  CHECK_THROWS_WITH(firn::generate_packing(request), Catch::Contains("is made by settling"));
  request.method = firn::PackingMethod::settling;
  request.periodic.length[0] = 8e-3;
  CHECK_THROWS_WITH(firn::generate_packing(request), Catch::Contains("spans the whole period"));
}

TEST_CASE("a blade spanning a periodic strip pushes the spheres at the faces as those in the middle",
          "[domain][periodic][tool]") {
  // A layer of spheres on a floor, periodic across y (8 mm), and a blade through the whole period
  // (and a millimetre beyond each face) pushing along x.
  const double width = 8e-3, spacing = 1.02e-3;
  auto cfg = config(2e-6, Vec3(0, 0, -9.81), 2);
  cfg.sort_every = 0;
  cfg.domain = box_domain(Vec3(40e-3, width, 20e-3), DomainFace::open, DomainFace::periodic, DomainFace::open);
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(ice(0.3, 0.3, 0.0, 1e7));
  sim->add_wall(plane_wall("floor", Vec3::Zero(), Vec3::UnitZ(), mat));
  for (const auto& [x, r] : jittered_lattice(8, 7, 2, Vec3(12e-3, 0.05e-3, 0), spacing, 0.48e-3, 0.5e-3, 8))
    sim->particles().add(x, r, 917.0, mat);
  firn::Tool blade = make_tool("blade", box_mesh(Vec3(0, -1e-3, 0.1e-3), Vec3(2e-3, width + 1e-3, 4e-3)), mat,
                               Vec3(9e-3, 0, 0));
  blade.set_motion(constant_motion(Vec3(0.2, 0, 0)), 0.0);
  sim->add_tool(std::move(blade));
  const std::vector<Vec3> start(sim->particles().position.begin(), sim->particles().position.end());
  sim->run_steps(25000);  // the blade travels 10 mm, into the layer
  const firn::ParticleStore& p = sim->particles();
  CHECK(-sim->tools()[0].force.x() > 0.0);
  // Mean push along x of the spheres in the rows at the periodic faces and in the middle rows.
  double at_faces = 0, middle = 0;
  int n_faces = 0, n_middle = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double y = start[i].y(), dx = p.position[i].x() - start[i].x();
    if (y < 1.5e-3 || y > width - 1.5e-3) at_faces += dx, ++n_faces;
    else if (std::abs(y - 0.5 * width) < 1.5e-3) middle += dx, ++n_middle;
    CHECK(p.position[i].x() > sim->tools()[0].pivot().x() + 2e-3 - 0.6e-3);  // none went through the blade
  }
  REQUIRE(n_faces > 0);
  REQUIRE(n_middle > 0);
  at_faces /= n_faces;
  middle /= n_middle;
  CHECK(middle > 1e-3);
  CHECK(at_faces == Approx(middle).epsilon(0.3));
}

TEST_CASE("gravity along a periodic axis: the potential of the unwrapped positions", "[domain][periodic]") {
  // Spheres falling freely along x, which is periodic 10 mm long: in 0.1 s they fall 49 mm, five
  // periods. Velocity Verlet under a constant force keeps kinetic plus potential energy, so the
  // sum stays put only if the potential counts the wraps.
  auto cfg = config(1e-5, Vec3(9.81, 0.0, 0.0));
  cfg.unsafe_timestep = true;  // (the spheres never touch: no contact to resolve)
  cfg.domain = box_domain(Vec3(10e-3, 10e-3, 10e-3), DomainFace::periodic, DomainFace::open, DomainFace::open);
  auto sim = make_simulation("hertz_mindlin", cfg);
  const Index mat = sim->materials().add(ice());
  sim->particles().add(Vec3(5e-3, 2.5e-3, 5e-3), 0.5e-3, 917.0, mat);
  sim->particles().add(Vec3(1e-3, 7.5e-3, 5e-3), 0.5e-3, 917.0, mat, Vec3(0.2, 0, 0));
  const double start = sim->kinetic_energy() + sim->gravity_potential();
  sim->run_steps(10000);
  for (const Vec3& x : sim->particles().position) {  // wrapped at list builds: within a skin of the box
    CHECK(x.x() > -1e-3);
    CHECK(x.x() < 11e-3);
  }
  const double kinetic = sim->kinetic_energy();
  CHECK(kinetic > 5e-7);  // they fell: about 2 x m g 49 mm = 5.7e-7 J
  CHECK(std::abs(kinetic + sim->gravity_potential() - start) < 1e-9 * kinetic);
}
