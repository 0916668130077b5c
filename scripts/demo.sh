#!/usr/bin/env bash
# Quick start, command 1: install, build, and bake the default fur (the paper's setup) on the Vulkan
# device into out/fur.exr, with stage timings and a summary of the file.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(bash scripts/build.sh | tail -n 1)
mkdir -p out
"$build/samples/cli/pelt" bake --timings -o out/fur.exr | tee out/fur-timings.json
"$build/samples/cli/pelt" info out/fur.exr | head -n 18
echo "demo: wrote out/fur.exr"
