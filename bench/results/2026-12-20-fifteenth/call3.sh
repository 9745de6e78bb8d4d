#!/usr/bin/env bash
# Fifteenth session, device call 3, cut to the device budget left (about 300 s): on the landed
# engine (.gl/commit; its GPU tests passed in call 1, culsm_src byte for byte; 12k-47k and the
# cadence timed in calls 1-2), the goals of issue 3 not re-timed since the eleventh and
# thirteenth sessions: 4M in float64 and mixed precision against the paper's scheme, and the
# 256-scene ensemble. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=0 PROFILE=0 LATENCY=0 CADENCE=0 MIXED_ERROR=""
export SIZES="4000000:1000" VARIANTS="auto mixed paper auto mixed"
exec bash "$(dirname "$0")/../../gpu_check.sh"
