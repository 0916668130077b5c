#!/usr/bin/env bash
# Soak (docs/reliability.md "Soak"): long runs that watch resident memory and the validation layer.
#
#   scripts/soak.sh [--build DIR] [--out DIR] [--viewer-frames N] [--render-frames N] [--size WxH]
#                   [--rebake-every N] [--bound-mib M] [--layer-mib M] [--interval S] [--model FILE]
#
# For the test suite's animated character (written by pelt_write_character) and, with --model, one more
# animated glTF model, it runs
#   (a) pelt-viewer under xvfb-run for --viewer-frames frames (default 10000) with the model's first
#       animation playing (1/30 s per frame) and the fur re-baked every --rebake-every frames (default a
#       tenth of the run: nine re-bakes), once with --validate and once without;
#   (b) pelt render --validate --frames N --timings of the first animation's pose at 0.5 s (default 1000
#       timed frames after the first);
# at --size (default 320x240). Each process's VmRSS (/proc/PID/status) is sampled every --interval seconds
# (default 1). The first quarter of a run's samples is its warm-up; its growth is the lower quartile of the
# RSS over the last quarter minus that over the second: the level the process rests at between re-bakes,
# which a leak raises and a re-bake's transient peak does not (a re-bake holds the fur's arrays, the
# direct-light map among them, for a second or more, so a quarter's median can land on a peak). A run
# fails when it exits non-zero, prints a validation message, or grows by more than --bound-mib (default 4)
# plus, with --validate, --layer-mib (default 1) per re-bake: the validation layer keeps the name of every
# object Pelt destroyed. Prints a table (frames, wall time, RSS after the warm-up, at the end, the largest,
# the growth and its bound) and exits 1 when a run failed. Without --build it installs and builds the
# release preset first (scripts/build.sh). Files: --out (default BUILD/soak).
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
layer_mib=1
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
    --layer-mib) layer_mib=$2 ;;
    --interval) interval=$2 ;;
    --model) model=$2 ;;
    *) usage ;;
  esac
  shift 2
done
for n in "$viewer_frames" "$render_frames" ${rebake_every:+"$rebake_every"}; do
  case "$n" in '' | *[!0-9]*) usage ;; esac
done
[ -n "$rebake_every" ] || rebake_every=$((viewer_frames / 10))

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

# One table row for the run whose files start with PREFIX: its status, frames and growth bound, and the
# RSS figures of PREFIX.rss.
report() {
  local prefix=$1 name=$2 status=$3 frames=$4 bound=$5
  local wall verdict
  wall=$(cat "$prefix.wall" 2>/dev/null || echo 0)
  verdict=ok
  [ "$status" -eq 0 ] || verdict="FAILED (exit status $status)"
  if grep -qiE 'validation|VUID' "$prefix.err"; then
    verdict="FAILED (validation message)"
  fi
  awk -v name="$name" -v frames="$frames" -v wall="$wall" -v bound="$bound" -v verdict="$verdict" '
    function floor_level(from, to,    i, j, k, v, m) {
      m = 0
      for (i = from; i <= to; ++i) {
        v = rss[i]
        for (j = m; j > 0 && sorted[j] > v; --j) sorted[j + 1] = sorted[j]
        sorted[j + 1] = v
        ++m
      }
      return sorted[int((m + 3) / 4)]
    }
    { rss[NR] = $2 / 1024; if (rss[NR] > top) top = rss[NR] }
    END {
      n = NR
      if (n < 8) {
        if (verdict == "ok") verdict = "FAILED (" n " RSS samples, fewer than 8)"
        warm = end = growth = 0
      } else {
        q = int(n / 4)
        warm = floor_level(q + 1, 2 * q)
        end = floor_level(n - q + 1, n)
        growth = end - warm
      }
      if (growth > bound && verdict == "ok") verdict = "FAILED (grew by more than " bound " MiB)"
      ms = frames > 0 ? 1000 * wall / frames : 0
      printf("| %-30s | %6d | %6.1f | %8.1f | %11.1f | %7.1f | %7.1f | %6.1f | %5.1f | %s |\n", name, frames,
             wall, ms, warm, end, top, growth, bound, verdict)
    }' "$prefix.rss"
}

rows=()
failed=0
add_row() {
  rows+=("$1")
  if [[ "$1" != *"| ok |" ]]; then
    failed=1
    tail -n 20 "$2.err" >&2
  fi
}

# pelt-viewer on model $1 (run number $2), with the validation layer when $3 is --validate.
soak_viewer() {
  local m=$1 prefix="$out/viewer-$2${3:+-validate}" validate=$3 status=0 frames rebakes bound
  echo "soak: pelt-viewer ${validate:-without validation}, $(basename "$m"), $viewer_frames frames at $size," \
    "re-bake every $rebake_every" >&2
  xvfb-run -a -s "-screen 0 1280x1024x24" bash "$script" --sample "$prefix" "$interval" -- \
    "$viewer" $validate --mesh "$m" --fur "$out/fur.exr" --size "$size" --frame-time 0.0333333 \
    --frames "$viewer_frames" --rebake-every "$rebake_every" || status=$?
  frames=$(sed -n 's/^pelt-viewer: \([0-9]*\) frames at.*/\1/p' "$prefix.out")
  rebakes=$(sed -n 's/.*, \([0-9]*\) re-bakes*,.*/\1/p' "$prefix.out")
  bound=$bound_mib
  [ -z "$validate" ] || bound=$(awk -v b="$bound_mib" -v l="$layer_mib" -v r="${rebakes:-0}" 'BEGIN { print b + l * r }')
  add_row "$(report "$prefix" "viewer ${validate:-(no validation)} $(basename "$m")" "$status" "${frames:-0}" \
    "$bound")" "$prefix"
}

# pelt render --validate on model $1 (run number $2).
soak_render() {
  local m=$1 prefix="$out/render-$2" status=0 frames
  echo "soak: pelt render --validate, $(basename "$m"), 1 + $render_frames frames at $size" >&2
  bash "$script" --sample "$prefix" "$interval" -- "$pelt" render --validate --mesh "$m" --animation 0 \
    --time 0.5 --fur "$out/fur.exr" --size "$size" --frames "$render_frames" --timings \
    -o "$out/render-$2.png" || status=$?
  frames=$(sed -n 's/.*"frames":\([0-9]*\).*/\1/p' "$prefix.out")
  add_row "$(report "$prefix" "render --validate $(basename "$m")" "$status" "$((${frames:-0} + 1))" \
    "$bound_mib")" "$prefix"
}

i=0
for m in "${models[@]}"; do
  i=$((i + 1))
  soak_viewer "$m" "$i" --validate
  soak_viewer "$m" "$i" ""
  soak_render "$m" "$i"
done

echo "| run | frames | wall s | ms/frame | RSS warm MiB | end MiB | max MiB | growth | bound | result |"
echo "|---|---|---|---|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
echo "soak: RSS warm = lower quartile of the second quarter of the samples, end = of the last; files in $out" >&2
exit "$failed"
