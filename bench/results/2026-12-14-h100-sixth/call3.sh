#!/usr/bin/env bash
set -uo pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader > "$OUT/machine.txt"; gcc --version | head -1 >> "$OUT/machine.txt"
cmake -S . -B build-gpu -DCULSM_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DBUILD_TESTING=OFF >/tmp/b.log 2>&1 \
  && cmake --build build-gpu -j16 --target culsm >>/tmp/b.log 2>&1 || { tail -30 /tmp/b.log; exit 1; }
echo built; date
timeout 230 python3 -u .gl/acc/diag.py "$OUT" build-gpu/bin/culsm homogeneous bone composite 2>&1 | tail -5
tail -5 "$OUT/acc.log"; grep -c " ok " "$OUT/acc.log"; grep FAIL "$OUT/acc.log" | head -3
