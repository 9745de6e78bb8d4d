#!/usr/bin/env bash
# The device call the eighth session planned (no machine started for it in the eighth, ninth or
# tenth session: 57 requests), as settings of bench/gpu_check.sh, in three lengths, most important
# work first:
#   LEVEL=full (about 6 min on an H100): the whole test suite and the corpus on this tree's default
#     build (grid.sync resident steps, the one-launch Backend::inspect), the GPU tests of the builds
#     with -DCULSM_RESIDENT_P2P=1 (point-to-point resident steps) and -DCULSM_FUSED_MIN_BLOCKS=4;
#     the steady rates at 12k, 47k and 4M of those builds and of the 45515bb baseline; the paper
#     cadence twice for each ordering and the baseline, with its split; the CUDA start-up costs.
#   LEVEL=short (about 3 min): the GPU tests of the default and P2P builds, the resident rates at
#     12k and 47k, the cadence, its set-up and no-output runs, the start-up costs.
#   LEVEL=minimal (under 2 min): the default build's GPU tests, the cadence, the start-up costs.
# Set-up here: cp -r /usr/src/googletest .gtest; mkdir -p .gl/base && git archive 45515bb | tar -x -C .gl/base;
#              echo "tree: <commit>" > .gl/commit; then run with carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} ENSEMBLE=0 PROFILE=0 MIXED_ERROR=""
case ${LEVEL:-full} in
  full) export BASE=.gl/base FLAGS_p2p=-DCULSM_RESIDENT_P2P=1 FLAGS_mb4=-DCULSM_FUSED_MIN_BLOCKS=4 REPEATS=2 \
          SIZES="12000:20000 47000:20000 4000000:1000" VARIANTS="base-resident resident p2p-resident base fused mb4" \
          CADENCE_STEPS="base-resident resident p2p-resident" ;;
  short) export TESTS=gpu FLAGS_p2p=-DCULSM_RESIDENT_P2P=1 REPEATS=2 SIZES="12000:20000 47000:20000" \
          VARIANTS="resident p2p-resident" CADENCE_STEPS="resident p2p-resident" CADENCE_SPLIT="nooutput setup setup:cpu" ;;
  minimal) export TESTS=gpu SIZES="" CADENCE_STEPS=resident CADENCE_SPLIT="setup setup:cpu" ;;
  *) echo "device-call.sh: LEVEL must be full, short or minimal, not '${LEVEL:-}'" >&2; exit 2 ;;
esac
exec bash "$(dirname "$0")/../../gpu_check.sh"
