#!/usr/bin/env bash
# The device call the eighth and ninth sessions wrote and could not run (no machine started in
# 34 tries), in three lengths, most important work first in each:
#   LEVEL=full (default, about 5 min on an H100): the GPU tests on this tree's default build
#     (grid.sync resident steps, the one-launch Backend::inspect) and with -DCULSM_RESIDENT_P2P=1
#     (point-to-point resident steps); resident steady rates at 12k/47k and the paper cadence with
#     its split, for both orderings and for the 45515bb baseline; the CUDA start-up costs; the
#     malformed corpus on the CUDA build; the fused kernel with -DCULSM_FUSED_MIN_BLOCKS=4 at 4M.
#   LEVEL=short (about 3 min): the same without the baseline tree, the corpus and the 4M runs.
#   LEVEL=minimal (under 2 min): the default build's GPU tests, the cadence, the start-up costs.
# Set-up here: cp -r /usr/src/googletest .gtest; mkdir -p .gl/base && git archive 45515bb | tar -x -C .gl/base;
#              echo "tree: <commit>" > .gl/commit; then run with carry [".gtest", ".gl"].
set -uo pipefail
LEVEL=${LEVEL:-full}
case $LEVEL in
  full) variants="base main p2p" tested="main p2p" builds="base mb4 p2p main" outputs="cadence nodump nooutput setup" ;;
  short) variants="main p2p" tested="main p2p" builds="p2p main" outputs="cadence nooutput setup" ;;
  minimal) variants="main" tested="main" builds="main" outputs="cadence setup" ;;
  *) echo "device-call.sh: LEVEL must be full, short or minimal, not '$LEVEL'" >&2; exit 2 ;;
esac
export OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
T0=$EPOCHSECONDS
P="$OUT/progress.txt"; { cat .gl/commit; echo "level $LEVEL"; } > "$P"
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv,noheader >> "$P"
build() {  # variant: its source tree and cmake arguments
  local dir=/tmp/v_$1 src=. args=()
  case $1 in
    base) src=.gl/base args=(-DBUILD_TESTING=OFF) ;;
    mb4) args=(-DBUILD_TESTING=OFF -DCMAKE_CUDA_FLAGS=-DCULSM_FUSED_MIN_BLOCKS=4) ;;
    p2p) args=(-DCMAKE_CUDA_FLAGS=-DCULSM_RESIDENT_P2P=1) ;;
  esac
  { cmake -S "$src" -B "$dir" -DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DGTEST_SOURCE_DIR=$PWD/.gtest "${args[@]}" \
      && cmake --build "$dir" -j$((16 / $(wc -w <<< "$builds"))); } > "$dir.log" 2>&1 || tail -20 "$dir.log" >> "$P"
}
for v in $builds; do build $v & done
wait
echo "built at $((EPOCHSECONDS - T0)) s" >> "$P"
for v in $tested; do
  timeout 150 /tmp/v_$v/tests/culsm/culsm_tests --gtest_filter='*Gpu*:Ensemble*:Stability*:Mixed*' > "$OUT/gtest_$v.log" 2>&1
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
grep -v "^dump" $sc/in.cadence > $sc/in.nodump
grep -v -e "^dump" -e "^thermo" $sc/in.cadence > $sc/in.nooutput
{ cat $sc/lat47000.data.setup; printf "run 0.1 0\n"; } > $sc/in.setup
{
for rep in 1 2; do
  [ $LEVEL = minimal ] || for n in 12000 47000; do
    printf "read_restart %s/lat%d.restart\nrun 0.1 10\nrun 0.1 20000\nrun 0.1 40000\n" $sc $n > $sc/in.v$n
    for v in $variants; do steady $v resident $n 20000; done
  done
  for v in $variants; do for f in $outputs; do
    rm -f $sc/d.*; start=$EPOCHREALTIME
    timeout 30 /tmp/v_$v/bin/culsm --backend cuda --quiet $sc/in.$f; rc=$?
    echo "$v auto $f: $(awk "BEGIN{print $EPOCHREALTIME - $start}") s rc $rc, $(ls $sc/d.* 2>/dev/null | wc -l) dumps"
  done; done
  for v in $variants; do
    start=$EPOCHREALTIME; timeout 30 /tmp/v_$v/bin/culsm --backend cpu --quiet $sc/in.setup; rc=$?
    echo "$v cpu setup: $(awk "BEGIN{print $EPOCHREALTIME - $start}") s rc $rc"
  done
done
timeout 30 /tmp/v_main/bin/culsm_cuda_startup
} > "$OUT/timings.txt" 2>&1
echo "timings at $((EPOCHSECONDS - T0)) s" >> "$P"
if [ $LEVEL = full ]; then
  CULSM_BIN=/tmp/v_main/bin/culsm timeout 100 python3 -m pytest -q -p no:cacheprovider tests/culsm 2>&1 | tail -3 >> "$P"
  echo "corpus at $((EPOCHSECONDS - T0)) s" >> "$P"
  python3 bench/throughput_lattice.py 4000000 $sc/lat4000000.data >/dev/null
  { cat $sc/lat4000000.data.setup; printf "restart %s 10\nrun 0.1 10\n" $sc/lat4000000.restart; } | /tmp/v_main/bin/culsm --quiet --backend cuda
  printf "read_restart %s/lat4000000.restart\nrun 0.1 10\nrun 0.1 1000\nrun 0.1 2000\n" $sc > $sc/in.v4000000
  { for rep in 1 2; do for v in base main mb4; do steady $v fused 4000000 1000; done; done; } > "$OUT/fused4m.txt" 2>&1
fi
echo "done at $((EPOCHSECONDS - T0)) s" >> "$P"
cat "$P" "$OUT/timings.txt" "$OUT"/fused4m.txt 2>/dev/null
