#!/usr/bin/env bash
# Fifteenth session, device call 2 (on the warm machine right after call 1, same tree): the paper
# cadence at 47k, e54e1fa's resident step against d682482's (.gl/base), with its no-output and
# set-up-only splits, twice; and the CUDA runtime's fixed costs. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=0 PROFILE=0 MIXED_ERROR="" ENSEMBLE=0 LATENCY=0 SIZES="" BASE=.gl/base
export CADENCE_STEPS="resident base-resident" CADENCE_SPLIT="nooutput setup" REPEATS=2
exec bash "$(dirname "$0")/../../gpu_check.sh"
