#!/usr/bin/env bash
# The least a device call must do, for a call with under 5 min of budget: build the default tree
# with its tests, run the GPU tests (the one-launch Backend::inspect has not run on a GPU before),
# then the paper cadence once and the CUDA start-up costs. Same set-up as short-call.sh.
set -uo pipefail
export OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
T0=$EPOCHSECONDS
P="$OUT/progress.txt"; cat .gl/commit > "$P"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader >> "$P"
{ cmake -S . -B /tmp/v_main -DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DGTEST_SOURCE_DIR=$PWD/.gtest \
    && cmake --build /tmp/v_main -j16; } > /tmp/v_main.log 2>&1 || tail -20 /tmp/v_main.log >> "$P"
echo "built at $((EPOCHSECONDS - T0)) s" >> "$P"
timeout 100 /tmp/v_main/tests/culsm/culsm_tests --gtest_filter='*Gpu*:Ensemble*:Stability*:Mixed*' > "$OUT/gtest_main.log" 2>&1
echo "gtest main rc $? at $((EPOCHSECONDS - T0)) s" >> "$P"
grep -E "^\[  (PASSED|FAILED) |^\[==" "$OUT/gtest_main.log" >> "$P"
sc=/tmp/sc; mkdir -p $sc
python3 bench/throughput_lattice.py 47000 $sc/lat47000.data >/dev/null
{ cat $sc/lat47000.data.setup; printf "thermo 100 %s/thermo.csv\ndump %s/d.%%d 1000 id type x y vx vy\nrun 0.1 100000\n" $sc $sc; } > $sc/in.cadence
{ cat $sc/lat47000.data.setup; printf "run 0.1 0\n"; } > $sc/in.setup
for f in cadence setup cadence setup; do
  start=$EPOCHREALTIME; timeout 20 /tmp/v_main/bin/culsm --backend cuda --quiet $sc/in.$f; rc=$?
  echo "main auto $f: $(awk "BEGIN{print $EPOCHREALTIME - $start}") s rc $rc" >> "$P"
done
timeout 20 /tmp/v_main/bin/culsm_cuda_startup >> "$P" 2>&1
echo "done at $((EPOCHSECONDS - T0)) s" >> "$P"
cat "$P"
