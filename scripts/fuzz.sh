#!/usr/bin/env bash
# Fuzzes Pelt's loaders with libFuzzer under AddressSanitizer and UndefinedBehaviorSanitizer
# (docs/reliability.md "Fuzzing"):
#
#   scripts/fuzz.sh TARGET SECONDS     TARGET: config, bake_file, density_volume, env_map, gltf, or all
#
# Installs clang and its sanitizer runtimes when missing (and what scripts/install-deps.sh installs),
# configures and builds the fuzz preset (build/fuzz), writes the seed corpora (pelt_fuzz_seeds), then runs
# each target for SECONDS. New inputs accumulate in build/fuzz/corpus/TARGET, the log in
# build/fuzz/logs/TARGET.log. A crash, leak, timeout, out-of-memory or sanitizer report stops the target;
# its input, saved in build/fuzz/artifacts/TARGET, is copied into tests/fuzz/regressions/TARGET/ (which the
# test suite replays) and the script exits 1. Prints the executions and executions per second per target.
set -euo pipefail
cd "$(dirname "$0")/.."

all_targets=(config bake_file density_volume env_map gltf)
usage() {
  echo "usage: scripts/fuzz.sh TARGET SECONDS (TARGET: ${all_targets[*]} or all)" >&2
  exit 2
}
[ $# -eq 2 ] || usage
case "$2" in '' | *[!0-9]*) usage ;; esac
seconds=$2
if [ "$1" = all ]; then
  targets=("${all_targets[@]}")
else
  [[ " ${all_targets[*]} " == *" $1 "* ]] || usage
  targets=("$1")
fi

# The largest input each target is given: above its largest seed, small enough to keep each run cheap.
max_len() {
  case "$1" in
    config) echo 4096 ;;
    bake_file) echo 40960 ;;
    density_volume) echo 8192 ;;
    env_map) echo 8192 ;;
    gltf) echo 16384 ;;
  esac
}

bash scripts/install-deps.sh clang libclang-rt-dev

build=build/fuzz
cmake --preset fuzz >&2
cmake --build --preset fuzz -j "$(nproc)" >&2
"$build/tests/fuzz/pelt_fuzz_seeds" "$build/seeds" >&2

failed=()
summary=()
for target in "${targets[@]}"; do
  corpus="$build/corpus/$target"
  artifacts="$build/artifacts/$target"
  regressions="tests/fuzz/regressions/$target"
  log="$build/logs/$target.log"
  mkdir -p "$corpus" "$build/logs"
  rm -rf "$artifacts"
  mkdir -p "$artifacts"
  inputs=("$corpus" "$build/seeds/$target")
  [ -d "$regressions" ] && inputs+=("$regressions")
  echo "fuzz: $target for $seconds s (log: $log)" >&2
  status=0
  LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}" \
    "$build/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -max_len="$(max_len "$target")" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$artifacts/" "${inputs[@]}" \
    </dev/null >"$log" 2>&1 || status=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
  found=()
  for artifact in "$artifacts"/crash-* "$artifacts"/leak-* "$artifacts"/timeout-* "$artifacts"/oom-*; do
    [ -f "$artifact" ] || continue
    mkdir -p "$regressions"
    cp "$artifact" "$regressions/"
    found+=("$regressions/$(basename "$artifact")")
  done
  if [ "$status" -ne 0 ] || [ ${#found[@]} -gt 0 ]; then
    tail -n 60 "$log" >&2
    echo "fuzz: $target FAILED (exit status $status); input(s): ${found[*]:-none saved}" >&2
    echo "fuzz: reproduce with $build/tests/fuzz/fuzz_$target ${found[0]:-INPUT}" >&2
    failed+=("$target")
    summary+=("$target: FAILED after ${runs:-?} executions")
  else
    summary+=("$target: ${runs:-?} executions in $seconds s (${rate:-?} exec/s), no failure")
  fi
done

printf 'fuzz: %s\n' "${summary[@]}"
[ ${#failed[@]} -eq 0 ]
