#!/usr/bin/env bash
# Thirteenth session, device call 1: the split resident step (FLAGS_sp: -DCULSM_RESIDENT_SPLIT=1,
# 8, 4 or 2 lanes per particle, each lane a share of the slots, the products summed in slot order
# by shuffles), slot_factor (sum_slot_forces' per-slot body, which moves every fused kernel's
# register allocation) and mixed precision's float32 factor (FLAGS_mf:
# -DCULSM_MIXED_FLOAT_FACTOR=1, the square root and division in float32 on the GPU only, so that
# build's CPU-bits mixed test is expected to fail; its error tests say the error). The default
# build's GPU tests (with the cluster launch's shared header), then sp's and mf's; sp against
# resident and the previous head's resident (.gl/base = git archive 97c8e4d) at 12k and 47k; the
# fused step and mixed (this tree, mf, base) at 1M and 4M, alternating; the step's latency links.
# Carry [".gtest", ".gl"]. Ran on tree efb720e; on later trees both flags do nothing (the split
# step became the resident step's lanes, the float32 factor was dropped), so sp and mf build main.
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 CADENCE=0 BASE=.gl/base
export FLAGS_sp="-DCULSM_RESIDENT_SPLIT=1" FLAGS_mf="-DCULSM_MIXED_FLOAT_FACTOR=1"
export SIZES="12000:20000 47000:20000 4000000:1000 1000000:2000"
export VARIANTS="resident sp-resident base-resident fused base mixed mf-mixed base-mixed
  resident sp-resident base-resident fused base mixed mf-mixed base-mixed"
exec bash "$(dirname "$0")/../../gpu_check.sh"
