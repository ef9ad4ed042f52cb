#pragma once
// firn-bench pour: a pour onto a plate (built-in insertion), the plate in a walled box against the
// same plate over an unbounded floor (docs/benchmarks.md). Measures, never asserts.
#include <firn/plugin.hpp>

#include <cstdint>

namespace firn::bench {

/// Rounds of both variants in turn on one thread; prints a line per run and a machine-readable
/// summary (`bench pour floor=...`) with each variant's median and its ratio to the walled box.
int run_pour(int repeat, PluginRegistry& registry);

}  // namespace firn::bench
