#!/usr/bin/env bash
# The main job from a fresh machine: installs what is missing, builds, runs `bkind3d demo`.
# Extra arguments go to `bkind3d demo` (e.g. scripts/demo.sh --quick).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
source scripts/env.sh
cargo build --release --locked -p bkind3d
exec target/release/bkind3d demo "$@"
