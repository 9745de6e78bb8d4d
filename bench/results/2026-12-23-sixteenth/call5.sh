#!/usr/bin/env bash
# Sixteenth session, device call 5, on the committed tree (.gl/commit): the GPU tests again (call
# 4's one failure was the spread-grid test's own premise, fixed), and the 47k cadence twice with
# its no-output and set-up splits and the bare CUDA process. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 LATENCY=0 ENSEMBLE=0 MIXED_ERROR="" SIZES=""
export CADENCE_STEPS="auto" CADENCE_SPLIT="nooutput setup" REPEATS=2
exec bash "$(dirname "$0")/../../gpu_check.sh"
