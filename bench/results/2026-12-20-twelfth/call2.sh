#!/usr/bin/env bash
# Twelfth session, device call 2: where a small scene's ~3 us step goes. The step's links alone
# (bench/gpu/step_latency.cu: cluster and grid barriers, the cluster exchange, dependent load
# chains, one spring's arithmetic chain), and the resident step on the shared batch body
# (resident_batch) against the previous head's (.gl/base = git archive 03e8197) at 12k and 47k,
# alternating. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=0 PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 CADENCE=0 BASE=.gl/base
export SIZES="12000:20000 47000:20000" VARIANTS="resident base-resident resident base-resident"
exec bash "$(dirname "$0")/../../gpu_check.sh"
