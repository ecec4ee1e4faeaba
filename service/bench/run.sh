#!/usr/bin/env bash
# The service benchmark (issue 6; docs/benchmarks.md, "service"): starts a private modeshaperd
# and a 1 kHz plant in a DDS domain of their own, runs service_bench (bare Fast DDS pair, small
# jobs through the server, then plant state as received), prints its JSON and the machine's
# load, and cleans up. Usage: service/bench/run.sh [service_bench options...]
#   PLANT_SECONDS      how long the plant stream is recorded (default 10)
#   MODESHAPER_BUILD   CMake build tree (default build-service), with service_bench and the plant
#   MODESHAPERD        server binary (default $CARGO_TARGET_DIR or target, then release/modeshaperd)
#   BENCH_WORKERS      server workers (default 2)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BUILD="${MODESHAPER_BUILD:-$ROOT/build-service}"
SERVER="${MODESHAPERD:-${CARGO_TARGET_DIR:-$ROOT/target}/release/modeshaperd}"
BENCH="$BUILD/service/service_bench"
PLANT="$BUILD/service/plant/modeshaper-plant"
for f in "$SERVER" "$BENCH" "$PLANT"; do
  [ -x "$f" ] || { echo "run.sh: $f is missing (build modeshaperd, service_bench, modeshaper_plant)" >&2; exit 2; }
done
DIR="$(mktemp -d /tmp/modeshaper-bench-XXXXXX)"
export MODESHAPER_DDS_DOMAIN="${MODESHAPER_DDS_DOMAIN:-$((200 + $$ % 30))}"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  # Bounded: modeshaperd used to hang on SIGTERM after long runs (Fast DDS participant
  # deletion; it now exits at most 5 s after its drain, docs/service.md); should it still not
  # exit, it is reported and killed after 20 s.
  for _ in $(seq 100); do
    alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ $alive -eq 0 ] && break
    sleep 0.2
  done
  for p in "${pids[@]}"; do
    if kill -0 "$p" 2>/dev/null; then
      echo "run.sh: pid $p ($(tr '\0' ' ' < /proc/$p/cmdline | cut -c1-60)) did not exit 20 s after SIGTERM; killed" >&2
      kill -9 "$p" 2>/dev/null || true
    fi
  done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  fastdds shm clean >/dev/null 2>&1 || true
  rm -rf "$DIR"
}
trap cleanup EXIT
trap "exit 143" TERM INT

cat > "$DIR/design.json" <<'EOF'
{"system": {"a": {"rows": 2, "cols": 2, "data": [0.0, 1.0, -4.0, -0.2]},
            "b": {"rows": 2, "cols": 1, "data": [0.0, 1.0]}},
 "forcing": [{"omega": 1.0, "amplitude": [1.0]}]}
EOF
"$SERVER" --server-id bench --store "$DIR/bench.db" --http off --workers "${BENCH_WORKERS:-2}" \
  --log warn 2>"$DIR/server.log" &
server_pid=$!
pids+=($server_pid)
sleep 1
echo "machine: $(nproc) CPUs, $(uname -sr), load average before: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
# Request/reply first, with no plant running; then the plant alone (its 1 kHz loop would
# otherwise compete with the server for the two CPUs and blur both figures).
rc=0
"$BENCH" --server bench --server-pid "$server_pid" "$@" > "$DIR/bench.json" || rc=$?
"$PLANT" --plant-id bench-plant --rate 1000 --design "$DIR/design.json" --start \
  --jitter-report "$DIR/plant_jitter.json" 2>"$DIR/plant.log" &
plant_pid=$!
pids+=($plant_pid)
"$BENCH" watch bench-plant 1000 "${PLANT_SECONDS:-10}" > "$DIR/watch.json" || rc=$?
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
# The plant's own view of its schedule (publisher side), beside what the subscriber saw.
kill -TERM "$plant_pid"
wait "$plant_pid" || true
/usr/bin/python3 - "$DIR/bench.json" "$DIR/watch.json" "$DIR/plant_jitter.json" <<'EOF'
import json, sys
doc = json.load(open(sys.argv[1]))
doc["plant_state"] = json.load(open(sys.argv[2]))["plant_state"]
try:
    pub = json.load(open(sys.argv[3]))
    doc["plant_state"]["publisher_side_ns"] = {"lateness": pub["lateness_ns"], "interval": pub["interval_ns"]}
except (OSError, ValueError, KeyError):
    pass
print(json.dumps(doc, indent=2))
EOF
exit $rc
