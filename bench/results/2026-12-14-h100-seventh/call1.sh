#!/usr/bin/env bash
# Seventh session, device call 1: GPU tests (incl. the exit-while-CUDA-comes-up fix), then the
# accuracy study's CUDA rows for the composite and bone scenes.
set -uo pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
T0=$EPOCHSECONDS; left() { echo $(( 585 - (EPOCHSECONDS - T0) )); }
{ nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader; git log -1 --format=%H 2>/dev/null || cat .gl/commit; } > "$OUT/machine.txt"
cmake -S . -B build-gpu -DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DGTEST_SOURCE_DIR=$PWD/.gtest >/tmp/b.log 2>&1 \
  && cmake --build build-gpu -j16 >>/tmp/b.log 2>&1 || { tail -30 /tmp/b.log; cp /tmp/b.log $OUT/; exit 1; }
echo "built at $((EPOCHSECONDS - T0)) s" | tee -a "$OUT/progress.txt"
timeout 120 build-gpu/tests/culsm/culsm_tests --gtest_filter='Gpu*:*Gpu*' > "$OUT/gtest.log" 2>&1; echo "gtest rc $?" >> "$OUT/progress.txt"
grep -E "^\[  (PASSED|FAILED|  SKIPPED) |^\[==" "$OUT/gtest.log"
echo "gtest done at $((EPOCHSECONDS - T0)) s" | tee -a "$OUT/progress.txt"
for i in 1 2 3; do
  CULSM_BIN=build-gpu/bin/culsm timeout 60 python3 -m pytest -q -p no:cacheprovider tests/culsm/test_cli.py -k refused_at_once_exits 2>&1 | tail -1
done | tee "$OUT/hangfix.txt"
CULSM_BIN=build-gpu/bin/culsm timeout 150 python3 -m pytest -q -p no:cacheprovider tests/culsm > "$OUT/pytest_culsm.txt" 2>&1; tail -3 "$OUT/pytest_culsm.txt"
echo "pytest done at $((EPOCHSECONDS - T0)) s" | tee -a "$OUT/progress.txt"
timeout $(left) python3 -u bench/accuracy_on_device.py run .gl/acc "$OUT" build-gpu/bin/culsm composite bone > "$OUT/acc_stdout.txt" 2>&1
echo "accuracy rc $? at $((EPOCHSECONDS - T0)) s" | tee -a "$OUT/progress.txt"
grep "^==" "$OUT/acc.log"; grep -c " ok " "$OUT/acc.log"; grep FAIL "$OUT/acc.log" | cut -c1-200 | head -5
