#!/usr/bin/env bash
# Fourteenth session, device call 4: the resident step at 2-8 lanes in 256-thread blocks (calls 2
# and 3), one lane still in 128. The default build's GPU tests, then auto's resident against the
# previous engine (.gl/base = git archive of d682482, BASE) at 6k-70k, alternating, twice, and
# the paper cadence at 47k. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 LATENCY=0 BASE=.gl/base
export SIZES="47000:20000 24000:20000 12000:20000 6000:20000 70000:10000"
export VARIANTS="resident base-resident resident base-resident"
export CADENCE_STEPS="resident base-resident" CADENCE_SPLIT="nooutput" REPEATS=2
exec bash "$(dirname "$0")/../../gpu_check.sh"
