#!/usr/bin/env bash
# Installs the Debian 12 packages Firn needs (as root, with apt-get) when any is
# missing, then configures and builds a release build in build/ (or $FIRN_BUILD_DIR).
# Idempotent: with everything installed and built it only runs the incremental build.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(g++ cmake make pkg-config libeigen3-dev libassimp-dev liblua5.4-dev catch2 libcli11-dev nlohmann-json3-dev
          paraview python3-paraview paraview-dev xvfb xauth python3-matplotlib libopenmpi-dev openmpi-bin
          python3-meshio python3-pandas python3-lz4 ffmpeg chromium help2man)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get -o DPkg::Lock::Timeout=900 update
  # --no-install-recommends keeps it lean; python3-paraview and xauth are only
  # Recommends of paraview and xvfb, so they are named explicitly above.
  $sudo apt-get -o DPkg::Lock::Timeout=900 install -y --no-install-recommends "${missing[@]}"
fi

build="${FIRN_BUILD_DIR:-build}"
jobs="${FIRN_JOBS:-$(nproc)}"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release ${FIRN_CMAKE_ARGS:-} > "$build.configure.log" 2>&1 ||
  { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j "$jobs"
