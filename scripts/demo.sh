#!/usr/bin/env bash
# Quick start, command 1: install, build, bake the default fur (the paper's setup) on the Vulkan device
# into out/fur.exr (stage timings and a summary of the file), and render the paper's torus with it into
# out/torus.png under the built-in sky and sun; when ../shared/assets holds the HDR environment maps, also
# the torus under one of them into out/torus-env.png.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(bash scripts/build.sh | tail -n 1)
mkdir -p out
"$build/samples/cli/pelt" bake --timings -o out/fur.exr | tee out/fur-timings.json
"$build/samples/cli/pelt" info out/fur.exr | head -n 18
# The paper's scene: the torus with that fur, 16 shells, 1024x768, the built-in sky and sun.
"$build/samples/cli/pelt" render --fur out/fur.exr --timings -o out/torus.png | tee out/torus-timings.json
env_map=../shared/assets/envmaps/venice_sunset_1k.hdr
if [[ -f "$env_map" ]]; then
    "$build/samples/cli/pelt" render --fur out/fur.exr --env "$env_map" -o out/torus-env.png
    echo "demo: wrote out/fur.exr, out/torus.png and out/torus-env.png (under $(basename "$env_map"))"
else
    echo "demo: wrote out/fur.exr and out/torus.png"
fi
