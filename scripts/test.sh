#!/usr/bin/env bash
# The whole test suite from a fresh machine: installs what is missing, then format, lint and tests.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
source scripts/env.sh
cargo fmt --all --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo test --workspace --locked
