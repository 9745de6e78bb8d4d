#!/usr/bin/env bash
# Fifteenth session, device call 3 (meant for an H100, the card issue 3 names): on the landed
# engine (.gl/commit), the GPU tests, then every goal of the issue in one run (the fourteenth's
# goals.sh: throughput at 12k-16M with mixed precision and the paper's scheme as the baseline,
# the paper's cadence at 47k, the 256-scene ensemble, mixed precision's error), and the latency
# links (grid.sync() against grid_barrier.cuh's barriers on this card). Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 LATENCY=1
export SIZES="12000:20000 47000:20000 1000000:2000 4000000:1000 16000000:500"
export VARIANTS="auto mixed paper auto mixed"
export CADENCE_STEPS="resident fused" CADENCE_SPLIT="nooutput setup" REPEATS=1
exec bash "$(dirname "$0")/../../gpu_check.sh"
