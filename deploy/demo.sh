#!/usr/bin/env bash
# `make demo`: the main job on simulated hardware. Grows with the platform; see docs/demo.md.
set -euo pipefail
BUILD=${1:-build}
BIN=$BUILD/bin
OUT=${CEAC_DEMO_DIR:-runs/demo}
mkdir -p "$OUT"
echo "== ceac demo: replaying the bundled trunk recording through CEAC and CCC =="
for law in ceac ccc; do
  "$BIN/ceac" replay --controller "$law" --input deploy/data/trunk_demo.csv \
    --output "$OUT/replay_$law.csv" --summary
done
echo "replay outputs in $OUT/ (t, phi, phi_ref, error, omega, theta per sample)"
