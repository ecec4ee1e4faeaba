#!/usr/bin/env bash
# The service demo (issue 6): starts a design server on its embedded defaults and a simulated
# plant, submits the thesis' cavity example through the CLI and prints the result summary,
# sends the design to the plant and shows plant states arriving, then shuts everything down.
# Everything stays on this machine (UDP on 127.0.0.1), in a private DDS domain.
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
# As deploy/systemd/modeshaperd@.service: a larger glibc per-thread free-block cache (Ipopt).
export GLIBC_TUNABLES=${GLIBC_TUNABLES:-glibc.malloc.tcache_count=64}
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

echo "== submitting a three-link pendulum optimize job (ch. VI, third actuator removed)"
"$CLI" submit schemas/examples/optimize_pendulum_strict_pattern.json --target demo --wait 60 --progress --summary \
  --out "$WORK/optimize_pendulum.result.json"
"$CLI" summary "$WORK/optimize_pendulum.result.json"
# The optimised physical parameters and gains as a design for the nonlinear pendulum plant,
# released from a 3-degree tilt of every link.
/usr/bin/python3 - "$WORK/optimize_pendulum.result.json" schemas/examples/optimize_pendulum_strict_pattern.json \
  "$WORK/pendulum_design.json" <<'PY'
import json, math, sys
result, job, out = (json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3])
model = dict(job["spec"]["model"])
model["parameters"] = result["result"]["best"]["parameters"]
links = model["links"]
tilt = math.radians(3.0)
json.dump({"plant": "nonlinear", "model": model, "initial_state": [0.0] * links + [tilt] * links}, open(out, "w"))
PY

echo "== sending the design to the plant and watching its states"
"$CLI" plant load "$WORK/specify_cavity.result.json" --plant demo-plant --wait 10
"$CLI" plant start --plant demo-plant
"$CLI" watch --plant demo-plant --count 15 --timeout 10
"$CLI" plant stop --plant demo-plant

echo "== the optimised pendulum on the nonlinear plant"
"$CLI" plant load "$WORK/pendulum_design.json" --plant demo-plant --wait 10
"$CLI" plant start --plant demo-plant
"$CLI" watch --plant demo-plant --count 10 --timeout 10
"$CLI" plant stop --plant demo-plant
