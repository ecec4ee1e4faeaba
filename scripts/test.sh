#!/usr/bin/env bash
# Installs, builds and runs every test: the C++ suites and cross-component tests (ctest),
# the Rust workspace (cargo test). Exits non-zero if anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}
export PATH="$HOME/.cargo/bin:$PATH"

bash scripts/build.sh
status=0
ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 1200 -j "$JOBS" || status=1
MODESHAPER_LIB_DIR="$PWD/$BUILD_DIR/engine" cargo test --release --workspace --locked -j "$JOBS" || status=1
exit $status
