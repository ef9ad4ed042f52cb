#include <firn/material.hpp>

#include <cmath>

namespace firn {

namespace {
void require(bool ok, const std::string& material, const std::string& key, double value, const std::string& range) {
  if (!ok)
    throw Error("material '" + material + "': " + key + " = " + std::to_string(value) + " is out of range " + range);
}
}  // namespace

void Material::validate() const {
  require(density > 0 && std::isfinite(density), name, "density", density, "(0, inf) kg/m^3");
  require(young > 0 && std::isfinite(young), name, "young", young, "(0, inf) Pa");
  require(poisson > -1.0 && poisson < 0.5, name, "poisson", poisson, "(-1, 0.5)");
  require(friction >= 0 && std::isfinite(friction), name, "friction", friction, "[0, inf)");
  require(restitution > 0 && restitution <= 1, name, "restitution", restitution, "(0, 1]");
  require(rolling_friction >= 0 && std::isfinite(rolling_friction), name, "rolling_friction", rolling_friction,
          "[0, inf)");
}

Index MaterialTable::add(const Material& m) {
  m.validate();
  materials_.push_back(m);
  return static_cast<Index>(materials_.size() - 1);
}

MaterialPair MaterialTable::mix(const Material& a, const Material& b) {
  MaterialPair p{};
  p.young_eff = 1.0 / ((1 - a.poisson * a.poisson) / a.young + (1 - b.poisson * b.poisson) / b.young);
  p.shear_eff = 1.0 / (2 * (2 - a.poisson) * (1 + a.poisson) / a.young + 2 * (2 - b.poisson) * (1 + b.poisson) / b.young);
  p.friction = 0.5 * (a.friction + b.friction);
  p.restitution = 0.5 * (a.restitution + b.restitution);
  p.rolling_friction = 0.5 * (a.rolling_friction + b.rolling_friction);
  return p;
}

std::vector<MaterialPair> MaterialTable::pair_table() const {
  std::vector<MaterialPair> t;
  t.reserve(size() * size());
  for (const auto& a : materials_)
    for (const auto& b : materials_) t.push_back(mix(a, b));
  return t;
}

}  // namespace firn
