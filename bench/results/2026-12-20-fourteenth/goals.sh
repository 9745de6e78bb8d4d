#!/usr/bin/env bash
# Fourteenth session, the goals call (meant for an H100, the card issue 3 names): on the tree in
# .gl/commit, the GPU tests, then every goal of the issue in one run: the throughput table at
# 12k-16M particles (auto's step, mixed precision, the paper's scheme as the baseline), the paper's
# cadence at 47k, the 256-scene ensemble, mixed precision's error. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 LATENCY=0
export SIZES="12000:20000 47000:20000 1000000:2000 4000000:1000 16000000:500"
export VARIANTS="auto mixed paper auto mixed"
export CADENCE_STEPS="resident fused" CADENCE_SPLIT="nooutput setup" REPEATS=1
exec bash "$(dirname "$0")/../../gpu_check.sh"
