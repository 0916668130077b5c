#!/usr/bin/env bash
# The suite under AddressSanitizer and UndefinedBehaviorSanitizer (docs/reliability.md "Sanitizers"):
# installs what is missing, configures and builds the asan preset (build/asan: g++, every Pelt target
# instrumented, any report fatal) and runs its test preset: the unit, cli and gpu labels, with the Vulkan
# driver's leak suppressions (tests/sanitizers/lsan.supp). Arguments go to ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset asan >&2
cmake --build --preset asan -j "$(nproc)" >&2
ctest --preset asan -j "$(nproc)" "$@"
