#!/usr/bin/env bash
# Sixteenth session, device call 3: the spread resident grid (one block per SM, the threads split
# evenly, from a build bounded at 768 threads) against e0acb16's blocks of 256 (.gl/base): this
# build's GPU tests, the steady step at 3k-47k alternating twice (auto's choice in both, its
# launch shown), and the 47k cadence twice. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 LATENCY=0 ENSEMBLE=0 MIXED_ERROR="" BASE=.gl/base
export SIZES="3000:20000 6000:20000 12000:20000 24000:20000 47000:20000"
export VARIANTS="auto base-auto auto base-auto"
export CADENCE_STEPS="auto base-auto" CADENCE_SPLIT="" REPEATS=2
exec bash "$(dirname "$0")/../../gpu_check.sh"
