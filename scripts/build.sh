#!/usr/bin/env bash
# Installs what is missing, then configures and builds Pelt with a CMake preset (default: release;
# PELT_PRESET=ci adds -Werror). Prints the build directory on the last line.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
preset="${PELT_PRESET:-release}"
cmake --preset "$preset" >&2
cmake --build --preset "$preset" -j "$(nproc)" >&2
echo "build/$preset"
