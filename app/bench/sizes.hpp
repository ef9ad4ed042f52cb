#pragma once
// firn-bench sizes: a settled packing of two sizes 1:4 (half the mass each) against one of the
// small size alone, in the same box, one thread (issue 25: at most twice the cost per
// particle-step). Measures, never asserts.
#include <firn/plugin.hpp>

#include <cstdint>

namespace firn::bench {

/// Rounds of both packings in turn; prints a line per run and a machine-readable summary
/// (`bench sizes packing=...`) with each one's median and the ratio to the one-size packing.
int run_sizes(int repeat, std::int64_t steps, PluginRegistry& registry);

}  // namespace firn::bench
