#!/usr/bin/env bash
# One-thread speed on each core in turn, then all threads: on a shared machine (a VM whose vCPUs
# share host cores with other tenants) the cores can differ by 20-30 % and which one is slow
# changes within minutes, so an unpinned one-thread figure depends on where the run lands.
#   scripts/bench_cores.sh [BUILD_DIR] [BENCHMARK] [--steps N ...]    (defaults: build granular --steps 3000)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
bench=${2:-granular}
shift $(($# > 2 ? 2 : $#))
args=("$@")
[ ${#args[@]} -gt 0 ] || args=(--steps 3000)
exe="$build/bin/firn-bench"
[ -x "$exe" ] || { echo "bench_cores.sh: $exe not found: build firn-bench first (cmake --build $build --target firn-bench)" >&2; exit 1; }
command -v taskset > /dev/null || { echo "bench_cores.sh: taskset not found (Debian package util-linux)" >&2; exit 1; }
line() { grep "^bench $bench threads=" | tail -1; }
for cpu in $(seq 0 $(($(nproc) - 1))); do
  echo "cpu $cpu: $(taskset -c "$cpu" "$exe" "$bench" --threads 1 --cache "$build/bench_cache" "${args[@]}" 2>&1 | line)"
done
echo "all cores: $("$exe" "$bench" --threads "$(nproc)" --cache "$build/bench_cache" "${args[@]}" 2>&1 | line)"
