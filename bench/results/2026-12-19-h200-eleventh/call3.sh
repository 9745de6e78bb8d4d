#!/usr/bin/env bash
# Eleventh session, device call 3: the new defaults against the previous head (1b611ee, as `base`,
# built in the same call): the fused kernel held to 64 registers (CULSM_FUSED_MIN_BLOCKS 4) and
# `auto` running the fused graph wherever the resident batch does not fit (before: the strided
# persistent batch up to 2M particles, and for every mixed-precision scene up to 2M). The GPU
# tests of the new default build first; then auto's rates in float64 and mixed, twice,
# alternating; then the 256-scene ensemble. Carry [".gtest", ".gl"] with .gl/base = git archive 1b611ee.
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" CADENCE=0 BASE=.gl/base \
  SIZES="47000:20000 1000000:2000 4000000:1000" VARIANTS="auto base-auto mixed base-mixed auto base-auto mixed base-mixed"
mkdir -p "$OUT"
cat .gl/commit >"$OUT/commit.txt"
start=$EPOCHSECONDS
bash "$(dirname "$0")/../../gpu_check.sh" 2>&1 | tee "$OUT/summary.txt"
echo "gpu_check.sh took $((EPOCHSECONDS - start)) s" | tee -a "$OUT/summary.txt"
