#!/usr/bin/env bash
# Regenerates the golden images of tests/cli/golden_test.cpp from the current build (default
# build/release; pass another build directory as the argument): the default scene into
# tests/golden/torus_default.png and, when ../shared/assets has Fox.glb, the fox with the default fur at
# 512x384 into tests/golden/fox.png. Look at the new images before committing them.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build/release}"
pelt="$build/samples/cli/pelt"
if [[ ! -x "$pelt" ]]; then
    echo "update-goldens: $pelt not found; build first (e.g. ninja -C $build)" >&2
    exit 1
fi
mkdir -p tests/golden
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$pelt" render -o "$work/torus_default.png"
mv "$work/torus_default.png" tests/golden/torus_default.png
echo "update-goldens: wrote tests/golden/torus_default.png (the default scene, from $pelt)"

fox=../shared/assets/models/Fox.glb
if [[ -f "$fox" ]]; then
    "$pelt" bake -o "$work/fur.exr"
    "$pelt" render --mesh "$fox" --fur "$work/fur.exr" --size 512x384 -o "$work/fox.png"
    mv "$work/fox.png" tests/golden/fox.png
    echo "update-goldens: wrote tests/golden/fox.png (Fox.glb, default fur, 512x384, from $pelt)"
else
    echo "update-goldens: $fox is absent; tests/golden/fox.png left as it is"
fi
