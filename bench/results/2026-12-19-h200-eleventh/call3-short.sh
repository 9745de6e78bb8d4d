#!/usr/bin/env bash
# Eleventh session, device call 3 as it could run: call3.sh cut to the 265 s of device time left.
# This tree's default build only (no baseline build: call 2 measured the previous auto's
# persistent batch at 47k and 1M on the same card): its GPU tests, auto's rates in mixed and
# float64 at 47k and 1M, and the 256-scene ensemble.
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" CADENCE=0 \
  SIZES="47000:20000 1000000:2000" VARIANTS="mixed auto"
mkdir -p "$OUT"
cat .gl/commit >"$OUT/commit.txt"
start=$EPOCHSECONDS
bash "$(dirname "$0")/../../gpu_check.sh" 2>&1 | tee "$OUT/summary.txt"
echo "gpu_check.sh took $((EPOCHSECONDS - start)) s" | tee -a "$OUT/summary.txt"
