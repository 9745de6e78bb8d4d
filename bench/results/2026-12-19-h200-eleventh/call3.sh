#!/usr/bin/env bash
# Eleventh session, device call 3: the new defaults (the fused kernel held to 64 registers,
# CULSM_FUSED_MIN_BLOCKS 4; `auto` running the fused graph wherever the resident batch does not
# fit, where before it ran the strided persistent batch up to 2M particles, and every
# mixed-precision scene up to 2M). The GPU tests of the new default build first, then auto's
# rates in float64 and mixed, then the 256-scene ensemble.
#   LEVEL=full (planned, not run): against the previous head built in the same call (BASE, with
#     .gl/base = git archive 1b611ee), at 47k, 1M and 4M, twice, alternating.
#   LEVEL=short (what ran: 265 s of device time were left): this build alone at 47k and 1M; call 2
#     measured the previous auto's persistent batch there on the same card.
# Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" CADENCE=0
case ${LEVEL:-full} in
  full) export BASE=.gl/base SIZES="47000:20000 1000000:2000 4000000:1000" \
          VARIANTS="auto base-auto mixed base-mixed auto base-auto mixed base-mixed" ;;
  short) export SIZES="47000:20000 1000000:2000" VARIANTS="mixed auto" ;;
  *) echo "call3.sh: LEVEL must be full or short, not '${LEVEL:-}'" >&2; exit 2 ;;
esac
exec bash "$(dirname "$0")/../../gpu_check.sh"
