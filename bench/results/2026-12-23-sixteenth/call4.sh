#!/usr/bin/env bash
# Sixteenth session, device call 4, on the committed spread grid (.gl/commit): the GPU tests
# (the grid's shape test among them), the steady step at 3k-47k against e0acb16 (.gl/base)
# alternating twice, the 47k cadence twice, Nsight Compute on the step kernels (the resident one
# at 47k among them), and the 47k resident kernel's SASS by opcode (sass.txt: where its issue
# slots go). Carry [".gtest", ".gl"].
set -uo pipefail
export OUT=${OUT:-/tmp/out} TESTS=gpu PROFILE=1 LATENCY=0 ENSEMBLE=0 MIXED_ERROR="" BASE=.gl/base
export SIZES="3000:20000 6000:20000 12000:20000 24000:20000 47000:20000"
export VARIANTS="auto base-auto auto base-auto"
export CADENCE_STEPS="auto base-auto" CADENCE_SPLIT="nooutput setup" REPEATS=2
bash "$(dirname "$0")/../../gpu_check.sh"
rc=$?
# 2D, 6 slots, 2 lanes, the spread build: the 47k scene's kernel.
cuobjdump -sass -fun '_ZN5culsm48_GLOBAL__N__d9d80d0f_15_cuda_backend_cu_f50b050721resident_batch_kernelILi2ELi6ELi2ELi768EEEvNS_10KernelDataIXT_EEEli' \
  build-gpu/bin/culsm >"${TMPDIR:-/tmp}/sass.txt" 2>&1 || cuobjdump -sass build-gpu/bin/culsm >"${TMPDIR:-/tmp}/sass.txt" 2>&1
python3 - "${TMPDIR:-/tmp}/sass.txt" <<'PY' >"$OUT/sass.txt"
import collections, re, sys
text = open(sys.argv[1]).read()
# the kernel's own listing (the whole dump when -fun matched nothing)
parts = re.split(r"\n\s*Function : ", text)
mine = [p for p in parts if "resident_batch_kernelILi2ELi6ELi2ELi768E" in p.split("\n", 1)[0]]
body = mine[0] if mine else text
ops = collections.Counter()
for m in re.finditer(r"/\*[0-9a-f]{4,}\*/\s+(?:@!?U?P\w+\s+)?([A-Z][A-Z0-9_]*)(\.[A-Z0-9_.]+)?", body):
    ops[m.group(1)] += 1
print(f"listing found: {bool(mine)}; {sum(ops.values())} instructions")
for op, k in ops.most_common(60):
    print(f"{op:12s} {k}")
PY
head -30 "$OUT/sass.txt"
# Pipe utilisation of the 47k resident kernel (a batch of 10 steps), appended to ncu.txt.
sc=${TMPDIR:-/tmp}/culsm-scenes
{ cat "$sc/in.47000.setup"; printf "thermo 10 %s/pipes.csv\nrun 0.1 100\n" "$sc"; } >"$sc/in.pipes"
{ echo "==== 47000 particles, resident_batch: pipes"
  ncu --clock-control none --kernel-name regex:resident_batch --launch-skip 3 --launch-count 1 --page raw \
    --metrics 'regex:^sm__pipe_.*_cycles_active\.avg\.pct_of_peak_sustained_active$,regex:^sm__inst_executed_pipe_.*\.avg\.pct_of_peak_sustained_active$,regex:^smsp__inst_executed\.(sum|avg\.per_cycle_active)$,regex:^sm__cycles_elapsed\.avg$,regex:^smsp__issue_active\.avg\.pct_of_peak_sustained_active$' \
    build-gpu/bin/culsm --backend cuda --step resident --quiet "$sc/in.pipes" 2>&1 | grep -vE "^\s*$" | tail -80
} | tee -a "$OUT/ncu.txt" | grep -E "fp64|fma|issue_active|inst_executed\.sum|elapsed" | head -20
exit $rc
