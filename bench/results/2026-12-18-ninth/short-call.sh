#!/usr/bin/env bash
# The short form of ../2026-12-18-eighth/next-call.sh, for a call with little device time left
# (about 3 min on an H100): the GPU tests on the default build and with -DCULSM_RESIDENT_P2P=1,
# then resident steady rates at 12k/47k and the paper cadence for both, then the CUDA start-up
# costs. No baseline tree, no 4M run. Same set-up as next-call.sh (.gtest and .gl carried).
set -uo pipefail
export OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
T0=$EPOCHSECONDS
P="$OUT/progress.txt"; cat .gl/commit > "$P"
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv,noheader >> "$P"
build() {  # dir, extra cmake args...
  local dir=$1; shift
  { cmake -S . -B "$dir" -DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DGTEST_SOURCE_DIR=$PWD/.gtest "$@" \
      && cmake --build "$dir" -j8; } > "$dir.log" 2>&1 || tail -20 "$dir.log" >> "$P"
}
build /tmp/v_p2p -DCMAKE_CUDA_FLAGS=-DCULSM_RESIDENT_P2P=1 &
build /tmp/v_main &
wait
echo "built at $((EPOCHSECONDS - T0)) s" >> "$P"
for v in main p2p; do
  timeout 120 /tmp/v_$v/tests/culsm/culsm_tests --gtest_filter='*Gpu*:Ensemble*:Stability*:Mixed*' > "$OUT/gtest_$v.log" 2>&1
  echo "gtest $v rc $? at $((EPOCHSECONDS - T0)) s" >> "$P"
  grep -E "^\[  (PASSED|FAILED) |^\[==" "$OUT/gtest_$v.log" >> "$P"
done
sc=/tmp/sc; mkdir -p $sc
for n in 12000 47000; do
  python3 bench/throughput_lattice.py $n $sc/lat$n.data >/dev/null
  { cat $sc/lat$n.data.setup; printf "restart %s 10\nrun 0.1 10\n" $sc/lat$n.restart; } | /tmp/v_main/bin/culsm --quiet --backend cpu
done
steady() {  # variant, step, n, steps
  local t
  t=$(timeout 30 /tmp/v_$1/bin/culsm --backend cuda --step $2 $sc/in.v$3 2>&1 | sed -n 's/^Loop time of \([0-9.e+-]*\) s.*/\1/p' | tail -2 | tr '\n' ' ')
  echo "$3 $1 $2 $4 $t" | awk '{printf "%-8s %-5s %-9s steady %.4g ps/s %.3f us/step\n", $1, $2, $3, $1*$4/($6-$5), ($6-$5)/$4*1e6}'
}
{ cat $sc/lat47000.data.setup; printf "thermo 100 %s/thermo.csv\ndump %s/d.%%d 1000 id type x y vx vy\nrun 0.1 100000\n" $sc $sc; } > $sc/in.cadence
grep -v -e "^dump" -e "^thermo" $sc/in.cadence > $sc/in.nooutput
{ cat $sc/lat47000.data.setup; printf "run 0.1 0\n"; } > $sc/in.setup
{
for n in 12000 47000; do
  printf "read_restart %s/lat%d.restart\nrun 0.1 10\nrun 0.1 20000\nrun 0.1 40000\n" $sc $n > $sc/in.v$n
  for v in main p2p main p2p; do steady $v resident $n 20000; done
done
for rep in 1 2; do for v in main p2p; do for f in cadence nooutput setup; do
  rm -f $sc/d.*; start=$EPOCHREALTIME
  timeout 30 /tmp/v_$v/bin/culsm --backend cuda --quiet $sc/in.$f; rc=$?
  echo "$v auto $f: $(awk "BEGIN{print $EPOCHREALTIME - $start}") s rc $rc, $(ls $sc/d.* 2>/dev/null | wc -l) dumps"
done; done; done
start=$EPOCHREALTIME; /tmp/v_main/bin/culsm --backend cpu --quiet $sc/in.setup
echo "main cpu setup: $(awk "BEGIN{print $EPOCHREALTIME - $start}") s"
/tmp/v_main/bin/culsm_cuda_startup
} > "$OUT/timings.txt" 2>&1
echo "done at $((EPOCHSECONDS - T0)) s" >> "$P"
cat "$P" "$OUT/timings.txt"
