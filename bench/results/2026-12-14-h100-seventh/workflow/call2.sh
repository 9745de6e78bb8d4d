#!/usr/bin/env bash
# Seventh session, device call 2: (1) the accuracy study's homogeneous CUDA rows on this commit;
# (2) the default workflow, `snakemake --cores 16`, on the GPU machine. That machine has no
# network and lacks OpenCV, OVITO and LAMMPS (too large to carry), so the image, segmentation,
# lattice and LAMMPS jobs' outputs come from this commit's run on the CPU VM (results/default),
# and everything the engine feeds is rebuilt here: the engine (CMake finds nvcc: CUDA), the CuLSM
# runs (backend auto -> cuda), the comparisons with the carried LAMMPS twin, fields, properties,
# culsm-cpu/culsm-cuda timings, report. Snakemake itself comes from carried wheels.
set -uo pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
T0=$EPOCHSECONDS
{ nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader; cat .gl/commit; nproc; } > "$OUT/progress.txt"
python3 -m pip install -q --no-index --no-deps --target /tmp/smk-site .gl/wh312/*.whl > /tmp/pip.log 2>&1 \
  || { tail -20 /tmp/pip.log; }
snakemake() { python3 -m snakemake "$@"; }
echo "venv at $((EPOCHSECONDS - T0)) s" >> "$OUT/progress.txt"
export PYTHONPATH=/tmp/smk-site:$PWD:$PWD/.gl/lmpmini
find results/default -exec touch -h {} +   # carried outputs: newer than the sources they came from
snakemake -n --cores 16 --rerun-triggers mtime --forcerun build_engine > "$OUT/dryrun.txt" 2>&1
grep -E "^(rule|localrule) " "$OUT/dryrun.txt" | sort | uniq -c
timeout $(( 420 - (EPOCHSECONDS - T0) )) python3 -m snakemake --cores 16 --rerun-triggers mtime --forcerun build_engine > /tmp/smk.log 2>&1
echo "snakemake rc $? at $((EPOCHSECONDS - T0)) s" | tee -a "$OUT/progress.txt"
tail -25 /tmp/smk.log
snakemake -n --cores 16 --rerun-triggers mtime 2>&1 | grep -E "Nothing to be done|^rule " | head -3 >> "$OUT/progress.txt"
timeout 60 python3 -m snakemake --report results/default/report/snakemake_report.html --rerun-triggers mtime > /tmp/smkreport.log 2>&1; echo "report rc $?" >> "$OUT/progress.txt"
cp /tmp/smk.log "$OUT/snakemake.log"
timeout $(( 540 - (EPOCHSECONDS - T0) )) python3 -u bench/accuracy_on_device.py run .gl/acc "$OUT" build/bin/culsm homogeneous > /tmp/acc_stdout.txt 2>&1
echo "accuracy rc $? at $((EPOCHSECONDS - T0)) s" >> "$OUT/progress.txt"
grep "^==" "$OUT/acc.log"
tar -czf "$OUT/gpu_workflow.tgz" results/default/report results/default/provenance.json results/default/bench \
  $(ls -d results/default/scenes/*/culsm/run.json results/default/scenes/*/properties* results/default/scenes/*/compare 2>/dev/null) logs benchmarks build/CMakeCache.txt 2>/dev/null
ls -la "$OUT"
