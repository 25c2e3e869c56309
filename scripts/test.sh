#!/usr/bin/env bash
# The whole test suite from a fresh machine: installs what is missing, then format, lint and tests.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
source scripts/env.sh
# A whole-suite run gains nothing from the incremental cache, which costs disk; say how much is free
# so that a full disk shows as one.
export CARGO_INCREMENTAL=0
echo "test: $(df -h --output=avail . | tail -n 1 | tr -d ' ') free on $(df --output=target . | tail -n 1)"
cargo fmt --all --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo test --workspace --locked
