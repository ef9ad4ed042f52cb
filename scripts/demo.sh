#!/usr/bin/env bash
# Sets up Firn (packages, release build) and runs the default scene: 1000 ice
# spheres settling into a box, VTK output in out/default (open out/default/particles.pvd
# in ParaView). Extra arguments go to `firn run`, e.g. scripts/demo.sh --set time=0.005
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build="${FIRN_BUILD_DIR:-build}"
# --overwrite: the demo run again replaces its earlier run's files in out/default.
"$build/bin/firn" run scenes/default.lua --out out/default --overwrite "$@"
echo "demo: open out/default/particles.pvd in ParaView"
