#!/usr/bin/env bash
# The service demo (issue 6): starts a design server on its embedded defaults and a simulated
# plant, submits the thesis' cavity example through the CLI and prints the result summary,
# sends the design to the plant and shows plant states arriving, then shuts everything down.
# Everything stays on this machine (shared memory, UDP on 127.0.0.1), in a private DDS domain.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD=${BUILD_DIR:-build-service}
if [ ! -f "$BUILD/build.ninja" ]; then
  cmake -S . -B "$BUILD" -G Ninja -DMODESHAPER_BUILD_BENCHMARKS=OFF >/dev/null
fi
ninja -C "$BUILD" -j2 modeshaper_cli modeshaper_plant modeshaper_bus modeshaper_c >/dev/null
MODESHAPER_LIB_DIR="$ROOT/$BUILD/engine" MODESHAPER_BUS_LIB_DIR="$ROOT/$BUILD/service/bus" \
  cargo build -j2 --release -q -p modeshaperd
CLI="$BUILD/clients/cli/modeshaper"
WORK=$(mktemp -d /tmp/modeshaper-demo.XXXXXX)
export MODESHAPER_DDS_DOMAIN=${MODESHAPER_DDS_DOMAIN:-$((20 + $$ % 80))}
PIDS=()
cleanup() {
  for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${PIDS[@]}"; do wait "$pid" 2>/dev/null || true; done
  echo "demo: stopped; logs and results in $WORK"
}
trap cleanup EXIT

echo "== starting modeshaperd (domain $MODESHAPER_DDS_DOMAIN) and the plant"
target/release/modeshaperd --server-id demo --store "$WORK/jobs.db" --http 127.0.0.1:0 \
  2>"$WORK/modeshaperd.log" &
PIDS+=($!)
"$BUILD/service/plant/modeshaper-plant" --plant-id demo-plant --rate 100 2>"$WORK/plant.log" &
PIDS+=($!)
"$CLI" servers --wait 2

echo "== submitting the cavity example (ch. IV) to the server"
"$CLI" submit schemas/examples/specify_cavity.json --target demo --wait 10 --progress --summary \
  --out "$WORK/specify_cavity.result.json"
"$CLI" summary "$WORK/specify_cavity.result.json"

# == pendulum optimize job: when the `optimize` kind exists, submit the three-link pendulum
# == example here the same way and load its design into the plant (--plant nonlinear shows the
# == linear design on the nonlinear pendulum). Not available yet.

echo "== sending the design to the plant and watching its states"
"$CLI" plant load "$WORK/specify_cavity.result.json" --plant demo-plant --wait 10
"$CLI" plant start --plant demo-plant
"$CLI" watch --plant demo-plant --count 15 --timeout 10
"$CLI" plant stop --plant demo-plant
