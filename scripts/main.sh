#!/usr/bin/env bash
# The main job on a fresh machine: install, build, then run the thesis' cavity example
# (ch. IV: six cavities, 30 % duty square-wave travelling wave, period 3 pi, three harmonics,
# zeta = 0.001) through the CLI and show its result summary.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
bash scripts/build.sh
mkdir -p out
"$BUILD_DIR/clients/cli/modeshaper" run schemas/examples/specify_cavity.json --out out/specify_cavity.result.json
"$BUILD_DIR/clients/cli/modeshaper" summary out/specify_cavity.result.json
"$BUILD_DIR/clients/cli/modeshaper" report out/specify_cavity.result.json --out out/report \
  --job schemas/examples/specify_cavity.json
echo "full result: out/specify_cavity.result.json"
