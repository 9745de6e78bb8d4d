#!/usr/bin/env bash
# Seventh session, device call 3 (issue 3): the record numbers of this commit (bench/gpu_check.sh
# without the tests: throughput at 12k-4M with the paper-scheme baseline, cadence, 256-scene
# ensemble, mixed error), then the persistent/resident block size 128 (default) against 256 and
# 512 (CULSM_PERSISTENT_BLOCK), steady rates and the paper cadence, all in this one call.
set -uo pipefail
export OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
T0=$EPOCHSECONDS
for b in 256 512; do
  { cmake -S . -B /tmp/v$b -DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DBUILD_TESTING=OFF -DCMAKE_CUDA_FLAGS=-DCULSM_PERSISTENT_BLOCK=$b \
    && cmake --build /tmp/v$b -j4 --target culsm; } > /tmp/v$b.log 2>&1 &
done
TESTS=0 PROFILE=0 SIZES="12000:20000 47000:20000 1000000:2000 4000000:1000" VARIANTS="two-pass fused persistent resident mixed paper cpu" \
  CADENCE_STEPS="fused persistent resident" MIXED_ERROR="47000:20000 4000000:5000" timeout 420 bash bench/gpu_check.sh > /tmp/gpu_check.log 2>&1
echo "gpu_check rc $? at $((EPOCHSECONDS - T0)) s" | tee "$OUT/progress.txt"
cat .gl/commit >> "$OUT/progress.txt"
timeout 30 build-gpu/tests/culsm/culsm_tests --gtest_filter='Gpu*:*Gpu*' 2>&1 | grep -E "^\[  (PASSED|FAILED) " | tee -a "$OUT/progress.txt"
wait
mkdir -p /tmp/v128/bin && ln -sf $PWD/build-gpu/bin/culsm /tmp/v128/bin/culsm
sc=/tmp/culsm-scenes
{
for n in 12000 47000; do
  s=20000
  printf "read_restart %s/lat%d.restart\nrun 0.1 10\nrun 0.1 %d\nrun 0.1 %d\n" $sc $n $s $((2*s)) > $sc/in.blk$n
  for rep in 1 2; do for b in 128 256 512; do for step in resident persistent; do
    t=$(/tmp/v$b/bin/culsm --backend cuda --step $step $sc/in.blk$n 2>&1 | sed -n 's/^Loop time of \([0-9.e+-]*\) s.*/\1/p' | tail -2 | tr '\n' ' ')
    echo "$n $b $step $s $t" | awk '{printf "%-7s block %-4s %-10s steady %.3f us/step\n", $1, $2, $3, ($6-$5)/$4*1e6}'
  done; done; done
done
for rep in 1 2; do for b in 128 256 512; do
  rm -f $sc/d.*; start=$EPOCHREALTIME
  /tmp/v$b/bin/culsm --backend cuda --step auto --quiet $sc/in.cadence
  echo "cadence block $b (auto): $(awk "BEGIN{print $EPOCHREALTIME - $start}") s, $(ls $sc/d.* | wc -l) dumps"
done; done
} 2>&1 | tee "$OUT/blocks.txt"
echo "done at $((EPOCHSECONDS - T0)) s" >> "$OUT/progress.txt"
cp /tmp/gpu_check.log "$OUT/"; tail -5 /tmp/gpu_check.log
