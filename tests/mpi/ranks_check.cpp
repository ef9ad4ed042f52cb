// A distributed run's particles, gathered and written for comparison between rank counts
// (ranks_same.cmake runs it at 1, 2 and 4 ranks and requires the same bytes).
//
//   firn_mpi_check CASE STEPS OUT [THREADS [serial]]
//     CASE   settling: 600 spheres dropped into a box (re-sorts, the automatic skin, walls);
//            crushed: 216 bonded spheres crushed by a lid at 5 m/s (bonds break)
//            plate: 512 spheres under a meshed plate coming down and turning (a tool)
//            drift: 400 spheres flying at 1 m/s along x, farther than the cloud is long: the cuts
//            must follow them (exit 3 when a rank owns more than 1.2 x its share at the end)
//            heap: a bed of 200 spheres on the floor of a box, fed by built-in insertion at one
//            corner: the cuts must gather at the corner (exit 3 when a rank owns more than 1.3 x
//            its share)
//     OUT    rank 0 writes every particle (by id) and every bond, as bytes, and prints the
//            walls' forces and the run's counters
//   After each eighth of the steps every rank checks the halo's and the migration's promises
//   (broken_promise: one owner a particle, ghosts where their owners are, every touching and
//   bonded partner of an owned particle at hand); exit 4 when one is broken.
#include "../bond_helpers.hpp"
#include "../physics_helpers.hpp"
#include "../sample_scenes.hpp"
#include "../scattering_spheres.hpp"

#include <firn/communicator.hpp>

#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <unordered_map>

using namespace firn_test;

namespace {

std::unique_ptr<firn::Simulation> drift(firn::SimulationConfig cfg) {
  cfg.timestep = 1e-5;
  cfg.gravity = Vec3::Zero();
  cfg.sort_every = 5;
  auto sim = make_simulation("hertz_mindlin", cfg);
  const firn::Material m = ice(0.2, 0.3, 0.0, 1e7);
  const Index mat = sim->materials().add(m);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (const auto& [x, r] : jittered_lattice(8, 5, 10, Vec3::Zero(), 1.5e-3, 0.45e-3, 0.5e-3, 23))
    sim->particles().add(x, r, m.density, mat, Vec3(1.0 + u(rng), u(rng), u(rng)));
  return sim;
}

std::unique_ptr<firn::Simulation> heap(firn::SimulationConfig cfg) {
  cfg.timestep = 5e-6;
  cfg.sort_every = 4;
  cfg.max_start_overlap = 0.0;  // an inserted sphere overlapping anything stops the run
  auto sim = make_simulation("hertz_mindlin", cfg);
  const firn::Material m = ice(0.3, 0.3, 0.0, 1e7);
  const Index mat = sim->materials().add(m);
  add_box(*sim, Vec3(-10e-3, -10e-3, 0), Vec3(10e-3, 10e-3, 30e-3), mat, /*lid=*/false);
  for (const auto& [x, r] : jittered_lattice(10, 10, 2, Vec3(-9e-3, -9e-3, 0.2e-3), 1.8e-3, 0.45e-3, 0.5e-3, 29))
    sim->particles().add(x, r, m.density, mat);
  firn::Insertion feed;
  feed.name = "corner";
  feed.region = firn::PackingRegion::box(Vec3(3e-3, 3e-3, 8e-3), Vec3(9e-3, 9e-3, 12e-3));
  feed.rate = 40000.0;
  feed.diameter = 1e-3;
  feed.density = m.density;
  feed.material = mat;
  feed.velocity = Vec3(0, 0, -0.5);
  feed.seed = 3;
  feed.until_count = 500;
  sim->add_insertion(feed);
  return sim;
}

template <class T>
void put(std::vector<char>& out, const T& v) {
  const std::size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &v, sizeof(T));
}

/// Every rank's bytes on rank 0, in rank order.
std::vector<char> gather(const std::vector<char>& mine, int rank, int ranks) {
  int size = static_cast<int>(mine.size());
  std::vector<int> sizes(static_cast<std::size_t>(ranks)), at(static_cast<std::size_t>(ranks), 0);
  MPI_Gather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::vector<char> all;
  if (rank == 0) {
    for (int q = 1; q < ranks; ++q) at[static_cast<std::size_t>(q)] = at[static_cast<std::size_t>(q - 1)] + sizes[static_cast<std::size_t>(q - 1)];
    all.resize(static_cast<std::size_t>(at.back() + sizes.back()));
  }
  MPI_Gatherv(mine.data(), size, MPI_BYTE, all.data(), sizes.data(), at.data(), MPI_BYTE, 0, MPI_COMM_WORLD);
  return all;
}

/// Every rank's bytes on every rank, in rank order.
std::vector<char> gather_all(const std::vector<char>& mine, int ranks) {
  int size = static_cast<int>(mine.size());
  std::vector<int> sizes(static_cast<std::size_t>(ranks)), at(static_cast<std::size_t>(ranks), 0);
  MPI_Allgather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (int q = 1; q < ranks; ++q) at[static_cast<std::size_t>(q)] = at[static_cast<std::size_t>(q - 1)] + sizes[static_cast<std::size_t>(q - 1)];
  std::vector<char> all(static_cast<std::size_t>(at.back() + sizes.back()));
  MPI_Allgatherv(mine.data(), size, MPI_BYTE, all.data(), sizes.data(), at.data(), MPI_BYTE, MPI_COMM_WORLD);
  return all;
}

/// The halo's and the migration's promises at a step's end, on this rank ("" when kept): every
/// particle is owned by one rank and counted once; every ghost is where its owner has it; every
/// particle that touches one this rank owns, and every bond partner of one, is here.
std::string broken_promise(const firn::Simulation& sim, int ranks) {
  const firn::ParticleStore& p = sim.particles();
  struct Owned {
    std::int64_t id;
    double x[3], r;
  };
  std::vector<char> mine;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(p.flags[i] & firn::ParticleStore::ghost)) put(mine, Owned{p.id[i], {p.position[i].x(), p.position[i].y(), p.position[i].z()}, p.radius[i]});
  const std::vector<char> bytes = gather_all(mine, ranks);
  std::vector<Owned> all(bytes.size() / sizeof(Owned));
  std::memcpy(all.data(), bytes.data(), bytes.size());
  std::sort(all.begin(), all.end(), [](const Owned& a, const Owned& b) { return a.id < b.id; });
  for (std::size_t k = 1; k < all.size(); ++k)
    if (all[k].id == all[k - 1].id) return "particle " + std::to_string(all[k].id) + " is owned by two ranks";
  if (all.size() != sim.particle_count())
    return std::to_string(all.size()) + " particles owned, " + std::to_string(sim.particle_count()) + " counted";
  const auto find = [&](std::int64_t id) {
    const auto it = std::lower_bound(all.begin(), all.end(), id, [](const Owned& a, std::int64_t v) { return a.id < v; });
    return it != all.end() && it->id == id ? &*it : nullptr;
  };
  std::unordered_map<std::int64_t, std::size_t> here;
  for (std::size_t i = 0; i < p.size(); ++i) {
    here.emplace(p.id[i], i);
    if (!(p.flags[i] & firn::ParticleStore::ghost)) continue;
    const Owned* o = find(p.id[i]);
    if (!o) return "ghost " + std::to_string(p.id[i]) + " has no owner";
    if (o->x[0] != p.position[i].x() || o->x[1] != p.position[i].y() || o->x[2] != p.position[i].z())
      return "ghost " + std::to_string(p.id[i]) + " is not where its owner has it";
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & firn::ParticleStore::ghost) continue;
    for (const Owned& o : all) {
      const double dx = o.x[0] - p.position[i].x(), dy = o.x[1] - p.position[i].y(), dz = o.x[2] - p.position[i].z();
      const double reach = o.r + p.radius[i];
      if (dx * dx + dy * dy + dz * dz < reach * reach && !here.count(o.id))
        return "particle " + std::to_string(o.id) + " touches particle " + std::to_string(p.id[i]) + " but is not on its rank";
    }
  }
  const firn::BondStore& b = sim.bonds();
  for (std::size_t k = 0; k < b.size(); ++k)
    if (static_cast<std::size_t>(b.first[k]) >= p.size() || static_cast<std::size_t>(b.second[k]) >= p.size())
      return "bond " + std::to_string(k) + " names a particle not on its rank";
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  auto comm = firn::mpi_world(&argc, &argv);
  const int rank = comm->rank(), ranks = comm->size();
  if (argc < 4) {
    if (rank == 0) std::cerr << "usage: firn_mpi_check settling|crushed STEPS OUT [THREADS]\n";
    return 2;
  }
  const std::string which = argv[1];
  const long steps = std::stol(argv[2]);
  firn::SimulationConfig cfg = config(1e-5, Vec3(0, 0, -9.81), argc > 4 ? std::atoi(argv[4]) : 1);
  // A 5th argument "serial": the same run as one process (no communicator), to compare with.
  if (!(argc > 5 && std::string(argv[5]) == "serial")) cfg.communicator = comm;
  try {
    auto sim = which == "settling" ? settling_box(cfg)
               : which == "drift"  ? drift(cfg)
               : which == "heap"   ? heap(cfg)
               : which == "plate"  ? scattering_spheres(0.0, cfg.threads, true, comm)
                                   : crushed_sample(cfg);
    // In 8 parts, the halo's and the migration's promises checked after each (exit 4 if broken).
    for (int part = 0; part < 8; ++part) {
      sim->run_steps(steps * (part + 1) / 8 - steps * part / 8);
      if (!cfg.communicator) continue;
      const std::string broken = broken_promise(*sim, ranks);
      std::uint64_t failed = broken.empty() ? 0 : 1;
      comm->sum(&failed, 1);
      if (!broken.empty()) std::cerr << "rank " << rank << " at step " << sim->step_count() << ": " << broken << "\n";
      if (failed) return 4;
    }
    const firn::ParticleStore& p = sim->particles();
    // Each rank's own particles: id, then the state; and the bonds whose first particle it owns.
    struct Row {
      std::int64_t id;
      double v[15];
    };
    std::vector<char> mine;
    std::size_t owned = 0, ghosts = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.flags[i] & firn::ParticleStore::ghost) {
        ++ghosts;
        continue;
      }
      ++owned;
      Row row{p.id[i], {}};
      const firn::Vec3* fields[5] = {&p.position[i], &p.velocity[i], &p.angular_velocity[i], &p.force[i], &p.torque[i]};
      for (int f = 0; f < 5; ++f)
        for (int a = 0; a < 3; ++a) row.v[3 * f + a] = (*fields[f])[a];
      put(mine, row);
    }
    std::vector<char> bonds;
    const firn::BondStore& b = sim->bonds();
    std::size_t broken = 0;
    for (std::size_t k = 0; k < b.size(); ++k) {
      const auto i = static_cast<std::size_t>(b.first[k]), j = static_cast<std::size_t>(b.second[k]);
      // Each bond once: its anchor's (the particle of lower id) owner's.
      if (p.flags[p.id[i] < p.id[j] ? i : j] & firn::ParticleStore::ghost) continue;
      broken += b.broken[k];
      put(bonds, p.id[i]);
      put(bonds, p.id[j]);
      put(bonds, b.normal_force[k]);
      put(bonds, b.shear_force[k].x());
      put(bonds, b.shear_force[k].y());
      put(bonds, b.shear_force[k].z());
      put(bonds, b.broken[k]);
    }
    std::cerr << "rank " << rank << " of " << ranks << ": " << owned << " own, " << ghosts << " ghosts, "
              << sim->stats().rebuilds << " builds, " << sim->stats().sorts << " re-sorts, skin "
              << sim->config().skin << " m\n";
    const std::vector<char> all = gather(mine, rank, ranks), all_bonds = gather(bonds, rank, ranks);
    std::uint64_t counts[2] = {owned, broken};
    comm->sum(counts, 2);
    std::vector<double> shares(static_cast<std::size_t>(ranks), 0.0);
    shares[static_cast<std::size_t>(rank)] = static_cast<double>(owned);
    comm->sum(shares.data(), ranks);
    const double most = *std::max_element(shares.begin(), shares.end());
    const double balance = most / (static_cast<double>(counts[0]) / ranks);
    if (rank == 0) {
      std::vector<Row> rows(all.size() / sizeof(Row));
      std::memcpy(rows.data(), all.data(), all.size());
      std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& c) { return a.id < c.id; });
      constexpr std::size_t bond_bytes = 2 * sizeof(std::int64_t) + 4 * sizeof(double) + 1;
      std::vector<std::vector<char>> bond_rows;
      for (std::size_t at = 0; at + bond_bytes <= all_bonds.size(); at += bond_bytes)
        bond_rows.emplace_back(all_bonds.begin() + static_cast<std::ptrdiff_t>(at), all_bonds.begin() + static_cast<std::ptrdiff_t>(at + bond_bytes));
      std::sort(bond_rows.begin(), bond_rows.end(), [](const auto& a, const auto& c) {
        std::int64_t a0, a1, c0, c1;
        std::memcpy(&a0, a.data(), 8), std::memcpy(&a1, a.data() + 8, 8), std::memcpy(&c0, c.data(), 8), std::memcpy(&c1, c.data() + 8, 8);
        return std::min(a0, a1) != std::min(c0, c1) ? std::min(a0, a1) < std::min(c0, c1) : std::max(a0, a1) < std::max(c0, c1);
      });
      std::ofstream out(argv[3], std::ios::binary);
      out.write(reinterpret_cast<const char*>(rows.data()), static_cast<std::streamsize>(rows.size() * sizeof(Row)));
      for (const auto& r : bond_rows) out.write(r.data(), static_cast<std::streamsize>(r.size()));
      std::cout << which << " at " << ranks << " ranks after " << steps << " steps: " << counts[0] << " particles, "
                << bond_rows.size() << " bonds (" << counts[1] << " broken), kinetic energy " << sim->kinetic_energy()
                << " J";
      for (const auto& w : sim->walls()) std::cout << ", wall " << w.name << " force z " << w.force.z() << " N";
      for (const auto& t : sim->tools()) std::cout << ", tool " << t.name << " force z " << t.force.z() << " N";
      std::cout << "; most owned by one rank " << most << " = " << balance << " x its share" << std::endl;
      // (The heap's cuts balance work, 1 + pairs a particle, so the bed's few-contact spheres
      // make the count per rank less even: 1.24 at 4 ranks, against 2.9 were the cuts to stay.)
      if ((which == "drift" && balance > 1.2) || (which == "heap" && balance > 1.3)) return 3;
    } else {
      sim->kinetic_energy();  // (a sum over the ranks: every rank takes part)
    }
  } catch (const std::exception& e) {
    std::cerr << "rank " << rank << ": " << e.what() << std::endl;
    comm->abort(1);
  }
  return 0;
}
