#!/usr/bin/env bash
# Thirteenth session, device call 3: `auto` lanes of the resident step as the most whose grid is
# at most 3 blocks of 128 per SM (call 2: 4 lanes beat 8 at 12k, and 1 beat 4 at 24k), with 2
# lanes back among the choices. The default build's GPU tests (resident at 8, 4, 2 and 1 lanes
# against the fused graph and the CPU), then auto against each --lanes at 6k, 12k and 24k,
# alternating, and the paper's cadence on its 12k example. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 LATENCY=0
export SIZES="12000:20000 24000:20000 6000:20000"
export VARIANTS="resident resident@8 resident@4 resident@2 resident@1 resident resident@8 resident@4 resident@2 resident@1"
export CADENCE_N=12000 CADENCE_STEPS="resident" CADENCE_SPLIT="nooutput setup" REPEATS=1
exec bash "$(dirname "$0")/../../gpu_check.sh"
