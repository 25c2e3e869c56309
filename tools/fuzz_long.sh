#!/usr/bin/env bash
# The parser fuzz targets run long: PROPTEST_CASES inputs per property (default 100000, CI
# runs 256), release build, one target after another; prints each target's wall time.
# Usage: tools/fuzz_long.sh [CASES]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
export PROPTEST_CASES=${1:-100000}
for target in geometry:fuzz_calibration geometry:fuzz_matv5 synth:fuzz_dataset_toml \
    pose:fuzz_pose_csv pose:fuzz_split_skeleton model:fuzz_checkpoint_json; do
    crate=bkind3d-${target%%:*}
    test=${target#*:}
    start=$(date +%s)
    cargo test --release --locked -p "$crate" --test "$test" -- --quiet
    echo "fuzz: $test, $PROPTEST_CASES cases per property, $(( $(date +%s) - start )) s"
done
