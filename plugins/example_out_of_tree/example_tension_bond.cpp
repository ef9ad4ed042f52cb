// A minimal bond law as a template for your own: a linear normal spring between the two spheres
// (no shear, no moments) that breaks, for good, when its tensile stress reaches the bond's
// strength. It uses only Firn's public headers: KernelBondLaw does the batching, the loads'
// storage, the forces on both spheres and the bookkeeping of broken bonds.
#include <firn/plugin.hpp>

#include <vector>

namespace {

struct TensionBondKernel {
  // What every batch of a block shares: here the step alone.
  double block_constants(const firn::BondBlock& block) const { return block.dt; }

  // Called for `firn::lanes` bonds at a time: each firn::Lane holds one value per bond.
  // Returning false would ask for an exact slow path (Exact = std::true_type); this law needs none.
  template <class Exact>
  FIRN_KERNEL_INLINE bool operator()(firn::BondLanes& b, const double& dt, firn::BondResultLanes& out, Exact) const {
    const firn::Lane area = firn::pi * b.radius * b.radius;
    b.normal_force -= b.kn * area * b.normal_velocity * dt;  // > 0 compression, < 0 tension
    const firn::Lane tension = -b.normal_force / area;
    out.breaks = tension >= b.normal_strength;
    out.stress_ratio = tension / b.normal_strength;
    out.force = b.normal_force * b.normal;
    out.moment = firn::Vec3L{};
    return true;
  }
};

class ExampleTensionBond final : public firn::KernelBondLaw<TensionBondKernel> {
 public:
  std::string name() const override { return "example_tension_bond"; }
  // sim:bond hands every bond law these two; this one models neither.
  std::vector<firn::OptionSpec> option_specs() const override {
    return {{"compression_breaks", "boolean", "-", "false", "not modelled: must be false"},
            {"relaxation_time", "number", "s", "0", "not modelled: must be 0"}};
  }
  void configure(const firn::Options& options) override {
    firn::check_options("bond law example_tension_bond", options, option_specs());
    if (firn::option_bool(options, "compression_breaks", false) || firn::option_number(options, "relaxation_time", 0.0) != 0.0)
      throw firn::Error("bond law example_tension_bond: compression_breaks and relaxation_time are not modelled");
  }
};

}  // namespace

FIRN_BOND_PLUGIN(ExampleTensionBond, "example_tension_bond",
                 "example out-of-tree bond law: a linear normal spring that breaks in tension")
