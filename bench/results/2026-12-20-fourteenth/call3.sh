#!/usr/bin/env bash
# Fourteenth session, device call 3 (timing only): 256-thread blocks at 8, 4 and 2 lanes against
# the default (128; auto's lanes) at 6k, 12k and 24k, alternating, twice: with call 2 (2 lanes
# in 256-thread blocks win at 36k-47k), what the lane rule should count. Engine of d682482.
# Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=0 PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 CADENCE=0 LATENCY=0
export FLAGS_b256="-DCULSM_PERSISTENT_BLOCK=256"
export SIZES="12000:20000 24000:20000 6000:20000"
export VARIANTS="resident b256-resident@8 b256-resident@4 b256-resident@2 resident b256-resident@8 b256-resident@4 b256-resident@2"
exec bash "$(dirname "$0")/../../gpu_check.sh"
