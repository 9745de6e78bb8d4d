#!/usr/bin/env bash
# Twelfth session, device call 3: the cluster step with its own block's neighbours read by plain
# shared loads (FLAGS_ll: -DCULSM_CLUSTER_LOCAL_LOADS=1; its GPU tests after the default
# build's) against the default cluster step and resident at 3k-12k, alternating; and the step's
# latency links with the arithmetic's chains (six independent springs, one particle's step).
# Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 CADENCE=0
export FLAGS_ll="-DCULSM_CLUSTER_LOCAL_LOADS=1"
export SIZES="3000:20000 12000:20000 6000:20000"
export VARIANTS="cluster ll-cluster resident cluster ll-cluster resident"
exec bash "$(dirname "$0")/../../gpu_check.sh"
