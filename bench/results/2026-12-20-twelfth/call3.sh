#!/usr/bin/env bash
# Twelfth session, device call 3: the split resident step (FLAGS_sp: -DCULSM_RESIDENT_SPLIT=1,
# 8, 4 or 2 lanes per particle, each lane a share of the slots, the products summed in slot
# order by shuffles). The default build's GPU tests, then the sp build's; sp against resident at
# 12k and 47k, alternating, twice; the step's latency links with the arithmetic's chains (six
# independent springs, one particle's step). Not run: no device came after call 2. The split
# step and slot_factor are not on main until they pass on a GPU; commit 8c4c310 holds them:
#   git checkout 8c4c310 -- culsm_src/src/backend/cuda/cuda_backend.cu culsm_src/src/backend/kernel_data.hpp
# then run this. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 CADENCE=0
export FLAGS_sp="-DCULSM_RESIDENT_SPLIT=1"
export SIZES="12000:20000 47000:20000" VARIANTS="resident sp-resident resident sp-resident"
exec bash "$(dirname "$0")/../../gpu_check.sh"
