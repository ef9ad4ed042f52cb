#!/usr/bin/env bash
# Sets up Firn (packages, release build) and runs the whole test suite with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build="${FIRN_BUILD_DIR:-build}"
cd "$build"
ctest -j "${FIRN_JOBS:-$(nproc)}" --output-on-failure --timeout 600
