#!/usr/bin/env bash
# Twelfth session, device call 4 (240 s of device time left, under what call 3 needs): the
# default build's GPU tests on this tree (slot_factor now shared by every kernel), then the
# step's latency links. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu SIZES="" CADENCE=0 ENSEMBLE=0 MIXED_ERROR="" PROFILE=0
exec bash "$(dirname "$0")/../../gpu_check.sh"
