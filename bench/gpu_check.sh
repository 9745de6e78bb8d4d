#!/usr/bin/env bash
# On the GPU machine (device tool): build CuLSM with CUDA for sm_90, run the engine's whole test
# suite including the GPU tests, the malformed-input corpus on the CUDA build, and a throughput
# sweep CPU vs GPU. Everything is logged under $OUT; the summary is printed last.
#   usage: bench/gpu_check.sh [--tests-only]   (GoogleTest sources in .gtest/ when the machine has none)
#   $OUT holds at most 8 files (the device tool's limit: summary.txt, commit.txt and the parts'
#   logs); build logs and specimens go under TMPDIR (/tmp).
#   Settings narrow the call (an empty list skips its part):
#   TESTS=0 skips the tests (a benchmark-only call); TESTS=gpu runs only the GPU tests
#     (GPU_TESTS, a gtest filter).
#   SIZES="47000:20000 4000000:1000" VARIANTS="two-pass fused persistent resident": the
#     throughput sweep ("resident@1": with --lanes 1).
#   CADENCE=0 skips the paper cadence; CADENCE_N its particles (47000); CADENCE_STEPS its step
#     variants, CADENCE_SPLIT its split runs (nodump nooutput setup setup:cpu bonded bonded-setup
#     bonded-setup:cpu); REPEATS=N runs them all N times.
#   LATENCY=0 skips the step's latency links; ENSEMBLE=0 skips the ensemble; PROFILE=0 skips
#     Nsight Compute; MIXED_ERROR="47000:20000" the sizes:steps of the mixed-precision error
#     check; FIG7=DIR times the Fig. 7 composites (bench/fig7_scenes.py writes DIR; carry it).
#   Other builds, timed against this tree's in the same call; each NAME adds the variants `NAME`
#   (its fused step) and `NAME-STEP` (its --step STEP, e.g. base-resident) to VARIANTS and
#   CADENCE_STEPS:
#   BASE=DIR builds the source tree DIR (e.g. an earlier commit's `git archive`) as NAME `base`;
#   FLAGS_NAME="..." builds this tree with those CUDA flags (e.g.
#     FLAGS_mb4=-DCULSM_FUSED_MIN_BLOCKS=4) and runs its GPU tests after this build's.
set -uo pipefail
OUT=${OUT:-/tmp/gpu-check}
tmp=${TMPDIR:-/tmp}
mkdir -p "$OUT"
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
# Once per call: everything printed also goes to $OUT/summary.txt, with the call's wall time, and
# .gl/commit (the tree's name: the device's git metadata is stale) to $OUT/commit.txt.
if [ -z "${GPU_CHECK_LOGGED:-}" ]; then
  [ -f .gl/commit ] && cp .gl/commit "$OUT/commit.txt"
  start=$EPOCHSECONDS
  GPU_CHECK_LOGGED=1 bash "$0" "$@" 2>&1 | tee "$OUT/summary.txt"
  rc=${PIPESTATUS[0]}
  echo "gpu_check.sh took $((EPOCHSECONDS - start)) s" | tee -a "$OUT/summary.txt"
  exit "$rc"
fi
{
  nvidia-smi --query-gpu=name,memory.total,memory.free,driver_version,clocks.max.sm --format=csv
  nvcc --version | tail -1
  git rev-parse --short=12 HEAD 2>/dev/null || true
} | tee "$OUT/machine.txt"

gtest_src=/usr/src/googletest
[ -f .gtest/CMakeLists.txt ] && gtest_src=$PWD/.gtest

cuda_build=(-DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90)  # every build's: CUDA for the H100/H200

# The other builds run in the background while this one builds and is tested.
declare -A bin=() build_pid=()  # NAME -> its culsm, its build's process until it is waited for
if [ -n "${BASE:-}" ]; then
  { cmake -S "$BASE" -B "$BASE/build-gpu" "${cuda_build[@]}" -DBUILD_TESTING=OFF \
      && cmake --build "$BASE/build-gpu" -j"$(nproc)" --target culsm; } >"$tmp/gpu-check-build-base.log" 2>&1 &
  build_pid[base]=$! bin[base]=$BASE/build-gpu/bin/culsm
fi
for var in $(compgen -v FLAGS_); do
  name=${var#FLAGS_}
  { cmake -S . -B "build-gpu-$name" "${cuda_build[@]}" -DGTEST_SOURCE_DIR="$gtest_src" -DCMAKE_CUDA_FLAGS="${!var}" \
      && cmake --build "build-gpu-$name" -j"$(nproc)"; } >"$tmp/gpu-check-build-$name.log" 2>&1 &
  build_pid[$name]=$! bin[$name]=build-gpu-$name/bin/culsm
done
wait_build() {  # a process is waited for once: its entry goes when it has been
  [ -n "${build_pid[$1]:-}" ] || return 0
  wait "${build_pid[$1]}" || { echo "the $1 build failed:"; tail -40 "$tmp/gpu-check-build-$1.log"; exit 1; }
  unset "build_pid[$1]"
}
# A variant names a step of this build ("resident") or of another ("base-resident"; "base" is its
# fused step); "mixed" is the auto step in mixed precision ("mb4-mixed": another build's); "@N"
# adds --lanes N ("resident@1"). Prints the binary, the --step, the --precision and the lanes
# (auto: no --lanes, which builds before it do not know).
resolve() {
  local variant=${1%@*} lanes=auto
  [ "$variant" != "$1" ] && lanes=${1##*@}
  local name=${variant%%-*} step=fused exe=build-gpu/bin/culsm precision=float64
  [ "$name" != "$variant" ] && step=${variant#*-}
  if [ -n "${bin[$name]:-}" ]; then exe=${bin[$name]}; else step=$variant; fi
  [ "$step" = mixed ] && step=auto precision=mixed
  echo "$exe $step $precision $lanes"
}
# The options of a resolved variant.
run_options() { echo "--backend cuda --step $1 --precision $2$([ "$3" = auto ] || echo " --lanes $3")"; }
cmake -S . -B build-gpu "${cuda_build[@]}" -DGTEST_SOURCE_DIR="$gtest_src" \
  >"$tmp/gpu-check-build.log" 2>&1 && cmake --build build-gpu -j"$(nproc)" >>"$tmp/gpu-check-build.log" 2>&1 \
  || { tail -40 "$tmp/gpu-check-build.log"; exit 1; }

# A build's engine tests (ARGS: a gtest filter, or none for all) into gtest.log; their summary here.
engine_tests() {
  local dir=$1; shift
  timeout 300 "$dir/tests/culsm/culsm_tests" "$@" 2>&1 | tee -a "$OUT/gtest.log" \
    | grep -E "^\[  (PASSED|FAILED|  SKIPPED) |gpu vs cpu|mixed vs|tests ran"
}
gpu_tests=--gtest_filter=${GPU_TESTS:-*Gpu*:Ensemble*:Stability*:Mixed*}
if [ "${TESTS:-1}" != 0 ]; then
  : >"$OUT/gtest.log"
  if [ "${TESTS:-1}" = gpu ]; then
    echo "== GPU tests"
    engine_tests build-gpu "$gpu_tests"
  else
    echo "== engine tests (GPU tests included)"
    engine_tests build-gpu
    echo "== malformed corpus on the CUDA build (auto backend = cuda)"
    CULSM_BIN=build-gpu/bin/culsm timeout 200 python3 -m pytest -q -p no:cacheprovider tests/culsm 2>&1 | tail -3 | tee -a "$OUT/gtest.log"
  fi
  for var in $(compgen -v FLAGS_); do
    name=${var#FLAGS_}
    wait_build "$name"
    echo "== GPU tests of the $name build ($var=${!var})" | tee -a "$OUT/gtest.log"
    engine_tests "build-gpu-$name" "$gpu_tests"
  done
fi

[ "${1:-}" = --tests-only ] && exit 0
for name in "${!build_pid[@]}"; do wait_build "$name"; done

# The copy is the throughput table's yardstick, so it runs only with the table.
SIZES=${SIZES-12000:20000 47000:20000 1000000:2000 4000000:1000 16000000:500}
if [ -n "$SIZES" ]; then
  echo "== device-to-device copy bandwidth (bytes read + written)"
  python3 - <<'PY' 2>&1 | tee "$OUT/throughput.txt"
import torch
n = 1 << 28  # 2 GiB of float64
a = torch.empty(n, dtype=torch.float64, device="cuda").uniform_()
b = torch.empty_like(a)
for _ in range(3): b.copy_(a)
torch.cuda.synchronize()
s, e = torch.cuda.Event(enable_timing=True), torch.cuda.Event(enable_timing=True)
times = []
for _ in range(10):
    s.record(); b.copy_(a); e.record(); e.synchronize(); times.append(s.elapsed_time(e) / 1e3)
times.sort()
print(f"d2d copy: {2 * 8 * n / times[len(times) // 2] / 1e12:.3f} TB/s (median of 10, 2 GiB)")
PY
fi

# The specimen of about N particles (bench/throughput_lattice.py), bonded once; every run then
# starts from its checkpoint ($scenes/in.N.setup reads it): 16M particles take ~30 s to bond.
prepare() {
  local data=$scenes/lat$1.data ckpt=$scenes/lat$1.restart
  [ -f "$data.setup" ] || python3 bench/throughput_lattice.py "$1" "$data" >/dev/null
  [ -f "$ckpt" ] || { cat "$data.setup"; printf "restart %s 10\nrun 0.1 10\n" "$ckpt"; } | build-gpu/bin/culsm --quiet
  printf "read_restart %s\n" "$ckpt" >"$scenes/in.$1.setup"
}

# Each run command's "Loop time" also holds its fixed costs (the first capture of a batch's graph,
# the observations at its ends, fetching the state back: ~0.1 s at 4M particles), which a short
# run at 4M particles can spend as long on as on its steps. So every specimen runs S steps and
# then 2S, and the steady rate is the difference: n S / (t_2S - t_S); the 2S run's rate is shown too.
[ -n "$SIZES" ] && echo "== throughput: particle-steps/s (notched three-phase lattice, bench/throughput_lattice.py; pulled clamp; no output)"
scenes=$tmp/culsm-scenes
mkdir -p "$scenes"
for spec in $SIZES; do
  n=${spec%%:*}
  steps=${spec##*:}
  prepare "$n"
  data=$scenes/lat$n.data
  { cat "$scenes/in.$n.setup"; printf "run 0.1 10\nrun 0.1 %d\nrun 0.1 %d\n" "$steps" "$((2 * steps))"; } >"$scenes/in.$n"
  { cat "$scenes/in.$n.setup"; printf "run 0.1 10\nrun 0.1 %d\nrun 0.1 %d\n" "$((steps / 10))" "$((steps / 5))"; } >"$scenes/in.$n.cpu"
  for backend in ${VARIANTS-two-pass fused persistent resident mixed paper cpu}; do
    [ "$backend" = cpu ] && [ "$n" -gt 4000000 ] && continue  # minutes of CPU for a number we have at 4M
    case $backend in
      paper) out=$(build-gpu/bin/culsm_paper_scheme "$scenes/in.$n.setup" 0.1 "$steps" 2>&1) ;;
      cpu) out=$(build-gpu/bin/culsm --backend cpu "$scenes/in.$n.cpu" 2>&1) ;;
      *) read -r exe step precision lanes <<<"$(resolve "$backend")"
         # shellcheck disable=SC2046  # the options split into words
         out=$(timeout 120 "$exe" $(run_options "$step" "$precision" "$lanes") "$scenes/in.$n" 2>&1) ;;
    esac
    line=$(grep -E "Loop time|error" <<<"$out" | tail -1)
    # Steady rate from the last two runs (S, 2S steps); the paper scheme runs once and is shown as is.
    steady=$(sed -n 's/^Loop time of \([0-9.e+-]*\) s.* for \([0-9]*\) steps with \([0-9]*\) particles.*/\1 \2 \3/p' <<<"$out" | tail -2 \
      | awk 'NR == 1 {t = $1; s = $2} NR == 2 && $1 > t {printf "steady %.4g particle-steps/s (%.3g us/step)", $3 * ($2 - s) / ($1 - t), ($1 - t) / ($2 - s) * 1e6}')
    grid=$(grep -o "([0-9]* threads per particle[^)]*)" <<<"$out" | head -1)  # the resident step's launch
    printf "%-9s %-14s %s | %s%s\n" "$n" "$backend" "${steady:-steady n/a}" "$line" "${grid:+ $grid}" | tee -a "$OUT/throughput.txt"
  done
done

if [ "${CADENCE:-1}" = 1 ]; then
  cn=${CADENCE_N:-47000}  # the paper's composite has 46,836 particles; its example 12,046
  echo "== the paper's cadence: $cn particles, 100k steps, dump every 1000, thermo every 100 (wall, end to end)"
  prepare "$cn"
  data=$scenes/lat$cn.data
  { cat "$data.setup"; printf "thermo 100 %s/thermo.csv\ndump %s/d.%%d 1000 id type x y vx vy\nrun 0.1 100000\n" \
    "$scenes" "$scenes"; } >"$scenes/in.cadence"
  # Where the wall time goes: the same script without its dumps, without any output, and with no
  # steps at all (process start, CUDA context, reading and bonding the specimen, the stability
  # check), on the CUDA and the CPU backend; and the paper's own input path, a data file that
  # already holds its bonds (Img2Particle's output), in full and set-up only.
  grep -v "^dump" "$scenes/in.cadence" >"$scenes/in.cadence-nodump"
  grep -v -e "^dump" -e "^thermo" "$scenes/in.cadence" >"$scenes/in.cadence-nooutput"
  { cat "$data.setup"; printf "run 0.1 0\n"; } >"$scenes/in.cadence-setup"
  [ -f "$scenes/bonded$cn.data" ] || { cat "$data.setup"; printf "write_data %s/bonded$cn.data\n" "$scenes"; } \
    | build-gpu/bin/culsm --quiet
  sed -e "s|^read_data .*|read_data $scenes/bonded$cn.data|" -e "/^create_bonds/d" "$scenes/in.cadence" >"$scenes/in.cadence-bonded"
  sed -e "s|^read_data .*|read_data $scenes/bonded$cn.data|" -e "/^create_bonds/d" "$scenes/in.cadence-setup" \
    >"$scenes/in.cadence-bonded-setup"
  for rep in $(seq "${REPEATS:-1}"); do
    for variant in ${CADENCE_STEPS-two-pass fused persistent resident}; do
      read -r exe step precision lanes <<<"$(resolve "$variant")"
      rm -f "$scenes"/d.*
      start=$EPOCHREALTIME
      # shellcheck disable=SC2046
      timeout 60 "$exe" $(run_options "$step" "$precision" "$lanes") --quiet "$scenes/in.cadence"
      echo "paper cadence wall ($variant): $(awk "BEGIN{print $EPOCHREALTIME - $start}") s, $(ls "$scenes"/d.* | wc -l) dumps" \
        | tee -a "$OUT/end_to_end.txt"
    done
    for variant in ${CADENCE_SPLIT-nodump nooutput setup setup:cpu bonded bonded-setup bonded-setup:cpu}; do
      backend=cuda && [ "${variant#*:}" = cpu ] && backend=cpu
      start=$EPOCHREALTIME
      timeout 60 build-gpu/bin/culsm --backend $backend --quiet "$scenes/in.cadence-${variant%:*}"
      echo "paper cadence wall ($backend auto, ${variant%:*}): $(awk "BEGIN{print $EPOCHREALTIME - $start}") s" \
        | tee -a "$OUT/end_to_end.txt"
    done
  done
  # The CUDA runtime's own fixed costs on this machine (bench/gpu/cuda_startup.cu), and the whole
  # process's wall around them.
  # `exit` leaves the context to the process's exit instead of cudaDeviceReset.
  for rep in 1 2; do
    for mode in reset exit; do
      start=$EPOCHREALTIME
      build-gpu/bin/culsm_cuda_startup $mode | tee -a "$OUT/end_to_end.txt"
      echo "cuda_startup process wall ($mode): $(awk "BEGIN{print $EPOCHREALTIME - $start}") s" | tee -a "$OUT/end_to_end.txt"
    done
  done
fi

# A small scene's step, link by link (bench/gpu/step_latency.cu): barriers, exchanges, the
# arithmetic's latency chain. Seconds; into end_to_end.txt, beside the runtime's fixed costs.
if [ "${LATENCY:-1}" = 1 ]; then
  echo "== step latency: barriers, exchanges, dependent chains (ns and SM cycles per iteration)" | tee -a "$OUT/end_to_end.txt"
  build-gpu/bin/culsm_step_latency | tee -a "$OUT/end_to_end.txt"
fi

if [ "${ENSEMBLE:-256}" != 0 ]; then
  nens=${ENSEMBLE:-256}
  echo "== ensemble: $nens scenes of 12k particles (clamp speeds 1e-4 .. 2e-4), one process, thermo every 1000"
  ens=$scenes/ensemble
  mkdir -p "$ens"
  prepare 12000
  : >"$ens/list"
  for k in $(seq 0 $((nens - 1))); do
    v=$(awk "BEGIN{print 1e-4 * (1 + $k / $nens)}")
    printf "read_restart %s\nfix 3 %s 0 0\nthermo 1000 %s/thermo.%d.csv\nrun 0.1 10\nrun 0.1 5000\n" \
      "$scenes/lat12000.restart" "$v" "$ens" "$k" >"$ens/in.$k"
    echo "$ens/in.$k" >>"$ens/list"
  done
  for step in fused persistent; do
    rm -f "$ens"/thermo.*.csv
    start=$EPOCHREALTIME
    build-gpu/bin/culsm --ensemble "$ens/list" --step "$step" 2>"$ens/stderr" | grep "Loop time" | tail -1 | tee -a "$OUT/end_to_end.txt"
    echo "ensemble wall ($step): $(awk "BEGIN{print $EPOCHREALTIME - $start}") s, $(ls "$ens"/thermo.*.csv | wc -l) thermo files" | tee -a "$OUT/end_to_end.txt"
  done
  for step in fused persistent; do
    echo "one scene alone ($step): $(build-gpu/bin/culsm --step "$step" "$ens/in.0" | grep 'Loop time' | tail -1)" | tee -a "$OUT/end_to_end.txt"
  done
fi

# Mixed precision's error where it is timed: energies against float64 on the same specimen before
# it breaks (thermo every 500 steps, so every batch re-references), the issue's bound 1e-6.
MIXED_ERROR=${MIXED_ERROR-47000:20000 4000000:5000}
[ -n "$MIXED_ERROR" ] && echo "== mixed precision against float64: max relative pe, ke over the run (pre-fracture)"
for spec in $MIXED_ERROR; do
  n=${spec%%:*}
  steps=${spec##*:}
  [ -f "$scenes/in.$n.setup" ] || continue
  for pr in float64 mixed; do
    { cat "$scenes/in.$n.setup"; printf "thermo 500 %s/err.%s.csv\nrun 0.1 %d\n" "$scenes" "$pr" "$steps"; } >"$scenes/in.err"
    build-gpu/bin/culsm --backend cuda --precision "$pr" --quiet "$scenes/in.err"
  done
  python3 - "$scenes/err.float64.csv" "$scenes/err.mixed.csv" "$n" "$steps" <<'PY' | tee -a "$OUT/mixed_error.txt"
import csv, sys
def rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))
a, b = rows(sys.argv[1]), rows(sys.argv[2])
rel = lambda k: max(abs(float(y[k]) - float(x[k])) / max(abs(float(x[k])), 1e-300) for x, y in zip(a[1:], b[1:]))
print(f"{sys.argv[3]} particles, {sys.argv[4]} steps: pe {rel('pe'):.2e}, ke {rel('ke'):.2e}, "
      f"broken {a[-1]['broken']} (float64) {b[-1]['broken']} (mixed)")
PY
done

# Where the step's time goes: Nsight Compute on one launch of the fused step kernel at 4M and 47k
# particles and of the persistent batch at 47k (full section set; the clocks left alone, as the
# device's METHOD.md asks), and the registers and spills of every step kernel. PROFILE=0 skips.
if [ "${PROFILE:-1}" = 1 ] && command -v ncu >/dev/null; then
  echo "== ncu: the step kernels"
  : >"$OUT/ncu.txt"
  cuobjdump --dump-resource-usage build-gpu/bin/culsm 2>/dev/null | grep -A1 -E "fused_kernel|persistent_batch|resident_batch" \
    | sed -n 's/.*Function \([^ ]*\):.*/\1/p; s/^\s*\(REG:.*\)/  \1/p' >>"$OUT/ncu.txt"
  for spec in 4000000:fused_kernel:fused 47000:fused_kernel:fused 47000:persistent_batch:persistent 47000:resident_batch:resident; do
    IFS=: read -r n kernel step <<<"$spec"
    [ -f "$scenes/in.$n.setup" ] || continue
    # thermo every 10 steps: batches of 10, so a persistent kernel is launched often enough to skip 3
    { cat "$scenes/in.$n.setup"; printf "thermo 10 %s/profile.csv\nrun 0.1 100\n" "$scenes"; } >"$scenes/in.profile"
    echo "==== $n particles, $kernel (--step $step)" >>"$OUT/ncu.txt"
    ncu --clock-control none --kernel-name "regex:$kernel" --launch-skip 3 --launch-count 1 --set full \
      build-gpu/bin/culsm --backend cuda --step "$step" --quiet "$scenes/in.profile" >>"$OUT/ncu.txt" 2>&1
  done
  grep -E "^====|Memory Throughput|DRAM Throughput|Duration|Achieved Occupancy|Theoretical Occupancy|Registers Per|L1/TEX Hit|L2 Hit|Warp Cycles Per Issued|Executed Ipc A|Issue Slots Busy" "$OUT/ncu.txt" | head -60
fi

# Fig. 7's GPU column: FIG7=DIR holds the composites as scripts (bench/fig7_scenes.py, carried
# along). Medians of 3 interleaved runs of CuLSM CUDA and CuLSM CPU 1 thread on this machine, as
# rows of bench/results/fig7_gpu.csv (imagemech.studies.fig7.RECORD_COLUMNS): append them there.
if [ -n "${FIG7:-}" ]; then
  echo "== Fig. 7: the paper's composites, 1000 steps with its outputs (CUDA and CPU 1 thread, medians of 3)"
  gpu=$(nvidia-smi --query-gpu=name --format=csv,noheader | head -1)
  cpu=$(lscpu | sed -n 's/^Model name: *//p' | head -1)
  version=$(build-gpu/bin/culsm --version | head -1)
  median() { sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }
  echo "scene,natoms,nbonds,steps,variant,wall_s,loop_s,repeats,device,machine,version,date,source" >"$OUT/fig7_gpu.csv"
  for dir in "$FIG7"/*/; do
    name=$(basename "$dir")
    read -r natoms nbonds steps dirs <"$dir/meta"
    for variant in culsm-cuda culsm-cpu-t1; do : >"$tmp/f7.$variant"; done
    for r in 1 2 3; do
      for variant in culsm-cuda culsm-cpu-t1; do
        run=$tmp/f7run && rm -rf "$run" && cp -r "$dir" "$run" && (cd "$run" && mkdir -p $dirs)
        args="--backend cuda" && [ "$variant" = culsm-cpu-t1 ] && args="--backend cpu --threads 1"
        start=$EPOCHREALTIME
        loop=$(cd "$run" && "$root/build-gpu/bin/culsm" $args in.culsm | sed -n 's/^Loop time of \([0-9.e+-]*\) s.*/\1/p' | tail -1)
        echo "$(awk "BEGIN{print $EPOCHREALTIME - $start}") $loop" >>"$tmp/f7.$variant"
      done
    done
    for variant in culsm-cuda culsm-cpu-t1; do
      device=$gpu && [ "$variant" = culsm-cpu-t1 ] && device=$cpu
      if awk 'NF < 2 {bad = 1} END {exit !bad}' "$tmp/f7.$variant"; then
        echo "$name $variant: a run failed (no Loop time line); no row"
        continue
      fi
      wall=$(cut -d' ' -f1 "$tmp/f7.$variant" | median)
      loop=$(cut -d' ' -f2 "$tmp/f7.$variant" | median)
      echo "$name,$natoms,$nbonds,$steps,$variant,$wall,$loop,3,$device,$(hostname),$version,$(date +%F),recorded" \
        | tee -a "$OUT/fig7_gpu.csv"
    done
  done
fi

