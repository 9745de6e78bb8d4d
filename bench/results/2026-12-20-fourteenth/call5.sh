#!/usr/bin/env bash
# Fourteenth session, device call 5: call4.sh cut to what the budget left allows: the default
# build's GPU tests (resident at 8/4/2/1 lanes, 2-8 in 256-thread blocks, against the fused graph
# and the CPU), then auto's resident against d682482's engine (.gl/base, BASE) at 12k-47k, once.
# Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 LATENCY=0 CADENCE=0 BASE=.gl/base
export SIZES="47000:20000 24000:20000 12000:20000"
export VARIANTS="resident base-resident"
exec bash "$(dirname "$0")/../../gpu_check.sh"
