#!/usr/bin/env bash
# Twelfth session, device call 3: two candidates for the 12k-47k step, each a FLAGS build whose
# GPU tests run after the default build's:
#   sp: -DCULSM_RESIDENT_SPLIT=1, the resident step with 8, 4 or 2 lanes per particle (each lane
#       a share of the slots, products summed in slot order by shuffles), against resident;
#   ll: -DCULSM_CLUSTER_LOCAL_LOADS=1, the cluster step reading its own block's neighbours by
#       plain shared loads, against the cluster step;
# at 12k and 47k, alternating, twice; and the step's latency links with the arithmetic's chains (six
# independent springs, one particle's step). Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 CADENCE=0
export FLAGS_sp="-DCULSM_RESIDENT_SPLIT=1" FLAGS_ll="-DCULSM_CLUSTER_LOCAL_LOADS=1"
export SIZES="12000:20000 47000:20000"
export VARIANTS="resident sp-resident cluster ll-cluster resident sp-resident cluster ll-cluster"
exec bash "$(dirname "$0")/../../gpu_check.sh"
