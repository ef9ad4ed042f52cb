#!/usr/bin/env bash
# Builds a native release (-march=native, build-native/) and runs firn-bench:
#   scripts/bench.sh [granular] [--steps N] [--threads 1,2] ...
# The first run settles the packing and caches it in build-native/bench_cache.
# Results go to stdout; record them in docs/benchmarks.md with the machine and commit.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-native
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DFIRN_NATIVE=ON -DFIRN_TESTS=OFF > "$build.configure.log" 2>&1 ||
  { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" --target firn-bench firn_hertz_mindlin firn_linear_spring_dashpot
echo "commit $(git rev-parse --short HEAD)$(git diff --quiet || echo ' (modified)'), $(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
exec "$build/bin/firn-bench" "$@"
