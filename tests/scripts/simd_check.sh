#!/usr/bin/env bash
# Runs a scene with the AVX2 contact and bond loops and again with the portable ones
# (FIRN_NO_AVX2=1) and compares every output file byte for byte: the two do the same IEEE
# operations (solver/include/firn/lanes.hpp), so a scene's results do not depend on the CPU.
#   simd_check.sh FIRN SCENE_DIR SCENE WORKDIR [--set key=value ...]
set -euo pipefail
firn=$1 scene_dir=$2 scene=$3 work=$4
shift 4
rm -rf "$work"
mkdir -p "$work"
cd "$scene_dir"
"$firn" run "$scene" "$@" --out "$work/avx2" --threads 1 > "$work/avx2.log" 2>&1 ||
  { cat "$work/avx2.log"; echo "FAIL: the run with the AVX2 loops failed"; exit 1; }
FIRN_NO_AVX2=1 "$firn" run "$scene" "$@" --out "$work/portable" --threads 1 > "$work/portable.log" 2>&1 ||
  { cat "$work/portable.log"; echo "FAIL: the run with the portable loops failed"; exit 1; }
grep -q avx2 /proc/cpuinfo 2> /dev/null || echo "note: this CPU has no AVX2: both runs took the portable loops"
files=$(cd "$work/avx2" && find . -type f | sort)
[ -n "$files" ] || { echo "FAIL: no output files"; exit 1; }
[ "$files" = "$(cd "$work/portable" && find . -type f | sort)" ] || { echo "FAIL: the runs wrote different files"; exit 1; }
for f in $files; do
  cmp -s "$work/avx2/$f" "$work/portable/$f" || { echo "FAIL: $f differs"; exit 1; }
done
# The printed results (not the timing lines) agree too.
diff <(grep '^result ' "$work/avx2.log") <(grep '^result ' "$work/portable.log") ||
  { echo "FAIL: the printed results differ"; exit 1; }
echo "ok: $(echo "$files" | wc -l) files and $(grep -c '^result ' "$work/avx2.log") results identical"
