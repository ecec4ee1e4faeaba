#!/usr/bin/env bash
# The main job on a fresh machine: install, build, then
#  1. run the thesis' cavity example (ch. IV: six cavities, 30 % duty square-wave travelling
#     wave, period 3 pi, three harmonics, zeta = 0.001) in-process through the CLI, show its
#     summary and write its report (figures + HTML page);
#  2. start the design server on its embedded defaults and the simulated plant, submit the
#     cavity example and a three-link pendulum optimize job through the CLI, send the designs
#     to the plant and show plant states arriving (scripts/demo.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
export BUILD_DIR=${BUILD_DIR:-build}
bash scripts/build.sh
mkdir -p out
CLI="$BUILD_DIR/clients/cli/modeshaper"
"$CLI" run schemas/examples/specify_cavity.json --out out/specify_cavity.result.json
"$CLI" summary out/specify_cavity.result.json
"$CLI" report out/specify_cavity.result.json --out out/report --job schemas/examples/specify_cavity.json
echo "full result: out/specify_cavity.result.json"
bash scripts/demo.sh
echo "report of the cavity example: out/report/index.html"
