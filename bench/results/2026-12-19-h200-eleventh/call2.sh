#!/usr/bin/env bash
# Eleventh session, device call 2 (after call 1 = ../2026-12-18-ninth/device-call.sh LEVEL=full):
# is -DCULSM_FUSED_MIN_BLOCKS=4's 1.17x at 4M (call 1, one run each) real, and does it hold at 1M
# and in mixed precision; is call 1's 5% between the baseline's fused step and this tree's noise;
# and what leaving the CUDA context to the process's exit saves. Every variant runs twice,
# alternating. First the GPU tests of the default build, whose resident kernel lost the
# point-to-point ordering's switch (its barriers as before: grid.sync() only).
# Carry [".gtest", ".gl"] (preparation: ../2026-12-18-ninth/device-call.sh's header).
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu ENSEMBLE=0 PROFILE=0 MIXED_ERROR="" BASE=.gl/base \
  FLAGS_mb4=-DCULSM_FUSED_MIN_BLOCKS=4 SIZES="47000:20000 1000000:2000 4000000:1000" \
  VARIANTS="fused mb4 base persistent mixed mb4-mixed fused mb4 base persistent mixed mb4-mixed" \
  CADENCE_STEPS=resident CADENCE_SPLIT=setup
exec bash "$(dirname "$0")/../../gpu_check.sh"
