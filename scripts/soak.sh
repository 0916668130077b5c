#!/usr/bin/env bash
# Soak (docs/reliability.md "Soak"): long runs with the validation layer on, watching resident memory.
#
#   scripts/soak.sh [--build DIR] [--out DIR] [--viewer-frames N] [--render-frames N] [--size WxH]
#                   [--rebake-every N] [--bound-mib M] [--interval S] [--model FILE]
#
# For the test suite's animated character (written by pelt_write_character) and, with --model, one more
# animated glTF model, it runs
#   (a) pelt-viewer under xvfb-run for --viewer-frames frames (default 10000) with the model's first
#       animation playing (1/30 s per frame) and the fur re-baked every --rebake-every frames (default a
#       fifth of the run), and
#   (b) pelt render --frames N --timings of the first animation's pose at 0.5 s (default 1000 timed frames
#       after the first),
# both with --validate, at --size (default 320x240). Each process's VmRSS (/proc/PID/status) is sampled
# every --interval seconds (default 1). The warm-up is the first quarter of a run's samples; a run fails
# when it exits non-zero, prints a validation message, or its largest RSS after the warm-up exceeds the
# largest during it by more than --bound-mib MiB (default 4). Prints one table row per run (frames, wall
# time, RSS at warm-up, max RSS, growth) and exits 1 when any run failed. Without --build it installs and
# builds the release preset first (scripts/build.sh). Files: --out (default BUILD/soak).
set -euo pipefail

# Internal: `soak.sh --sample PREFIX INTERVAL -- CMD...` runs CMD with stdout and stderr in PREFIX.out and
# PREFIX.err, appends "SECONDS RSS_KIB" to PREFIX.rss every INTERVAL seconds while it runs, writes its wall
# time to PREFIX.wall and exits with its status. (Run inside xvfb-run for the viewer, so that the process
# sampled is the viewer itself, not the wrapper.)
if [ "${1:-}" = --sample ]; then
  prefix=$2
  interval=$3
  shift 4
  start=$EPOCHREALTIME
  elapsed() { awk -v a="$start" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.2f", b - a }'; }
  : >"$prefix.rss"
  "$@" >"$prefix.out" 2>"$prefix.err" &
  pid=$!
  while true; do
    # A finished (zombie) process has no VmRSS line.
    rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || true)
    [ -n "$rss" ] || break
    echo "$(elapsed) $rss" >>"$prefix.rss"
    sleep "$interval"
  done
  status=0
  wait "$pid" || status=$?
  elapsed >"$prefix.wall"
  exit "$status"
fi

cd "$(dirname "$0")/.."
script="$PWD/scripts/soak.sh"

usage() {
  sed -n '4,5p' "$script" | sed 's/^# *//' >&2
  exit 2
}

build=""
out=""
viewer_frames=10000
render_frames=1000
size=320x240
rebake_every=""
bound_mib=4
interval=1
model=""
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || usage
  case "$1" in
    --build) build=$2 ;;
    --out) out=$2 ;;
    --viewer-frames) viewer_frames=$2 ;;
    --render-frames) render_frames=$2 ;;
    --size) size=$2 ;;
    --rebake-every) rebake_every=$2 ;;
    --bound-mib) bound_mib=$2 ;;
    --interval) interval=$2 ;;
    --model) model=$2 ;;
    *) usage ;;
  esac
  shift 2
done
for n in "$viewer_frames" "$render_frames" ${rebake_every:+"$rebake_every"}; do
  case "$n" in '' | *[!0-9]*) usage ;; esac
done
[ -n "$rebake_every" ] || rebake_every=$((viewer_frames / 5))

if [ -z "$build" ]; then
  build=$(bash scripts/build.sh | tail -n 1)
fi
build=$(cd "$build" && pwd)
out=${out:-$build/soak}
pelt=$build/samples/cli/pelt
viewer=$build/samples/viewer/pelt-viewer
writer=$build/tests/pelt_write_character
for program in "$pelt" "$viewer" "$writer"; do
  [ -x "$program" ] || { echo "soak: $program is missing (build the release preset with its tests)" >&2; exit 1; }
done
command -v xvfb-run >/dev/null || { echo "soak: xvfb-run is missing (scripts/install-deps.sh)" >&2; exit 1; }

rm -rf "$out"
mkdir -p "$out"
models=("$("$writer" "$out/character.glb")")
[ -z "$model" ] || models+=("$model")
"$pelt" bake --validate -o "$out/fur.exr" >"$out/bake.out" 2>"$out/bake.err" || {
  cat "$out/bake.err" >&2
  echo "soak: the bake failed" >&2
  exit 1
}

# One table row for the run whose files start with $1: frames ($2), then the RSS figures from $1.rss.
report() {
  local prefix=$1 frames=$2 status=$3 name=$4
  local wall verdict
  wall=$(cat "$prefix.wall" 2>/dev/null || echo 0)
  verdict=ok
  [ "$status" -eq 0 ] || verdict="FAILED (exit status $status)"
  if grep -qiE 'validation|VUID' "$prefix.err"; then
    verdict="FAILED (validation message)"
  fi
  awk -v name="$name" -v frames="$frames" -v wall="$wall" -v bound="$bound_mib" -v verdict="$verdict" '
    { rss[NR] = $2 / 1024 }
    END {
      n = NR
      if (n < 8 && verdict == "ok") verdict = "FAILED (" n " RSS samples, fewer than 8)"
      w = int((n + 3) / 4)
      warm = 0; after = 0; top = 0
      for (i = 1; i <= n; ++i) {
        if (i <= w && rss[i] > warm) warm = rss[i]
        if (i > w && rss[i] > after) after = rss[i]
        if (rss[i] > top) top = rss[i]
      }
      growth = n > w ? after - warm : 0
      if (growth > bound && verdict == "ok") verdict = "FAILED (grew by more than " bound " MiB)"
      printf "| %-28s | %7d | %8.1f | %7.1f | %10.1f | %11.1f | %10.1f | %s |\n", name, frames, wall,
             frames > 0 ? 1000 * wall / frames : 0, warm, top, growth, verdict
    }' "$prefix.rss"
}

rows=()
failed=0
run_models() {
  local i=0 m name prefix status frames
  for m in "${models[@]}"; do
    i=$((i + 1))
    name=$(basename "$m")
    prefix="$out/viewer-$i"
    status=0
    echo "soak: pelt-viewer, $name, $viewer_frames frames at $size, re-bake every $rebake_every" >&2
    xvfb-run -a -s "-screen 0 1280x1024x24" bash "$script" --sample "$prefix" "$interval" -- \
      "$viewer" --validate --mesh "$m" --fur "$out/fur.exr" --size "$size" --frame-time 0.0333333 \
      --frames "$viewer_frames" --rebake-every "$rebake_every" || status=$?
    frames=$(sed -n 's/^pelt-viewer: \([0-9]*\) frames at.*/\1/p' "$prefix.out")
    rows+=("$(report "$prefix" "${frames:-0}" "$status" "viewer $name")")
    [[ "${rows[-1]}" == *"| ok |" ]] || { failed=1; tail -n 20 "$prefix.err" >&2; }

    prefix="$out/render-$i"
    status=0
    echo "soak: pelt render, $name, 1 + $render_frames frames at $size" >&2
    bash "$script" --sample "$prefix" "$interval" -- "$pelt" render --validate --mesh "$m" --animation 0 \
      --time 0.5 --fur "$out/fur.exr" --size "$size" --frames "$render_frames" --timings \
      -o "$out/render-$i.png" ||
      status=$?
    frames=$(sed -n 's/.*"frames":\([0-9]*\).*/\1/p' "$prefix.out")
    rows+=("$(report "$prefix" "$((${frames:-0} + 1))" "$status" "render $name")")
    [[ "${rows[-1]}" == *"| ok |" ]] || { failed=1; tail -n 20 "$prefix.err" >&2; }
  done
}
run_models

echo "| run                          |  frames |   wall s | ms/frame | RSS warm-up MiB | max RSS MiB | growth MiB | result |"
echo "|---|---|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
echo "soak: growth bound $bound_mib MiB after the warm-up (the first quarter of the samples); files in $out" >&2
exit "$failed"
