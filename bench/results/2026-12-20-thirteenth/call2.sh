#!/usr/bin/env bash
# Thirteenth session, device call 2: the resident step at 8, 4 or 1 threads per particle
# (resident_batch's G, chosen by fit_lanes, --lanes caps it) on main. The default build's GPU
# tests (resident at every lane count against the fused graph through fracture, for batches of
# 1-6 steps, in 3D against the CPU), then resident (auto lanes) against --lanes 4, --lanes 1 and
# the previous head's resident (.gl/base = git archive 97c8e4d) at 3k, 12k, 24k and 47k,
# alternating, and the paper's cadence on its 12k example. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 LATENCY=0 BASE=.gl/base
export SIZES="12000:20000 24000:20000 47000:20000 3000:20000"
export VARIANTS="resident resident@4 resident@1 base-resident resident resident@4 resident@1 base-resident"
export CADENCE_N=12000 CADENCE_STEPS="resident resident@1 base-resident" CADENCE_SPLIT="nooutput setup" REPEATS=2
exec bash "$(dirname "$0")/../../gpu_check.sh"
