#!/usr/bin/env bash
# Run time against error of the bake's settings (docs/tradeoffs/): installs what is missing, builds
# pelt-bench with the release preset (build/release), runs each sweep case into docs/tradeoffs/<case>.csv
# and <case>.md, and plots each CSV into docs/tradeoffs/<case>.png (scripts/plot_tradeoffs.py).
#
#   scripts/tradeoffs.sh [CASE]...      # default: every case in the list below
#
# PELT_BENCH=path/to/pelt-bench uses that binary instead of building one; PELT_BENCH_ROUNDS=N passes
# --rounds N (pelt-bench's default: 7); PELT_TRADEOFFS_PLOT_ONLY=1 only redraws the PNGs from the CSVs
# already in docs/tradeoffs (no build, no run). A new sweep is one more entry in `cases` and in `plots`.
set -euo pipefail
cd "$(dirname "$0")/.."

# case name -> "title|x label|y label" for its plot
declare -A plots=(
    [transfer-error]="SH transfer: GPU time vs error (default fur, lavapipe)|transfer GPU time, ms (timestamps, median)|relative RMS error of the SH vs Fibonacci N=16384"
    [zh-error]="ZH fit: GPU time vs error (default SH, lavapipe)|ZH fit GPU time, ms (timestamps, median)|relative RMS error of the fitted lobes' SH"
    [render-bands]="SH bands: frame time vs error against the reference (default plane, lavapipe)|skin + shells GPU time, ms (timestamps, median)|RMS error vs reference, 8-bit sRGB (1/255)"
    [render-shells]="Shells: frame time vs error against the reference (default plane, lavapipe)|skin + shells GPU time, ms (timestamps, median)|RMS error vs reference, 8-bit sRGB (1/255)"
    [render-storage]="Texture storage: bytes vs error against float32 storage (default plane)|fur texture bytes|RMS difference from the float32, unit-vector image, 8-bit sRGB (1/255)"
    [render-evaluation]="Per-fragment evaluation: frame time vs error against the reference (default plane, lavapipe)|skin + shells GPU time, ms (timestamps, median)|RMS error vs reference, 8-bit sRGB (1/255)"
)
# The render sweeps share one reference render (tens of minutes on two cores), kept between runs here.
reference_cache=build/reference-cache
cases=(transfer-error zh-error render-bands render-shells render-storage render-evaluation)
if [[ $# -gt 0 ]]; then
    cases=("$@")
fi
for c in "${cases[@]}"; do
    if [[ -z "${plots[$c]+set}" ]]; then
        echo "tradeoffs: unknown case '$c' (known: ${!plots[*]})" >&2
        exit 2
    fi
done

plot_only="${PELT_TRADEOFFS_PLOT_ONLY:-0}"
bash scripts/install-deps.sh
bench="${PELT_BENCH:-}"
if [[ -z "$bench" && "$plot_only" != 1 ]]; then
    cmake --preset release >&2
    cmake --build --preset release --target pelt-bench -j "$(nproc)" >&2
    bench=build/release/samples/bench/pelt-bench
fi
rounds=()
if [[ -n "${PELT_BENCH_ROUNDS:-}" ]]; then
    rounds=(--rounds "$PELT_BENCH_ROUNDS")
fi
# Debian's python3 has python3-matplotlib; a python3 earlier on PATH (pyenv, a venv) may not.
python=python3
if [[ -x /usr/bin/python3 ]]; then
    python=/usr/bin/python3
fi

out=docs/tradeoffs
mkdir -p "$out"
for c in "${cases[@]}"; do
    IFS='|' read -r title x_label y_label <<<"${plots[$c]}"
    if [[ "$plot_only" != 1 ]]; then
        "$bench" --case "$c" "${rounds[@]}" --csv-dir "$out" --markdown "$out/$c.md" --reference-cache "$reference_cache"
    fi
    "$python" scripts/plot_tradeoffs.py "$out/$c.csv" "$out/$c.png" --title "$title" --x-label "$x_label" \
        --y-label "$y_label"
done
