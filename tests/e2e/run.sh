#!/usr/bin/env bash
# End-to-end tests of the design service (issue 6): builds what they need, then runs real
# servers, plants and CLI clients on loopback in a private DDS domain. Bounded: each test has
# its own timeouts and the whole run is capped. Usage: tests/e2e/run.sh [TEST_NAME_SUBSTRING...]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BUILD="${MODESHAPER_BUILD:-$ROOT/build-service}"
if [ ! -f "$BUILD/build.ninja" ]; then
  cmake -S "$ROOT" -B "$BUILD" -G Ninja -DMODESHAPER_WERROR=ON -DMODESHAPER_BUILD_BENCHMARKS=OFF >/dev/null
fi
ninja -C "$BUILD" -j2 modeshaper_cli modeshaper_plant modeshaper_bus modeshaper_c >/dev/null
MODESHAPER_LIB_DIR="$BUILD/engine" MODESHAPER_BUS_LIB_DIR="$BUILD/service/bus" \
  cargo build -j2 --release -p modeshaperd --manifest-path "$ROOT/Cargo.toml" 2>/dev/null
# The Cyclone DDS interoperability client: a project of its own (the main build never needs
# Cyclone); skipped, and its test reports so, when Cyclone DDS is not installed.
if cmake -S "$ROOT/tests/e2e/cyclone" -B "$BUILD/tests/e2e-cyclone" -G Ninja >/dev/null 2>&1; then
  ninja -C "$BUILD/tests/e2e-cyclone" >/dev/null
fi
export MODESHAPER_BUILD="$BUILD"
exec timeout --kill-after=10 900 /usr/bin/python3 "$ROOT/tests/e2e/test_service.py" "$@"
