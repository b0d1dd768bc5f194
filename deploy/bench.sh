#!/usr/bin/env bash
# `make bench`: every benchmark, medians of repeated runs (docs/benchmarks.md). Run on purpose, on
# a quiet machine; the latency benchmark alone takes ~4 minutes (10,000 samples at 90 Hz).
set -euo pipefail
BIN=${1:-build}/bin
OUT=${CEAC_BENCH_DIR:-runs/bench}
mkdir -p "$OUT"
for b in bench_controller bench_analysis bench_sim bench_recording; do
  echo "== $b =="
  "$BIN/$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
    --benchmark_out="$OUT/$b.json" --benchmark_out_format=json
done
echo "== ceac bench latency =="
"$BIN/ceac" bench latency --samples "${CEAC_BENCH_SAMPLES:-10000}" --rates 90,1000 | tee "$OUT/latency.json"
echo "results in $OUT/"
