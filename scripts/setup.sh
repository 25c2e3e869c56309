#!/usr/bin/env bash
# Installs what bkind3d needs on a fresh Debian machine (idempotent, quick when done already):
# libtorch 2.11 from the PyPI torch wheel into .venv, Debian's ffmpeg and libhdf5-dev (the h36m
# layout's HDF5 reader) and chromium (the report test).
set -euo pipefail
cd "$(dirname "$0")/.."

TORCH_VERSION=2.11.0
TORCH_VERSION_FILE=$(ls .venv/lib/python3*/site-packages/torch/version.py 2>/dev/null || true)
if ! grep -q "^__version__ = '$TORCH_VERSION" "$TORCH_VERSION_FILE" 2>/dev/null; then
    echo "setup: installing libtorch $TORCH_VERSION (PyPI torch wheel, ~1.2 GB) into .venv"
    python3 -m venv .venv
    # --no-deps: the CPU build needs only the wheel's libraries plus the CUDA runtime stubs they link.
    .venv/bin/pip install --quiet --no-cache-dir --no-deps "torch==$TORCH_VERSION" nvidia-cuda-runtime nvidia-cuda-cupti
fi

SUDO=""
[ "$(id -u)" = 0 ] || SUDO=sudo
if ! command -v ffmpeg >/dev/null 2>&1 || ! dpkg -s libhdf5-dev >/dev/null 2>&1; then
    echo "setup: installing ffmpeg and libhdf5-dev (Debian)"
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq ffmpeg libhdf5-dev >/dev/null
fi
# chromium renders the report page in its test; without it that test is skipped, saying so.
if ! command -v chromium >/dev/null 2>&1; then
    echo "setup: installing chromium (Debian), for the report's browser test"
    { $SUDO apt-get update -qq && $SUDO apt-get install -y -qq chromium >/dev/null; } \
        || echo "setup: chromium could not be installed; the browser test will be skipped"
fi

source scripts/env.sh
