#!/usr/bin/env bash
# Fourteenth session, device call 1: the resident step with UnbranchedMath (nvcc's own float64
# square-root and division fast paths without their branches, so a thread's springs overlap).
# The default build's GPU tests (GpuUnbranchedMath: bit for bit against the device's and the
# host's sqrt and / on 2^28 inputs a source; resident at 8/4/2/1 lanes against the fused graph
# and the CPU), then resident at each lane count against the previous head's (.gl/base = git
# archive of 2fc1a5e, BASE) at 12k, 24k and 47k, alternating, twice; the step's latency links
# (the unbranched lines are new); the paper cadence at 47k. At 70k one lane runs the IEEE kernel
# (the unbranched one holds 3 blocks per SM). Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 BASE=.gl/base
export SIZES="47000:20000 12000:20000 24000:20000 70000:10000"
export VARIANTS="resident resident@4 resident@2 resident@1 base-resident resident resident@4 resident@2 resident@1 base-resident"
export CADENCE_STEPS="resident base-resident" CADENCE_SPLIT="nooutput setup" REPEATS=1
exec bash "$(dirname "$0")/../../gpu_check.sh"
