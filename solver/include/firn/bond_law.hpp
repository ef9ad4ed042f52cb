#pragma once
// Writing a bond law: a kernel struct with the per-bond maths, and KernelBondLaw<Kernel>, which
// turns it into a BondLaw whose block loop (firn/detail/bond_loops.hpp) batches the intact bonds
// `lanes` at a time, gathers their spheres and state, inlines the kernel, and stores and scatters
// what it returns. docs/plugins.md walks through a complete law.
//
// `Kernel` provides
//   Constants block_constants(const BondBlock& block) const;  // what a block's batches share
//                                                             // (dt, a decay factor, ...)
//   template <class Exact>                                    // std::false_type, then, where the
//   FIRN_KERNEL_INLINE bool operator()(BondLanes& b, const Constants& k, BondResultLanes& out,
//                                      Exact) const;          // kernel returned false, std::true_type
// It reads the bond's geometry, its section and strengths from `b`, updates the loads in `b`
// (normal force, shear force, twisting and bending moment, which the loop then stores), and gives
// the force and moment on particle i and whether each lane broke. Returning false (before
// anything is decided) asks for the batch again with Exact = std::true_type, in a copy of the
// loop kept out of line: a rare slow path (libm) that need not weigh on the usual batch.
#include <firn/bond.hpp>
#include <firn/detail/bond_loops.hpp>

namespace firn {

/// Implements the virtual block interface for a bond kernel type; a bond plugin derives from this.
template <class Kernel>
class KernelBondLaw : public BondLaw {
 public:
  void bonds(BondBlock& block) const override {
    run_lanes([&](auto) FIRN_LAMBDA_INLINE { detail::bond_block_loop(kernel_, block); });  // 4 lanes in every version
  }

 protected:
  Kernel kernel_;
};

}  // namespace firn
