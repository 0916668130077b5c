#!/usr/bin/env bash
# Quick start, command 1: install, build, bake the default fur (the paper's setup) on the Vulkan device
# into out/fur.exr (stage timings and a summary of the file), and render the paper's torus with it into
# out/torus.png.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(bash scripts/build.sh | tail -n 1)
mkdir -p out
"$build/samples/cli/pelt" bake --timings -o out/fur.exr | tee out/fur-timings.json
"$build/samples/cli/pelt" info out/fur.exr | head -n 18
# The paper's scene: the torus with that fur, 16 shells, 1024x768, the built-in light.
"$build/samples/cli/pelt" render --fur out/fur.exr --timings -o out/torus.png | tee out/torus-timings.json
echo "demo: wrote out/fur.exr and out/torus.png"
