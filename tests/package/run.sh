#!/usr/bin/env bash
# Installs the engine from BUILD_DIR into a temporary prefix, builds a consumer project with
# find_package(modeshaper) against it, and runs it (C++ API and C ABI).
set -euo pipefail
BUILD_DIR=$1
HERE=$(cd "$(dirname "$0")" && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cmake --install "$BUILD_DIR/engine" --prefix "$WORK/prefix" > "$WORK/install.log"
cmake -S "$HERE/consumer" -B "$WORK/build" -G Ninja -DCMAKE_PREFIX_PATH="$WORK/prefix" > "$WORK/configure.log" \
  || { cat "$WORK/configure.log"; exit 1; }
cmake --build "$WORK/build" > "$WORK/build.log" || { cat "$WORK/build.log"; exit 1; }
"$WORK/build/consumer"
LD_LIBRARY_PATH="$WORK/prefix/lib:$WORK/prefix/lib/x86_64-linux-gnu" "$WORK/build/consumer_c"
