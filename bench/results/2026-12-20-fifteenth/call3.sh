#!/usr/bin/env bash
# Fifteenth session, device call 3, cut to the device budget left (about 500 s): on the landed
# engine (.gl/commit; its GPU tests passed in call 1, culsm_src byte for byte), the goals of
# issue 3 in one run: throughput at 12k-4M (auto, mixed precision, the paper's scheme as the
# baseline), the paper's cadence at 47k, the latency links (grid.sync() against
# grid_barrier.cuh's barriers on this card), the 256-scene ensemble, mixed precision's error.
# Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=0 PROFILE=0 LATENCY=1
export SIZES="12000:20000 47000:20000 1000000:2000 4000000:1000"
export VARIANTS="auto mixed paper auto mixed"
export CADENCE_STEPS="resident fused" CADENCE_SPLIT="nooutput setup" REPEATS=1
exec bash "$(dirname "$0")/../../gpu_check.sh"
