// Setting a simulation up: its laws, bonds, walls and tools, prepare()'s checks, and the time step.
#include "../parallel/exact_sum.hpp"
#include "distributed.hpp"
#include "internal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <span>

namespace firn::detail {

Engine::Engine(SimulationConfig config) : config_(std::move(config)) {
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
  config_.domain.validate();
  periodic_ = config_.domain.periodic_box();
  if (config_.communicator) {
    dist_ = std::make_unique<Distributed>();
    dist_->comm = config_.communicator;
    dist_->rank = dist_->comm->rank();
    dist_->ranks = dist_->comm->size();
  }
  threads_ = config_.threads > 0 ? config_.threads : thread_count();
  neighbors_.threads = threads_;
  neighbors_.periodic = periodic_;
  wall_scratch_.resize(static_cast<std::size_t>(std::max(threads_, 1)));
  queues_ = std::make_unique<PassQueues>();
}

Engine::~Engine() = default;

void Engine::set_contact_law(std::unique_ptr<ContactLaw> law) {
  law_ = std::move(law);
  prepared_ = false;
  law_ready_ = false;
}

std::size_t Engine::add_bonds(const std::vector<Index>& group, double distance, const BondParameters& parameters,
                              double factor) {
  parameters.validate();
  if (partitioned())
    throw Error("bonds added after the run has been split over MPI ranks are not distributed yet: add them before "
                "the first step");
  const ParticleStore& p = particles_;
  const bool relative = factor > 0.0;
  if (group.empty() || !(relative || distance > 0)) return 0;
  std::vector<char> member(p.size(), 0);
  for (Index i : group) member.at(static_cast<std::size_t>(i)) = 1;
  double rmin = std::numeric_limits<double>::infinity(), rmax = 0.0;
  for (Index i : group) {
    rmin = std::min(rmin, p.radius[static_cast<std::size_t>(i)]);
    rmax = std::max(rmax, p.radius[static_cast<std::size_t>(i)]);
  }
  // A list with skin = distance - 2 rmin holds every pair closer than `distance`; one with
  // (factor - 1) 2 rmax every pair closer than factor (Ri + Rj).
  NeighborList candidates;
  candidates.skin = relative ? std::max(0.0, (factor - 1.0) * 2.0 * rmax) : std::max(0.0, distance - 2.0 * rmin);
  candidates.periodic = periodic_;
  candidates.build(p);
  std::size_t made = 0;
  for (std::size_t k = 0; k < candidates.first.size(); ++k) {
    const Index i = candidates.first[k], j = candidates.second[k];
    if (!member[static_cast<std::size_t>(i)] || !member[static_cast<std::size_t>(j)]) continue;
    const double length = periodic_.nearest_image(p.position[i] - p.position[j]).norm();
    if (length >= (relative ? factor * (p.radius[i] + p.radius[j]) : distance)) continue;
    bonds_.add(i, j, length, std::min(p.radius[i], p.radius[j]), parameters);
    ++made;
  }
  // Keep the store ordered by first particle (threads take slices of it).
  std::vector<Index> identity(p.size());
  std::iota(identity.begin(), identity.end(), 0);
  bonds_.renumber(identity);
  prepared_ = false;
  bonds_made_ += made;
  return made;
}

std::vector<int> Engine::intact_bond_count() const {
  std::vector<int> count(particles_.size(), 0);
  for (std::size_t b = 0; b < bonds_.size(); ++b)
    if (!bonds_.broken[b]) {
      ++count[static_cast<std::size_t>(bonds_.first[b])];
      ++count[static_cast<std::size_t>(bonds_.second[b])];
    }
  return count;
}

Index Engine::add_wall(Wall wall) {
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

Index Engine::add_tool(Tool tool) {
  if (tool.name.empty()) tool.name = "tool " + std::to_string(tools_.size() + 1);
  if (tool.mesh.triangle_count() == 0) throw Error("tool '" + tool.name + "' has no triangles");
  if (!tool.position.allFinite() || !tool.orientation.coeffs().allFinite())
    throw Error("tool '" + tool.name + "': its placement is not finite");
  tool.orientation.normalize();
  tools_.push_back(std::move(tool));
  prepared_ = false;
  return static_cast<Index>(tools_.size() - 1);
}

double Engine::timestep() {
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

TimeStepReport Engine::time_step_report() const {
  TimeStepReport r;
  r.chosen = timestep_fixed_ ? config_.timestep : 0.0;
  const double inf = std::numeric_limits<double>::infinity();
  r.rayleigh = inf;
  r.contact = inf;
  const ParticleStore& p = particles_;
  if (p.size() == 0 && insertions_.empty()) {
    r.critical = inf;
    r.limited_by = "nothing (no particles)";
    return r;
  }
  // Smallest particle of each material in use: it has the shortest Rayleigh step and contact. The
  // spheres the insertions will add count too, so that a pour's step is known before its first.
  const std::size_t nmat = materials_.size();
  std::vector<double> rmin(nmat, inf);
  for (std::size_t i = 0; i < p.size(); ++i) {
    auto& m = rmin[static_cast<std::size_t>(p.material[i])];
    m = std::min(m, p.radius[i]);
  }
  for (const Insertion& insertion : insertions_) {
    if (insertion.material < 0 || static_cast<std::size_t>(insertion.material) >= nmat) continue;
    auto& m = rmin[static_cast<std::size_t>(insertion.material)];
    m = std::min(m, 0.5 * insertion.distribution().smallest());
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
    // This rank's particles only: a report must not wait for the other ranks (a failing rank
    // writes one alone); the step itself is chosen once, before the particles are split.
    speed = std::max(local_max_speed(), p.size() > 0 ? std::sqrt(2.0 * g * (hi - lo)) : 0.0);
    for (const Insertion& insertion : insertions_) speed = std::max(speed, insertion.velocity.norm());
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

void Engine::prepare() {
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
  for (const auto& i : insertions_)
    if (i.material < 0 || i.material >= nmat) throw Error("insertion '" + i.name + "' has an undefined material");
  if (p.size() > 0 && !law_) throw Error("the simulation has particles but no contact law (e.g. \"hertz_mindlin\")");
  if (bonds_.size() > 0 && !bond_law_)
    throw Error("the simulation has bonds but no bond law (e.g. \"parallel_bond\")");
  check_distributable();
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
  // (Over MPI ranks the largest of all: a rank may hold none yet, as when a pour begins.)
  const double largest = largest_radius();
  if (config_.skin == 0.0 && largest > 0.0) {
    auto_skin_ = true;
    config_.skin = std::min(auto_skin_start * largest, periodic_skin_limit());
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
  build_tool_indexes(largest);
  prepared_ = true;
  prepared_once_ = true;
  prepared_particles_ = p.size();
  prepared_law_ = law_.get();
  check_domain(prepared_next_id_);  // before the build, which would remove what starts outside
  rebuild_neighbors();
  check_start_overlaps(prepared_next_id_);
  prepared_next_id_ = p.next_id;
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

double Engine::largest_radius() const {
  double rmax = 0.0;
  for (double r : particles_.radius) rmax = std::max(rmax, r);
  if (dist_) dist_->comm->max(&rmax, 1);
  return rmax;
}

void Engine::build_tool_indexes(double rmax) {
  if (tools_.empty() || !(rmax > 0.0)) return;
  // Cells about a particle's reach: a query then visits a few cells.
  for (auto& t : tools_) t.mesh.build_index(2.0 * (rmax + config_.skin));
}

double Engine::kinetic_energy() const {
  const ParticleStore& p = particles_;
  const auto term = [&](std::size_t i) {
    return 0.5 * p.mass[i] * p.velocity[i].squaredNorm() + 0.5 * p.angular_velocity[i].squaredNorm() / p.inv_inertia[i];
  };
  double e = 0.0;
  if (partitioned()) {  // the same bits at any rank count
    exact_sums(*dist_->comm, 1, [&](auto add) {
      for (std::size_t i = 0; i < p.size(); ++i)
        if (!is_ghost(i)) add(0, term(i));
    }, &e);
    return e;
  }
  for (std::size_t i = 0; i < p.size(); ++i) e += term(i);
  return e;
}

double Engine::local_max_speed() const {
  double v2 = 0.0;
  // Not the ghosts': theirs is their owner's velocity at the halo exchange, before the second kick.
  const bool split = partitioned();
  for (std::size_t i = 0; i < particles_.size(); ++i)
    if (!split || !is_ghost(i)) v2 = std::max(v2, particles_.velocity[i].squaredNorm());
  return std::sqrt(v2);
}

double Engine::max_speed() const {
  double v = local_max_speed();
  if (partitioned()) dist_->comm->max(&v, 1);
  return v;
}

void Engine::check_start_overlaps(std::int64_t first_id) const {
  const double limit = config_.max_start_overlap;
  if (!(limit < std::numeric_limits<double>::infinity())) return;
  const ParticleStore& p = particles_;
  const auto is_new = [&](std::size_t i) { return p.id[i] >= first_id; };
  const auto where = [&](std::size_t i) {
    std::ostringstream o;
    o << "particle " << p.id[i] + 1 << " at (" << p.position[i].x() << ", " << p.position[i].y() << ", "
      << p.position[i].z() << ") m";
    return o.str();
  };
  // Each place beyond the limit is counted; the deepest is described (by `describe`, only then).
  std::size_t count = 0;
  double worst = 0.0;
  std::string worst_text;
  const auto note = [&](double share, const auto& describe) {
    ++count;
    if (!(share > worst)) return;
    worst = share;
    std::ostringstream o;
    describe(o);
    worst_text = o.str();
  };
  // Pairs: the neighbour list holds every pair within reach.
  for (std::size_t k = 0; k < neighbors_.first.size(); ++k) {
    const auto i = static_cast<std::size_t>(neighbors_.first[k]), j = static_cast<std::size_t>(neighbors_.second[k]);
    if (!is_new(i) && !is_new(j)) continue;
    const double overlap = p.radius[i] + p.radius[j] - periodic_.nearest_image(p.position[i] - p.position[j]).norm();
    const double share = overlap / std::min(p.radius[i], p.radius[j]);
    if (!(share > limit)) continue;
    note(share, [&](std::ostream& o) {
      o << where(i) << " and " << where(j) << " overlap by " << overlap << " m, " << 100.0 * share
        << " % of the smaller radius";
    });
  }
  // Walls: an overlap beyond the limit, or a particle behind an infinite plane (its normal the
  // wrong way, or the particle on the wrong side), which would fall through it unseen.
  for (const Wall& w : walls_)
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!is_new(i)) continue;
      if (w.kind == Wall::Kind::plane && w.plane.half_u == 0.0 && w.plane.half_v == 0.0 &&
          (p.position[i] - w.plane.point).dot(w.plane.normal) < 0.0) {
        note(std::numeric_limits<double>::infinity(), [&](std::ostream& o) {
          o << where(i) << " is behind wall '" << w.name << "' (its centre on the side the normal points away "
            << "from: is the normal the wrong way?)";
        });
      } else if (const auto hit = w.hit(p.position[i], p.radius[i]); hit && hit->overlap / p.radius[i] > limit) {
        note(hit->overlap / p.radius[i], [&](std::ostream& o) {
          o << where(i) << " overlaps wall '" << w.name << "' by " << hit->overlap << " m, "
            << 100.0 * hit->overlap / p.radius[i] << " % of its radius";
        });
      }
    }
  // Tools: the mesh contacts of each new particle among its candidate triangles.
  std::vector<MeshContact> found;
  for (std::size_t t = 0; t < tools_.size(); ++t) {
    const Tool& tool = tools_[t];
    const ToolCandidates& tc = tool_candidates_[t];
    for (std::size_t c = 0; c < tc.particle.size(); ++c) {
      const auto i = static_cast<std::size_t>(tc.particle[c]);
      if (!is_new(i)) continue;
      found.clear();
      const std::span<const Index> candidates(tc.triangle.data() + tc.start[c], tc.start[c + 1] - tc.start[c]);
      sphere_mesh_contacts(tool.mesh, tool.to_body(p.position[i]), p.radius[i], candidates, found,
                           tc.bounds.data() + tc.start[c]);
      double deepest = 0.0;
      for (const MeshContact& mc : found) deepest = std::max(deepest, mc.overlap);
      const double share = deepest / p.radius[i];
      if (!(share > limit)) continue;
      note(share, [&](std::ostream& o) {
        o << where(i) << " overlaps tool '" << tool.name << "' by " << deepest << " m, " << 100.0 * share
          << " % of its radius";
      });
    }
  }
  if (count == 0) return;
  std::ostringstream o;
  o << count << " place" << (count == 1 ? "" : "s") << " where particles were added overlap by more than "
    << 100.0 * limit << " % of a radius, or start behind a wall; the worst: " << worst_text
    << ". Overlapping spheres start with large forces and fly apart: place them apart, or allow it with the "
       "simulation's start_overlap";
  throw Error(o.str());
}

}  // namespace firn::detail
