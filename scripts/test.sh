#!/usr/bin/env bash
# Installs, builds and runs every test: the C++ suites and cross-component tests (ctest),
# the Rust workspace (cargo test) and the end-to-end service tests. Exits non-zero if anything
# fails.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}
export PATH="$HOME/.cargo/bin:$PATH"

bash scripts/build.sh
status=0
ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 1200 -j "$JOBS" || status=1
MODESHAPER_LIB_DIR="$PWD/$BUILD_DIR/engine" MODESHAPER_BUS_LIB_DIR="$PWD/$BUILD_DIR/service/bus" \
  cargo test --release --workspace --locked -j "$JOBS" || status=1
# End-to-end tests of the DDS service: real servers, plants and CLI clients on loopback.
MODESHAPER_BUILD="$PWD/$BUILD_DIR" bash tests/e2e/run.sh || status=1
exit $status
