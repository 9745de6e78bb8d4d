#!/usr/bin/env bash
# Sixteenth session, device call 2: the resident step at 2-8 lanes in blocks of 768 and 1024
# threads (-DCULSM_RESIDENT_BLOCK), at most one block per SM, against this tree's 256: the grid
# barrier costs by blocks (call 1, H100: grid.sync 1.11 us at 132 blocks of 256, 1.44 us at 375).
# Their GPU tests, the steady step at 6k-47k alternating twice, the 47k cadence twice, and the
# barrier alone on those grids. Carry [".gtest", ".gl"].
set -euo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=0 LATENCY=1 ENSEMBLE=0 MIXED_ERROR=""
export FLAGS_rb768="-DCULSM_RESIDENT_BLOCK=768" FLAGS_rb1024="-DCULSM_RESIDENT_BLOCK=1024"
export SIZES="6000:20000 12000:20000 24000:20000 47000:20000"
export VARIANTS="resident rb768-resident rb1024-resident resident rb768-resident rb1024-resident"
export CADENCE_STEPS="resident rb768-resident rb1024-resident" CADENCE_SPLIT="" REPEATS=2
exec bash "$(dirname "$0")/../../gpu_check.sh"
