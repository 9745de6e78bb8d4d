#!/usr/bin/env bash
# Device call A (sixth session): GPU tests of the tree; small-scene steps and the paper cadence
# with its breakdown (set-up, per-output cost), against the 10401fe baseline built in the same call.
set -uo pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
for m in numpy pandas scipy matplotlib yaml jsonschema; do python3 -c "import $m; print('$m', $m.__version__)" 2>&1 | tail -1; done > "$OUT/python.txt"
mkdir -p /tmp/base && tar -xf .gl/base.tar -C /tmp/base
{ cmake -S /tmp/base -B /tmp/v_base -DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DBUILD_TESTING=OFF \
  && cmake --build /tmp/v_base -j6 --target culsm; } >/tmp/v_base.log 2>&1 &
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv,noheader | tee "$OUT/machine.txt"
cmake -S . -B build-gpu -DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DGTEST_SOURCE_DIR=$PWD/.gtest >/tmp/b.log 2>&1 \
  && cmake --build build-gpu -j10 >>/tmp/b.log 2>&1 || { tail -30 /tmp/b.log; exit 1; }
mkdir -p /tmp/v_h0/bin && ln -sf $PWD/build-gpu/bin/culsm /tmp/v_h0/bin/culsm
sc=/tmp/sc; mkdir -p $sc
( for n in 12000 47000; do
  python3 bench/throughput_lattice.py $n $sc/lat$n.data >/dev/null
  { cat $sc/lat$n.data.setup; printf "restart %s 10\nrun 0.1 10\n" $sc/lat$n.restart; } | build-gpu/bin/culsm --quiet --backend cpu --threads 4
done
{ cat $sc/lat47000.data.setup; printf "write_data %s/bonded.data\nrun 0.1 0\n" $sc; } | build-gpu/bin/culsm --quiet --backend cpu >/dev/null ) &
prep=$!
echo "== GPU tests"
build-gpu/tests/culsm/culsm_tests --gtest_filter='Gpu*:*Gpu*' 2>&1 | tee "$OUT/gtest.log" | grep -E "^\[  (PASSED|FAILED|  SKIPPED) |^\[==|gpu vs cpu|mixed vs"
CULSM_BIN=build-gpu/bin/culsm timeout 120 python3 -m pytest -q -p no:cacheprovider tests/culsm 2>&1 | tail -2
wait $prep
wait
for spec in 12000:20000 47000:20000; do
  n=${spec%%:*}; s=${spec##*:}
  printf "read_restart %s\nrun 0.1 10\nrun 0.1 %d\nrun 0.1 %d\n" $sc/lat$n.restart $s $((2*s)) >$sc/in.$n
  for v in base:fused h0:fused base:persistent h0:persistent h0:resident h0:auto; do
    step=${v#*:}; v=${v%%:*}
    t=$(/tmp/v_$v/bin/culsm --backend cuda --step $step $sc/in.$n 2>&1 | sed -n 's/^Loop time of \([0-9.e+-]*\) s.*/\1/p' | tail -2 | tr '\n' ' ')
    echo "$n $v $s $t" | awk '{n=$1; s=$3; t1=$4; t2=$5; printf "%-9s %-5s %-10s loop(2S) %.3e  steady %.3e ps/s  (%.2f us/step)\n", n, $2, "'$step'", n*2*s/t2, n*s/(t2-t1), (t2-t1)/s*1e6}'
  done
done 2>&1 | tee "$OUT/variants.txt"
bonds=$(grep -E "^bond |^fix " $sc/lat47000.data.setup)
{ cat $sc/lat47000.data.setup; printf "thermo 100 %s/thermo.csv\ndump %s/d.%%d 1000 id type x y vx vy\nrun 0.1 100000\n" $sc $sc; } >$sc/in.full
grep -v "^dump" $sc/in.full >$sc/in.nodump
grep -v "^dump\|^thermo" $sc/in.full >$sc/in.quiet
{ cat $sc/lat47000.data.setup; printf "run 0.1 0\n"; } >$sc/in.setup
{ printf "read_data %s/bonded.data\n%s\n" $sc "$bonds"; grep -E "^thermo|^dump|^run" $sc/in.full; } >$sc/in.bonded
{ printf "read_data %s/bonded.data\n%s\nrun 0.1 0\n" $sc "$bonds"; } >$sc/in.bsetup
echo "== paper cadence (47k, 100k steps, dump every 1000, thermo every 100), wall end to end" | tee -a "$OUT/variants.txt"
for rep in 1 2; do
for v in base:persistent:full h0:auto:full h0:auto:nodump h0:auto:quiet h0:auto:bonded base:persistent:setup h0:auto:setup h0:auto:bsetup h0:cpu:setup h0:cpu:bsetup; do
  IFS=: read -r b step kind <<<"$v"
  rm -f $sc/d.*
  be="--backend cuda --step $step"; [ $step = cpu ] && be="--backend cpu --threads 8"
  start=$EPOCHREALTIME
  /tmp/v_$b/bin/culsm $be --quiet $sc/in.$kind
  echo "cadence $b $step $kind: $(awk "BEGIN{print $EPOCHREALTIME - $start}") s, $(ls $sc/d.* 2>/dev/null | wc -l) dumps"
done
done 2>&1 | tee -a "$OUT/variants.txt"
head -1 $sc/thermo.csv >> "$OUT/variants.txt"
