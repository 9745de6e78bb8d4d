#!/usr/bin/env bash
# Twelfth session, device call 1: the cluster step (--step cluster, one thread-block cluster with
# the positions in distributed shared memory). The GPU tests of the default build first (they run
# the cluster step against the fused graph, the batch lengths, 3D against the CPU, the fallback
# past one cluster), then the step at 3k-12k particles against resident and the fused graph,
# alternating, and the paper's cadence on the paper's 12k example. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 MIXED_ERROR="" ENSEMBLE=0
export SIZES="12000:20000 3000:20000 6000:20000" VARIANTS="cluster resident fused cluster resident"
export CADENCE_N=12000 CADENCE_STEPS="cluster resident" CADENCE_SPLIT="nooutput setup" REPEATS=2
exec bash "$(dirname "$0")/../../gpu_check.sh"
