#include <firn/particles.hpp>

namespace firn {

Index ParticleStore::add(const Vec3& x, double r, double density, Index material_id, const Vec3& v,
                         const Vec3& w) {
  if (!(r > 0.0)) throw Error("particle radius must be > 0, got " + std::to_string(r));
  if (!(density > 0.0)) throw Error("particle density must be > 0, got " + std::to_string(density));
  if (!x.allFinite() || !v.allFinite() || !w.allFinite()) throw Error("particle position or velocity is not finite");
  const double m = density * 4.0 / 3.0 * pi * r * r * r;
  const double inertia = 0.4 * m * r * r;  // solid sphere
  const Index index = static_cast<Index>(size());
  position.push_back(x);
  velocity.push_back(v);
  angular_velocity.push_back(w);
  force.push_back(Vec3::Zero());
  torque.push_back(Vec3::Zero());
  radius.push_back(r);
  mass.push_back(m);
  inv_mass.push_back(1.0 / m);
  inv_inertia.push_back(1.0 / inertia);
  material.push_back(material_id);
  id.push_back(next_id++);
  flags.push_back(0);
  return index;
}

namespace {
template <class Array>
void apply(Array& a, const std::vector<Index>& order, Array& scratch) {
  scratch.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = a[static_cast<std::size_t>(order[k])];
  a.swap(scratch);
}
}  // namespace

void ParticleStore::permute(const std::vector<Index>& order) {
  if (order.size() > size()) throw Error("ParticleStore::permute: order is longer than the store");
  Vec3Array sv;
  std::vector<double> sd;
  std::vector<Index> si;
  std::vector<std::int64_t> sl;
  std::vector<std::uint32_t> su;
  apply(position, order, sv);
  apply(velocity, order, sv);
  apply(angular_velocity, order, sv);
  apply(force, order, sv);
  apply(torque, order, sv);
  apply(radius, order, sd);
  apply(mass, order, sd);
  apply(inv_mass, order, sd);
  apply(inv_inertia, order, sd);
  apply(material, order, si);
  apply(id, order, sl);
  apply(flags, order, su);
}

void ParticleStore::clear_forces() {
  for (auto& f : force) f.setZero();
  for (auto& t : torque) t.setZero();
}

}  // namespace firn
