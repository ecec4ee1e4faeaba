#!/usr/bin/env bash
# Installs the Debian dependencies (idempotent) and builds everything: the C++ engine, CLI,
# tests and benchmarks with CMake, then the Rust workspace with cargo.
# Environment: BUILD_DIR (default build), JOBS (default: number of cores).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}
export PATH="$HOME/.cargo/bin:$PATH"

bash deploy/install-deps.sh
werror=OFF
if [ "${CI:-}" = "true" ]; then werror=ON; fi
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DMODESHAPER_WERROR=$werror
cmake --build "$BUILD_DIR" -j "$JOBS"
MODESHAPER_LIB_DIR="$PWD/$BUILD_DIR/engine" MODESHAPER_BUS_LIB_DIR="$PWD/$BUILD_DIR/service/bus" \
  cargo build --release --workspace --locked -j "$JOBS"
