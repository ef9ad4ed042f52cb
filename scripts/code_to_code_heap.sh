#!/usr/bin/env bash
# Code to code, the heap: angle_of_repose.lua at fast fidelity in Firn, and the same pour in LIGGGHTS
# 3.8 (the pedestal mesh, a catch floor, spheres inserted 16 every 10 ms at 0.1 m/s in the same disc
# 20 mm above the pedestal, 2,000 in all, E = 9 MPa, dt 5e-6 s, friction 0.3, restitution 0.2,
# rolling friction 0.2 with LIGGGHTS's epsd and no rolling dashpot, Firn's `epsd`), both measured by
# the same code (scenes/lib/heap.lua; LIGGGHTS's final spheres through scenes/heap_measure.lua).
# Prints a line per run and the means; docs/validation.md, "Code to code", has a run of it.
#   scripts/code_to_code_heap.sh [SEEDS] [BUILD_DIR]     (SEEDS: how many of each, default 3)
set -euo pipefail
cd "$(dirname "$0")/.."
seeds="${1:-3}"
build="${2:-${FIRN_BUILD_DIR:-build}}"
command -v liggghts > /dev/null || { echo "liggghts not found: apt-get install -y liggghts"; exit 2; }
[ -x "$build/bin/firn" ] || { echo "no $build/bin/firn: build first (scripts/setup.sh)"; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# LIGGGHTS wants its seeds prime and above 10,000: the insertion's seed of run s is one of these.
# (None may be the particle distribution's own seed, 15485917: LIGGGHTS refuses a seed used twice.)
primes=(15485867 32452843 32452867 49979687 49979693 67867967 67867979 86028121 86028157 104729)
angle() { awk '/^result angle_of_repose / {print $4}' "$1"; }

for ((s = 1; s <= seeds; s++)); do
  "$build/bin/firn" run scenes/angle_of_repose.lua --set fidelity=fast --set seed=$s --threads 1 \
    --out "$work/firn_$s" --overwrite --quiet > "$work/firn_$s.log" 2>&1 || true
  echo "firn seed $s: $(angle "$work/firn_$s.log") deg"

  dir="$work/liggghts_$s"
  mkdir -p "$dir"
  cat > "$dir/in.heap" <<EOF
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region domain block -0.05 0.05 -0.05 0.05 -0.0101 0.03 units box
create_box 1 domain
neighbor 0.00015 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 9e6
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.2
fix m4 all property/global coefficientFriction peratomtypepair 1 0.3
fix m5 all property/global coefficientRollingFriction peratomtypepair 1 0.2
fix m6 all property/global coefficientRollingViscousDamping peratomtypepair 1 0.0
pair_style gran model hertz tangential history rolling_friction epsd
pair_coeff * *
timestep 5e-6
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix pedestal all mesh/surface file $PWD/resources/meshes/repose_cylinder.stl type 1 scale 0.0005
fix walls all wall/gran model hertz tangential history rolling_friction epsd mesh n_meshes 1 meshes pedestal
fix floor all wall/gran model hertz tangential history rolling_friction epsd primitive type 1 zplane -0.01
fix pts all particletemplate/sphere 15485863 atom_type 1 density constant 917 radius constant 0.0005
fix pdd all particledistribution/discrete 15485917 1 pts 1.0
region sieve cylinder z 0 0 0.00375 0.02 0.02101 units box
fix ins all insert/rate/region seed ${primes[$(( (s + 4) % 10 ))]} distributiontemplate pdd nparticles 2000 particlerate 1600 &
    insert_every 2000 overlapcheck yes all_in yes vel constant 0 0 -0.1 region sieve ntry_mc 10000
fix integr all nve/sphere
dump d all custom ${LIGGGHTS_STEPS:-326000} final.txt id x y z radius
dump_modify d format "%d %.12g %.12g %.12g %.12g"
run ${LIGGGHTS_STEPS:-326000}
EOF
  if (cd "$dir" && OMP_NUM_THREADS=1 liggghts -in in.heap > log.txt 2>&1); then
    # The last frame of the dump (it also holds the first).
    awk '/^ITEM: TIMESTEP/ {n = 0} NF == 5 && $1 ~ /^[0-9]+$/ {row[++n] = $2 "," $3 "," $4 "," $5}
         END {print "x,y,z,radius"; for (k = 1; k <= n; ++k) print row[k]}' "$dir/final.txt" > "$dir/heap.csv"
    "$build/bin/firn" run scenes/heap_measure.lua --set packing="$dir/heap.csv" --set scale=0.5 \
      --out "$work/measure_$s" --overwrite --quiet > "$dir/measure.log" 2>&1 || true
    echo "liggghts seed $s: $(angle "$dir/measure.log") deg ($(grep -c . "$dir/heap.csv") spheres)"
  else
    tail -5 "$dir/log.txt"
    echo "liggghts seed $s: failed"
  fi
done
