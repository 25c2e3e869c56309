#!/usr/bin/env bash
# GPU check, for a machine with an NVIDIA GPU and PyTorch 2.11 in python3: builds bkind3d with
# --features cuda against that PyTorch's libtorch, synthesizes a small 256 px rodent benchmark,
# trains 50 steps of the `paper` preset on CUDA and prints the median step time and the peak
# GPU memory, then `bkind3d bench` on CUDA (step time and GFLOP/s of cpu-small and paper).
# Fails loudly when CUDA is not usable (e.g. libtorch_cuda not linked).
# Usage: scripts/gpu-check.sh [STEPS]   (default 50; work folder: $BKIND3D_GPU_DIR or /tmp)
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=${1:-50}
WORK=${BKIND3D_GPU_DIR:-/tmp}/bkind3d-gpu-check

LIBTORCH=$(python3 -c 'import os, torch; print(os.path.dirname(torch.__file__))')
export LIBTORCH
export LD_LIBRARY_PATH="$LIBTORCH/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
python3 -c 'import torch; print("python torch", torch.__version__, "cuda", torch.version.cuda, "gpu", torch.cuda.get_device_name(0))'

cargo build --release --locked -p bkind3d --features cuda
BIN=target/release/bkind3d

rm -rf "$WORK"
mkdir -p "$WORK"
"$BIN" synth --preset rodent --sessions 2 --frames 120 --cameras 4 --size 256x256 --out "$WORK/data"

nvidia-smi --query-gpu=memory.used --format=csv,noheader,nounits -lms 200 > "$WORK/gpu-memory.txt" &
SAMPLER=$!
trap 'kill $SAMPLER 2>/dev/null || true' EXIT
START=$(date +%s)
"$BIN" train --data "$WORK/data" --preset paper --device cuda --steps "$STEPS" \
    --set train.checkpoint_every="$STEPS" --out "$WORK/run"
END=$(date +%s)
kill $SAMPLER 2>/dev/null || true

python3 - "$WORK" "$STEPS" "$START" "$END" <<'EOF'
import json, statistics, sys
work, steps, start, end = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
records = [json.loads(line) for line in open(f"{work}/run/metrics.jsonl")]
seconds = [r["seconds"] for r in records[1:]]  # the first step pays for CUDA warm-up
memory = [int(v) for v in open(f"{work}/gpu-memory.txt").read().split() if v.strip().isdigit()]
print(f"paper preset, {steps} steps on CUDA: median step {statistics.median(seconds):.3f} s "
      f"(first {records[0]['seconds']:.2f} s), {steps / (end - start):.2f} steps/s wall incl. start-up")
print(f"peak GPU memory used (nvidia-smi, whole device): {max(memory) if memory else 'n/a'} MiB")
print(f"final loss {records[-1]['total']:.4f}, first {records[0]['total']:.4f}")
EOF
"$BIN" bench --device cuda --preset cpu-small --preset paper --steps 10
