#!/usr/bin/env bash
# Quick start, command 2: install, build, and run the whole test suite (ctest). Vulkan tests run on
# lavapipe (or any device PELT_DEVICE names) with the validation layer; any message fails them.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(bash scripts/build.sh | tail -n 1)
ctest --test-dir "$build" --output-on-failure -j "$(nproc)" "$@"
