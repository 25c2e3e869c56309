#!/usr/bin/env bash
# Same-day speed comparison with the authors' code: alternates `bkind3d bench --preset paper`
# and tools/authors_bench.py (their code, unchanged, on the CPU) at 256 px / 64^3 / batch 1
# (the paper's Rat7M setting) and at 128 px / 32^3 / batch 2 (their V2V needs more than one
# value per channel at its 1^3 level), J = 15, 4 views, 2 threads; one JSON line per run.
#
#   tools/authors_bench.sh AUTHORS_CHECKOUT [ROUNDS]
#
# AUTHORS_CHECKOUT is a work tree of github.com/neuroethology/BKinD-3D (their commit cd8a4e6
# was measured). Their code needs the full PyTorch 2.11 wheel (its CUDA libraries load even
# on the CPU), torchvision, piq 0.7 (their ssim breaks on 0.8), toml and OpenCV: the script
# installs them once into target/authors-venv from PyPI (about 5 GB). Run it with nothing
# else on the machine.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
AUTHORS=${1:?usage: tools/authors_bench.sh AUTHORS_CHECKOUT [ROUNDS]}
ROUNDS=${2:-2}
VENV=target/authors-venv
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import torch, piq, toml, cv2" 2>/dev/null; then
    python3 -m venv "$VENV"
    "$VENV/bin/python" -m pip install --quiet --no-cache-dir torch==2.11.0 torchvision==0.26.0 piq==0.7.0 toml opencv-python-headless
fi
cargo build --release --locked --bin bkind3d
# One OpenMP wait policy for both (bkind3d's own default; alone, both policies measure alike).
export OMP_NUM_THREADS=2 MKL_NUM_THREADS=2 OMP_WAIT_POLICY=PASSIVE
BIN=target/release/bkind3d
OUT=$(mktemp -d)
trap 'rm -r "$OUT"' EXIT
for round in $(seq "$ROUNDS"); do
    for config in "256 64 1" "128 32 2"; do
        set -- $config
        "$BIN" bench --preset paper --threads 2 --steps 2 --batch "$3" --inference-batch "$3" \
            --set model.input_size="$1" --set model.volume_side="$2" --json "$OUT/ours.json" >&2
        echo "{\"code\": \"ours\", \"round\": $round, \"results\": $(cat "$OUT/ours.json")}"
        "$VENV/bin/python" -W ignore tools/authors_bench.py --authors "$AUTHORS" --size "$1" --volume "$2" \
            --batch "$3" --threads 2 --steps 2
    done
done
