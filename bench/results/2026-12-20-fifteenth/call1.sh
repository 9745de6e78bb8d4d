#!/usr/bin/env bash
# Fifteenth session, device call 1 (short, as starts kept failing): e54e1fa's
# engine (2-8 lanes in 256-thread blocks) and the resident step's grid barrier from
# backend/cuda/grid_barrier.cuh (cb: -DCULSM_GRID_BARRIER=1 CountBarrier, fb: =2 FlagBarrier):
# the GPU tests of all three builds, the latency links (grid.sync() against both barriers alone),
# then the resident step of each against d682482's engine (.gl/base) at 12k-47k, alternating,
# twice. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 CADENCE=0 LATENCY=1 BASE=.gl/base
export FLAGS_cb=-DCULSM_GRID_BARRIER=1 FLAGS_fb=-DCULSM_GRID_BARRIER=2
export SIZES="47000:20000 24000:20000 12000:20000"
export VARIANTS="resident cb-resident fb-resident base-resident resident cb-resident fb-resident base-resident"
exec bash "$(dirname "$0")/../../gpu_check.sh"
