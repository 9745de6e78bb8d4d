#!/usr/bin/env bash
# Sixteenth session, device call 6: the resident step with one __syncwarp() before each step's
# shuffles (-DCULSM_RESIDENT_SYNCWARP, build `sw`): the 47k kernel's SASS holds 56 WARPSYNC /
# ENDCOLLECTIVE pairs around its shuffles (call 4). Its GPU tests and this tree's, then the
# steady step at 12k-47k alternating twice. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 LATENCY=0 ENSEMBLE=0 MIXED_ERROR="" CADENCE=0
export FLAGS_sw="-DCULSM_RESIDENT_SYNCWARP=1"
export SIZES="12000:20000 24000:20000 47000:20000"
export VARIANTS="resident sw-resident resident sw-resident"
exec bash "$(dirname "$0")/../../gpu_check.sh"
