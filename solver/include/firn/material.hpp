#pragma once
// Materials and the pairwise mixing rules every contact law starts from.
#include <firn/types.hpp>

#include <string>
#include <vector>

namespace firn {

struct Material {
  std::string name;
  double density = 917.0;      ///< kg/m^3
  double young = 9e9;          ///< Pa
  double poisson = 0.3;        ///< -
  double friction = 0.3;       ///< Coulomb coefficient, -
  double restitution = 0.2;    ///< normal coefficient of restitution, -
  double rolling_friction = 0; ///< -

  /// Throws firn::Error naming the offending field when a value is out of range.
  void validate() const;
};

/// Effective properties of a pair of materials (Hertz-Mindlin conventions).
struct MaterialPair {
  double young_eff;        ///< E* = 1 / ((1-nu1^2)/E1 + (1-nu2^2)/E2)
  double shear_eff;        ///< G* = 1 / (2(2-nu1)(1+nu1)/E1 + 2(2-nu2)(1+nu2)/E2)
  double friction;         ///< arithmetic mean of the two
  double restitution;      ///< arithmetic mean of the two
  double rolling_friction; ///< arithmetic mean of the two
};

class MaterialTable {
 public:
  Index add(const Material& m);  ///< validates, returns the material id
  std::size_t size() const { return materials_.size(); }
  const Material& operator[](Index i) const { return materials_.at(static_cast<std::size_t>(i)); }
  const std::vector<Material>& all() const { return materials_; }
  /// Pair table, row-major size()*size(); index with pair_index().
  std::vector<MaterialPair> pair_table() const;
  Index pair_index(Index a, Index b) const { return a * static_cast<Index>(size()) + b; }
  static MaterialPair mix(const Material& a, const Material& b);

 private:
  std::vector<Material> materials_;
};

}  // namespace firn
