#!/usr/bin/env bash
# Fourteenth session, device call 2 (timing only): the resident step in 256-thread blocks
# (FLAGS_b256: -DCULSM_PERSISTENT_BLOCK=256, half the blocks at the grid barrier) against 128 at
# 2 and 1 lanes, 36k and 47k particles, alternating, twice. On the engine of d682482 (call 1's
# unbranched arithmetic reverted). Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=0 PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 CADENCE=0 LATENCY=0
export FLAGS_b256="-DCULSM_PERSISTENT_BLOCK=256"
export SIZES="47000:20000 36000:20000"
export VARIANTS="resident@2 resident@1 b256-resident@2 b256-resident@1 resident@2 resident@1 b256-resident@2 b256-resident@1"
exec bash "$(dirname "$0")/../../gpu_check.sh"
