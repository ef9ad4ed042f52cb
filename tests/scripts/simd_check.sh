#!/usr/bin/env bash
# Runs a scene with each compiled version of the contact, bond and particle loops this CPU runs
# (AVX2 with AVX-512's registers, FIRN_NO_AVX512=1: AVX2, FIRN_NO_AVX2=1: portable) and compares
# every output file byte for byte with the portable run's: all do the same IEEE operations
# (solver/include/firn/lanes.hpp), so a scene's results do not depend on the CPU.
#   simd_check.sh FIRN SCENE_DIR SCENE WORKDIR [--set key=value ...]
set -euo pipefail
firn=$1 scene_dir=$2 scene=$3 work=$4
shift 4
rm -rf "$work"
mkdir -p "$work"
cd "$scene_dir"
run() {  # run NAME [ENV=VALUE]
  local name=$1
  shift
  env "$@" "$firn" run "$scene" "${args[@]}" --out "$work/$name" --threads 1 > "$work/$name.log" 2>&1 ||
    { cat "$work/$name.log"; echo "FAIL: the run with the $name loops failed"; exit 1; }
}
args=("$@")
run portable FIRN_NO_AVX2=1
run avx2 FIRN_NO_AVX512=1
run best
grep -q avx2 /proc/cpuinfo 2> /dev/null || echo "note: this CPU has no AVX2: every run took the portable loops"
grep -q avx512vl /proc/cpuinfo 2> /dev/null || echo "note: this CPU has no AVX-512VL: the best run took the AVX2 loops"
# run.json and log.txt (the run's record and log) hold times and the loops' names: not compared.
files=$(cd "$work/portable" && find . -type f ! -name run.json ! -name log.txt | sort)
[ -n "$files" ] || { echo "FAIL: no output files"; exit 1; }
for name in avx2 best; do
  [ "$files" = "$(cd "$work/$name" && find . -type f ! -name run.json ! -name log.txt | sort)" ] || { echo "FAIL: the $name run wrote different files"; exit 1; }
  for f in $files; do
    cmp -s "$work/$name/$f" "$work/portable/$f" || { echo "FAIL: $f differs between the $name and portable runs"; exit 1; }
  done
  # The printed results (not the timing lines) agree too.
  diff <(grep '^result ' "$work/$name.log") <(grep '^result ' "$work/portable.log") ||
    { echo "FAIL: the printed results of the $name run differ"; exit 1; }
done
echo "ok: $(echo "$files" | wc -l) files and $(grep -c '^result ' "$work/portable.log") results identical in 3 runs"
