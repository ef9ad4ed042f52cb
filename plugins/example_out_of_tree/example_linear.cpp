// A minimal contact law as a template for your own: a linear normal spring with
// no damping and no friction. It uses only Firn's public headers.
#include <firn/plugin.hpp>

#include <vector>

namespace {

struct ExampleKernel {
  static constexpr int history_size = 0;  // no per-contact memory
  double stiffness = 1e4;                 // N/m
  firn::Index materials = 0;

  firn::Index material_count() const { return materials; }
  bool rolling() const { return false; }
  // Called for W contacts at a time (4, or 8 where the CPU has AVX-512): each firn::LaneOf<W>
  // holds one value per contact.
  template <int W>
  FIRN_KERNEL_INLINE void operator()(const firn::ContactLanes<W>& c, double, firn::ResultLanes<W>& out) const {
    out.force = (stiffness * c.overlap) * c.normal;
  }
};

class ExampleLinear final : public firn::KernelContactLaw<ExampleKernel> {
 public:
  std::string name() const override { return "example_linear"; }
  std::vector<firn::OptionSpec> option_specs() const override {
    return {{"stiffness", "number", "N/m", "1e4", "normal spring stiffness"}};
  }
  void configure(const firn::Options& options) override {
    firn::check_options("contact law example_linear", options, option_specs());
    kernel_.stiffness = firn::option_number(options, "stiffness", 1e4);
    if (!(kernel_.stiffness > 0)) throw firn::Error("contact law example_linear: stiffness must be > 0");
  }
  void prepare(const firn::MaterialTable& materials) override {
    kernel_.materials = static_cast<firn::Index>(materials.size());
  }
  double contact_duration(firn::Index, double, double mass_eff, double) const override {
    return firn::pi * std::sqrt(mass_eff / kernel_.stiffness);
  }
};

}  // namespace

FIRN_PLUGIN(ExampleLinear, "example_linear", "example out-of-tree law: linear normal spring, no friction")
