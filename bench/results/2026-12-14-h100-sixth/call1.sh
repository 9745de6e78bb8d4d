#!/usr/bin/env bash
# One-off device call: GPU tests of the tree; fused/persistent against the 10401fe baseline.
set -uo pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
{ python3 --version; pip list 2>/dev/null | grep -i -E "^(numpy|pandas|scipy|matplotlib|pyyaml|jsonschema|snakemake|opencv|lammps|ovito|ase|pulp|networkx) "; } > "$OUT/python.txt" 2>&1
mkdir -p /tmp/base && tar -xf .gl/base.tar -C /tmp/base
{ cmake -S /tmp/base -B /tmp/v_base -DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DBUILD_TESTING=OFF \
  && cmake --build /tmp/v_base -j6 --target culsm; } >/tmp/v_base.log 2>&1 &
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$OUT/machine.txt"
cmake -S . -B build-gpu -DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DGTEST_SOURCE_DIR=$PWD/.gtest >/tmp/b.log 2>&1 \
  && cmake --build build-gpu -j10 >>/tmp/b.log 2>&1 || { tail -30 /tmp/b.log; exit 1; }
mkdir -p /tmp/v_h0/bin && ln -sf $PWD/build-gpu/bin/culsm /tmp/v_h0/bin/culsm
scenes=/tmp/sc; mkdir -p $scenes
( for n in 12000 47000 4000000; do
  python3 bench/throughput_lattice.py $n $scenes/lat$n.data >/dev/null
  { cat $scenes/lat$n.data.setup; printf "restart %s 10\nrun 0.1 10\n" $scenes/lat$n.restart; } | build-gpu/bin/culsm --quiet --backend cpu --threads 4
done ) &
prep=$!
echo "== GPU tests"
build-gpu/tests/culsm/culsm_tests --gtest_filter='Gpu*:*Gpu*' 2>&1 | tee "$OUT/gtest.log" | grep -E "^\[  (PASSED|FAILED|  SKIPPED) |^\[==|gpu vs cpu|mixed vs"
wait
for spec in 12000:20000 47000:20000 4000000:2000; do
  n=${spec%%:*}; s=${spec##*:}
  printf "read_restart %s\nrun 0.1 10\nrun 0.1 %d\nrun 0.1 %d\n" $scenes/lat$n.restart $s $((2*s)) >$scenes/in.$n
  for v in base:fused h0:fused base:persistent h0:persistent h0:resident h0:mixed; do
    step=${v#*:}; v=${v%%:*}
    args="--step $step"; [ $step = mixed ] && args="--precision mixed"
    t=$(/tmp/v_$v/bin/culsm --backend cuda $args $scenes/in.$n 2>&1 | sed -n 's/^Loop time of \([0-9.e+-]*\) s.*/\1/p' | tail -2 | tr '\n' ' ')
    echo "$n $v $s $t" | awk '{n=$1; s=$3; t1=$4; t2=$5; printf "%-9s %-5s %-10s loop(2S) %.3e  steady %.3e ps/s  (%.2f us/step)\n", n, $2, "'$step'", n*2*s/t2, n*s/(t2-t1), (t2-t1)/s*1e6}'
  done
done 2>&1 | tee "$OUT/variants.txt"
echo "== paper cadence (47k, 100k steps, dump every 1000, thermo every 100), wall end to end" | tee -a "$OUT/variants.txt"
{ cat $scenes/lat47000.data.setup; printf "thermo 100 %s/thermo.csv\ndump %s/d.%%d 1000 id type x y vx vy\nrun 0.1 100000\n" $scenes $scenes; } >$scenes/in.cadence
grep -v "^dump" $scenes/in.cadence >$scenes/in.cadence-nodump
{ cat $scenes/lat47000.data.setup; printf "run 0.1 0\n"; } >$scenes/in.cadence-setup
for v in base:persistent h0:persistent h0:resident h0:resident:nodump h0:persistent:setup; do
  IFS=: read -r b step kind <<<"$v"
  rm -f $scenes/d.*
  start=$EPOCHREALTIME
  /tmp/v_$b/bin/culsm --backend cuda --step $step --quiet $scenes/in.cadence${kind:+-$kind}
  echo "cadence $b $step ${kind:-full}: $(awk "BEGIN{print $EPOCHREALTIME - $start}") s, $(ls $scenes/d.* 2>/dev/null | wc -l) dumps"
done 2>&1 | tee -a "$OUT/variants.txt"
printf "read_restart %s\nrun 0.1 30\n" $scenes/lat4000000.restart >$scenes/in.prof
ncu --clock-control none --kernel-name regex:fused_kernel --launch-skip 5 --launch-count 1 --section SpeedOfLight --section Occupancy --section WarpStateStats --section InstructionStats \
  build-gpu/bin/culsm --backend cuda --step fused --quiet $scenes/in.prof > "$OUT/ncu_h0.txt" 2>&1
grep -E "Duration|DRAM Throughput|Registers Per|Achieved Occupancy|Executed Instructions  |Issue Slots Busy|Warp Cycles Per Issued" "$OUT/ncu_h0.txt"
printf "read_restart %s\nthermo 10\nrun 0.1 100\n" $scenes/lat47000.restart >$scenes/in.prof47
ncu --clock-control none --kernel-name regex:resident_batch --launch-skip 2 --launch-count 1 --section SpeedOfLight --section Occupancy --section WarpStateStats --section LaunchStats \
  build-gpu/bin/culsm --backend cuda --step resident --quiet $scenes/in.prof47 > "$OUT/ncu_resident.txt" 2>&1
grep -E "Duration|Registers Per|Achieved Occupancy|Issue Slots Busy|Warp Cycles Per Issued|Block Limit|Grid Size" "$OUT/ncu_resident.txt"
