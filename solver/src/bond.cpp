#include <firn/bond.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace firn {

void BondParameters::validate() const {
  auto require = [](bool ok, const std::string& key, double v, const std::string& range) {
    if (!ok) throw Error("bond " + key + " = " + std::to_string(v) + " is out of range " + range);
  };
  require(radius_ratio > 0 && radius_ratio <= 1, "ratio", radius_ratio, "(0, 1]");
  require(normal_stiffness > 0 && std::isfinite(normal_stiffness), "normal stiffness", normal_stiffness,
          "(0, inf) N/m^3");
  require(young >= 0 && std::isfinite(young), "young", young, "[0, inf) Pa");
  require(shear_stiffness >= 0 && std::isfinite(shear_stiffness), "shear stiffness", shear_stiffness, "[0, inf) N/m^3");
  require(poisson > -1 && poisson < 0.5, "poisson", poisson, "(-1, 0.5)");
  require(normal_strength > 0, "normal strength", normal_strength, "(0, inf) Pa");
  require(shear_strength > 0, "shear strength", shear_strength, "(0, inf) Pa");
  require(damping >= 0 && damping <= 1, "damping", damping, "[0, 1]");
}

std::size_t BondStore::intact() const {
  return static_cast<std::size_t>(std::count(broken.begin(), broken.end(), std::uint8_t{0}));
}

void BondStore::add(Index i, Index j, double length, double min_radius, const BondParameters& p) {
  if (i > j) std::swap(i, j);
  first.push_back(i);
  second.push_back(j);
  radius.push_back(p.radius_ratio * min_radius);
  rest_length.push_back(length);
  const double k = p.young > 0 ? p.young / length : p.normal_stiffness;
  kn.push_back(k);
  ks.push_back(p.shear_stiffness > 0 ? p.shear_stiffness : k / (2.0 * (1.0 + p.poisson)));
  normal_strength.push_back(p.normal_strength);
  shear_strength.push_back(p.shear_strength);
  damping.push_back(p.damping);
  normal_force.push_back(0.0);
  shear_force.push_back(Vec3::Zero());
  twist_moment.push_back(0.0);
  bend_moment.push_back(Vec3::Zero());
  stress_ratio.push_back(0.0);
  broken.push_back(0);
  break_time.push_back(-1.0);
}

namespace {
template <class T>
void reorder(std::vector<T>& a, const std::vector<std::size_t>& order) {
  std::vector<T> out(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) out[k] = a[order[k]];
  a.swap(out);
}
}  // namespace

void BondStore::renumber(const std::vector<Index>& new_index_of_old) {
  std::vector<std::uint8_t> kept(size(), 1);
  for (std::size_t b = 0; b < size(); ++b) {
    Index i = new_index_of_old[static_cast<std::size_t>(first[b])];
    Index j = new_index_of_old[static_cast<std::size_t>(second[b])];
    if (i < 0 || j < 0) {
      kept[b] = 0;
      continue;
    }
    if (i > j) {
      // i and j swap roles: what acts on "i" is now what acted on the other particle.
      // The normal flips too, so the scalars along it (normal force, twist) keep their values.
      std::swap(i, j);
      shear_force[b] = -shear_force[b];
      bend_moment[b] = -bend_moment[b];
    }
    first[b] = i;
    second[b] = j;
  }
  std::vector<std::size_t> order;
  for (std::size_t b = 0; b < size(); ++b)
    if (kept[b]) order.push_back(b);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return first[a] != first[b] ? first[a] < first[b] : second[a] < second[b];
  });
  keep(order);
}

void BondStore::keep(const std::vector<std::size_t>& order) {
  reorder(first, order);
  reorder(second, order);
  reorder(radius, order);
  reorder(rest_length, order);
  reorder(kn, order);
  reorder(ks, order);
  reorder(normal_strength, order);
  reorder(shear_strength, order);
  reorder(damping, order);
  reorder(normal_force, order);
  reorder(shear_force, order);
  reorder(twist_moment, order);
  reorder(bend_moment, order);
  reorder(stress_ratio, order);
  reorder(broken, order);
  reorder(break_time, order);
}

}  // namespace firn
