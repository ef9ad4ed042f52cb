#!/usr/bin/env bash
# Runs LIGGGHTS 3.8 (Debian package liggghts) and firn-bench on the same settled
# packing (firn-bench's cached 10,000-sphere granular packing: same spheres, walls,
# ice parameters, contact model hertz + tangential history + rolling epsd2, dt 1e-7 s)
# and prints both speeds and their ratio, one thread each.
#   scripts/liggghts_compare.sh [STEPS]     (run firn-bench granular once first to make the cache)
# LIGGGHTS_SKIN=m sets LIGGGHTS's neighbour skin (default 0.00015 m, 0.3 x the radius; firn chooses
# its own, 0.00001 m on this packing: docs/model.md, "The skin").
set -euo pipefail
cd "$(dirname "$0")/.."
steps="${1:-3000}"
liggghts_skin="${LIGGGHTS_SKIN:-0.00015}"
build="${FIRN_BUILD_DIR:-build}"
cache="$build/bench_cache/granular_10000.txt"
command -v liggghts > /dev/null || { echo "liggghts not found: apt-get install -y liggghts"; exit 2; }
[ -f "$cache" ] || { echo "no cached packing $cache: run $build/bin/firn-bench granular first"; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The cache holds x y z vx vy vz wx wy wz r as hex floats, one sphere per line.
python3 - "$cache" "$work/packing.data" <<'PY'
import sys
rows = [[float.fromhex(v) for v in line.split()] for line in open(sys.argv[1]) if line.strip()]
with open(sys.argv[2], "w") as f:
    f.write("firn granular benchmark packing\n\n%d atoms\n1 atom types\n\n" % len(rows))
    f.write("-0.0125 0.0125 xlo xhi\n-0.0125 0.0125 ylo yhi\n-0.001 0.03 zlo zhi\n\nAtoms\n\n")
    for k, r in enumerate(rows, 1):  # atom_style granular: id type diameter density x y z
        f.write("%d 1 %.17g 917 %.17g %.17g %.17g\n" % (k, 2 * r[9], r[0], r[1], r[2]))
    f.write("\nVelocities\n\n")
    for k, r in enumerate(rows, 1):  # id vx vy vz wx wy wz
        f.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % (k, *r[3:9]))
PY

cat > "$work/in.bench" <<EOF2
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
hard_particles yes
read_data packing.data
neighbor $liggghts_skin bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 9e9
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.2
fix m4 all property/global coefficientFriction peratomtypepair 1 0.3
fix m5 all property/global coefficientRollingFriction peratomtypepair 1 0.2
pair_style gran model hertz tangential history rolling_friction epsd2
pair_coeff * *
timestep 1e-7
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix floor all wall/gran model hertz tangential history rolling_friction epsd2 primitive type 1 zplane 0.0
fix xlo all wall/gran model hertz tangential history rolling_friction epsd2 primitive type 1 xplane -0.0125
fix xhi all wall/gran model hertz tangential history rolling_friction epsd2 primitive type 1 xplane 0.0125
fix ylo all wall/gran model hertz tangential history rolling_friction epsd2 primitive type 1 yplane -0.0125
fix yhi all wall/gran model hertz tangential history rolling_friction epsd2 primitive type 1 yplane 0.0125
fix integr all nve/sphere
thermo 1000
run 500
run $steps
EOF2

(cd "$work" && OMP_NUM_THREADS=1 liggghts -in in.bench > log.txt 2>&1) || { tail -20 "$work/log.txt"; exit 1; }
loop=$(grep "Loop time" "$work/log.txt" | tail -1 | awk '{print $4}')
pairs=$(grep -m1 "Neighbor list builds\|Total # of neighbors" "$work/log.txt" | tail -1 | awk '{print $NF}')
lig=$(python3 -c "print(10000 * $steps / $loop)")
echo "liggghts: $steps steps in $loop s: $lig particle-steps/s (skin $liggghts_skin m, neighbours listed: $pairs)"
firn=$("$build/bin/firn-bench" granular --threads 1 --steps "$steps" --relax 500 | awk -F= '/^bench granular/ {print $NF}')
echo "firn:     $firn particle-steps/s"
python3 -c "print('ratio firn / liggghts: %.2f' % ($firn / $lig))"
