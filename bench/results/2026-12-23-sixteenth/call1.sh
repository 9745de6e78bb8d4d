#!/usr/bin/env bash
# Sixteenth session, device call 1: on the tree in .gl/commit, the GPU tests and every goal of
# issue 3 (the fourteenth session's goals.sh), plus the step's latency links (the barrier header's
# new path) and the paper cadence at 47k against 04aec89's engine (.gl/base: before the dump
# formatting change), twice. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 LATENCY=1 BASE=.gl/base
export SIZES="12000:20000 47000:20000 1000000:2000 4000000:1000 16000000:500"
export VARIANTS="auto mixed paper auto mixed"
export CADENCE_STEPS="resident base-resident" CADENCE_SPLIT="nooutput setup" REPEATS=2
exec bash "$(dirname "$0")/../../gpu_check.sh"
