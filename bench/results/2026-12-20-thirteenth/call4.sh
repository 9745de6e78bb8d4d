#!/usr/bin/env bash
# Thirteenth session, device call 4 (timing only): would 2 lanes per particle pay at 36k-47k with
# 256-thread blocks (half the blocks at the grid barrier)? The b256 build
# (-DCULSM_PERSISTENT_BLOCK=256) at --lanes 2 and 1 against this build's, alternating. Carry
# [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=0 PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 LATENCY=0 CADENCE=0
export FLAGS_b256="-DCULSM_PERSISTENT_BLOCK=256"
export SIZES="47000:20000 36000:20000"
export VARIANTS="resident@2 resident@1 b256-resident@2 b256-resident@1 resident@2 resident@1 b256-resident@2 b256-resident@1"
exec bash "$(dirname "$0")/../../gpu_check.sh"
