#!/usr/bin/env bash
# Code to code: Firn (scenes/elementary.lua) against LIGGGHTS 3.8 (Debian package liggghts) on the
# same elementary contacts: a two-sphere collision with spin, an oblique impact with backspin on a
# plane and on a meshed plate, and a sphere rolling to rest, each with every rolling model (none,
# cdt, epsd, epsd2). Prints one table (Markdown) of the first sphere's final velocity and angular
# velocity (and position) in both codes and their difference, relative to the largest value of that
# vector in the pair of runs. docs/validation.md, "Code to code", has a run of it.
#   scripts/code_to_code.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-${FIRN_BUILD_DIR:-build}}"
command -v liggghts > /dev/null || { echo "liggghts not found: apt-get install -y liggghts"; exit 2; }
[ -x "$build/bin/firn" ] || { echo "no $build/bin/firn: build first (scripts/setup.sh)"; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scene=scenes/elementary.lua

# LIGGGHTS: the same spheres as a data file (id type diameter density x y z; id vx vy vz wx wy wz).
write_data() {  # write_data FILE LINE... (each "x y z vx vy vz wx wy wz")
  local file=$1; shift
  local n=$#
  {
    printf 'elementary\n\n%d atoms\n1 atom types\n\n-0.03 0.03 xlo xhi\n-0.03 0.03 ylo yhi\n-0.01 0.03 zlo zhi\n\nAtoms\n\n' "$n"
    local k=1 line
    for line in "$@"; do read -r x y z vx vy vz wx wy wz <<< "$line"; echo "$k 1 0.001 917 $x $y $z"; k=$((k + 1)); done
    printf '\nVelocities\n\n'
    k=1
    for line in "$@"; do read -r x y z vx vy vz wx wy wz <<< "$line"; echo "$k $vx $vy $vz $wx $wy $wz"; k=$((k + 1)); done
  } > "$file"
}

liggghts_case() {  # liggghts_case CASE MODEL PLATE -> prints "vx vy vz wx wy wz x"
  local case=$1 model=$2 plate=$3 dir="$work/$1_$2_$3"
  mkdir -p "$dir"
  local young dt steps gravity
  case $case in
    collision) young=9e7; dt=1e-7; steps=20000; gravity=0
               write_data "$dir/in.data" "-0.0006 0 0 0.5 0 0 0 0 50" "0.0006 0 0 -0.5 0 0 0 0 0" ;;
    oblique)   young=9e7; dt=1e-7; steps=20000; gravity=0
               write_data "$dir/in.data" "0 0 0.0006 0.5 0 -0.5 0 -100 0" ;;
    rolling)   young=9e6; dt=1e-6; steps=50000; gravity=9.81
               write_data "$dir/in.data" "0 0 0.0005 0.1 0 0 0 200 0" ;;
  esac
  local rolling="" wall=""
  [ "$model" != none ] && rolling="rolling_friction $model"
  if [ "$case" != collision ]; then
    if [ "$plate" = true ]; then
      wall="fix plate all mesh/surface file $PWD/resources/meshes/compression_plate.stl type 1 scale 0.001 move 0 0 -0.002
fix walls all wall/gran model hertz tangential history $rolling mesh n_meshes 1 meshes plate"
    else
      wall="fix walls all wall/gran model hertz tangential history $rolling primitive type 1 zplane 0.0"
    fi
  fi
  cat > "$dir/in.case" <<EOF
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
read_data in.data
neighbor 0.0002 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype $young
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4 all property/global coefficientFriction peratomtypepair 1 0.3
fix m5 all property/global coefficientRollingFriction peratomtypepair 1 0.2
fix m6 all property/global coefficientRollingViscousDamping peratomtypepair 1 0.0
pair_style gran model hertz tangential history $rolling
pair_coeff * *
timestep $dt
fix gravi all gravity $gravity vector 0.0 0.0 -1.0
$wall
fix integr all nve/sphere
dump d all custom $steps dump.case id x y z vx vy vz omegax omegay omegaz
dump_modify d format "%d %.12g %.12g %.12g %.12g %.12g %.12g %.12g %.12g %.12g"
run $steps
EOF
  (cd "$dir" && OMP_NUM_THREADS=1 liggghts -in in.case > log.txt 2>&1) || { tail -5 "$dir/log.txt" >&2; echo "nan nan nan nan nan nan nan"; return; }
  awk '$1 == 1 && NF == 10 {last = $5 " " $6 " " $7 " " $8 " " $9 " " $10 " " $2} END {print last}' "$dir/dump.case"
}

firn_case() {  # firn_case CASE MODEL PLATE -> prints "vx vy vz wx wy wz x"
  local out="$work/firn_$1_$2_$3"
  "$build/bin/firn" run "$scene" --set case="$1" --set rolling_model="$2" --set plate="$3" --threads 1 \
    --out "$out" --overwrite --quiet > "$out.log" 2>&1 || { tail -3 "$out.log" >&2; echo "nan nan nan nan nan nan nan"; return; }
  awk '/^result/ {v[$2] = $4} END {print v["vx"], v["vy"], v["vz"], v["wx"], v["wy"], v["wz"], (v["x"] == "" ? "nan" : v["x"])}' "$out.log"
}

# "firn" in Firn's rolling models: none, cdt, epsd, epsd2 (docs/model.md); LIGGGHTS's names as given.
echo "| case | rolling | floor | quantity | Firn | LIGGGHTS 3.8 | difference |"
echo "|---|---|---|---|---|---|---|"
for case in collision oblique rolling; do
  for model in none cdt epsd epsd2; do
    for plate in false true; do
      [ "$case" = collision ] && [ "$plate" = true ] && continue
      [ "$case" = rolling ] && [ "$model" = none ] && continue  # rolls on for ever
      read -r fvx fvy fvz fwx fwy fwz fx <<< "$(firn_case $case $model $plate)"
      read -r lvx lvy lvz lwx lwy lwz lx <<< "$(liggghts_case $case $model $plate)"
      floor=$([ "$case" = collision ] && echo "-" || ([ "$plate" = true ] && echo "mesh" || echo "plane"))
      python3 - "$case" "$model" "$floor" "$fvx $fvy $fvz" "$lvx $lvy $lvz" "$fwx $fwy $fwz" "$lwx $lwy $lwz" "$fx" "$lx" <<'PY'
import math, sys
case, model, floor = sys.argv[1:4]
def vec(s): return [float(v) for v in s.split()]
def row(name, f, l, unit):
    scale = max(max(abs(x) for x in f), max(abs(x) for x in l), 1e-300)
    diff = max(abs(a - b) for a, b in zip(f, l)) / scale
    fmt = lambda v: "(" + ", ".join("%.5g" % x for x in v) + ")"
    print("| %s | %s | %s | %s (%s) | %s | %s | %.2g %% |" % (case, model, floor, name, unit, fmt(f), fmt(l), 100 * diff))
row("velocity", vec(sys.argv[4]), vec(sys.argv[5]), "m/s")
row("angular velocity", vec(sys.argv[6]), vec(sys.argv[7]), "rad/s")
if case == "rolling":
    row("distance rolled", [float(sys.argv[8])], [float(sys.argv[9])], "m")
PY
    done
  done
done
