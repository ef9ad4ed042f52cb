#pragma once
// Writing a contact law: a kernel struct with the per-contact maths, and KernelContactLaw<Kernel>,
// which turns it into a ContactLaw whose block loops (firn/detail/contact_loops.hpp) inline the
// kernel, W contacts at a time. docs/plugins.md walks through a complete law.
//
// `Kernel` provides
//   static constexpr int history_size;       // doubles of per-contact memory (springs), 0 for none
//   static void reverse_history(double* h);  // optional: by default each double changes sign, as
//                                            // springs between the particles do
//   bool rolling() const;                    // false: angular velocity and rolling torque skipped
//   Index material_count() const;            // rows of the per-material-pair tables (LaneRows)
//   template <int W>
//   FIRN_KERNEL_INLINE void operator()(const ContactLanes<W>& c, double dt, ResultLanes<W>& out) const;
// and is called for W contacts at a time (W: 4, or 8 where the CPU has AVX-512), one per lane of
// each LaneOf<W>; c.history[l] points at lane l's history_size() doubles (zero for a new contact).
#include <firn/contact.hpp>
#include <firn/detail/contact_loops.hpp>

namespace firn {

/// Implements the virtual block interface for a kernel type; a plugin derives from this.
template <class Kernel>
class KernelContactLaw : public ContactLaw {
 public:
  int history_size() const override { return Kernel::history_size; }
  void reverse_history(double* history) const override {
    if constexpr (requires { Kernel::reverse_history(history); })
      Kernel::reverse_history(history);
    else
      for (int k = 0; k < Kernel::history_size; ++k) history[k] = -history[k];
  }
  void particle_pairs(PairBlock& block) const override {
    run_lanes([&](auto width) FIRN_LAMBDA_INLINE { detail::pair_block_loop<decltype(width)::value>(kernel_, block); });
  }
  void wall_contacts(WallBlock& block) const override {
    run_lanes([&](auto width) FIRN_LAMBDA_INLINE { detail::wall_block_loop<decltype(width)::value>(kernel_, block); });
  }

 protected:
  Kernel kernel_;
};

}  // namespace firn

