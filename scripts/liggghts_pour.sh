#!/usr/bin/env bash
# The pour of `firn-bench pour` (walled box) in LIGGGHTS 3.8 (Debian package liggghts) and in Firn,
# one thread each, and their speed ratio (issue 25 asks at least 4). The same pour: 1 mm spheres
# (917 kg/m^3, E = 9 MPa, nu 0.3, friction 0.5, restitution 0.3, rolling friction 0.2 with the epsd
# spring in both), 20,000 spheres/s for 0.1 s (2,000 spheres) at 1 m/s down from a 20 x 20 x 6 mm
# box 40 mm above a 50 mm square plate (LIGGGHTS: a mesh of two triangles, insert/rate/region;
# Firn: a rectangle wall, sim:insert's solver insertion), a floor 30 mm below and four walls 30 mm
# out, dt 3e-6 s, 0.3 s (100,000 steps). Prints both times and the ratio.
#   scripts/liggghts_pour.sh [BUILD_DIR]     LIGGGHTS_SKIN=m sets LIGGGHTS's skin (default 0.00015 m)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${FIRN_BUILD_DIR:-build}}"
skin="${LIGGGHTS_SKIN:-0.00015}"
command -v liggghts > /dev/null || { echo "liggghts not found: apt-get install -y liggghts"; exit 2; }
[ -x "$build/bin/firn-bench" ] || { echo "no $build/bin/firn-bench: build first (scripts/setup.sh)"; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cat > "$work/plate.stl" <<'EOF'
solid plate
facet normal 0 0 1
outer loop
vertex -0.025 -0.025 0
vertex 0.025 -0.025 0
vertex 0.025 0.025 0
endloop
endfacet
facet normal 0 0 1
outer loop
vertex -0.025 -0.025 0
vertex 0.025 0.025 0
vertex -0.025 0.025 0
endloop
endfacet
endsolid plate
EOF
cat > "$work/in.pour" <<EOF
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region domain block -0.0301 0.0301 -0.0301 0.0301 -0.0301 0.05 units box
create_box 1 domain
neighbor $skin bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 9e6
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.3
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
fix m5 all property/global coefficientRollingFriction peratomtypepair 1 0.2
fix m6 all property/global coefficientRollingViscousDamping peratomtypepair 1 0.0
pair_style gran model hertz tangential history rolling_friction epsd
pair_coeff * *
timestep 3e-6
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix plate all mesh/surface file $work/plate.stl type 1
fix platewall all wall/gran model hertz tangential history rolling_friction epsd mesh n_meshes 1 meshes plate
fix floor all wall/gran model hertz tangential history rolling_friction epsd primitive type 1 zplane -0.03
fix xlo all wall/gran model hertz tangential history rolling_friction epsd primitive type 1 xplane -0.03
fix xhi all wall/gran model hertz tangential history rolling_friction epsd primitive type 1 xplane 0.03
fix ylo all wall/gran model hertz tangential history rolling_friction epsd primitive type 1 yplane -0.03
fix yhi all wall/gran model hertz tangential history rolling_friction epsd primitive type 1 yplane 0.03
fix pts all particletemplate/sphere 15485863 atom_type 1 density constant 917 radius constant 0.0005
fix pdd all particledistribution/discrete 15485917 1 pts 1.0
region feed block -0.01 0.01 -0.01 0.01 0.04 0.046 units box
fix ins all insert/rate/region seed 32452843 distributiontemplate pdd nparticles 2000 particlerate 20000 &
    insert_every 333 overlapcheck yes all_in yes vel constant 0 0 -1.0 region feed ntry_mc 10000
fix integr all nve/sphere
thermo 10000
run 100000
EOF
(cd "$work" && OMP_NUM_THREADS=1 liggghts -in in.pour > log.txt 2>&1) || { tail -5 "$work/log.txt"; exit 1; }
liggghts_s=$(awk '/^Loop time of/ {print $4}' "$work/log.txt" | tail -1)
liggghts_n=$(awk '/^Loop time of/ {print $12}' "$work/log.txt" | tail -1)
firn_line=$(OMP_WAIT_POLICY=passive "$build/bin/firn-bench" pour --repeat 1 | grep "walled box:")
firn_s=$(echo "$firn_line" | sed -E 's/.*particle-steps\/s, ([0-9.e+-]+) s .*/\1/')
echo "liggghts: $liggghts_s s for 100000 steps ($liggghts_n atoms at the end)"
echo "firn:     $firn_line"
awk -v l="$liggghts_s" -v f="$firn_s" 'BEGIN {printf "pour: liggghts %.4g s, firn %.4g s, firn %.2f times as fast\n", l, f, l / f}'
