#!/usr/bin/env bash
# The README's main command: installs what is missing, builds kinfuse (release), simulates a
# short treadmill walk with exact ground truth, runs it through the paper's 7-segment chain with
# the paper's filter and two alternatives, and writes the comparison report.
#
# usage: tools/demo.sh [OUT_DIR]      (default out/demo)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
out=${1:-out/demo}
tools/install-deps.sh
export CCACHE_BASEDIR="$here"
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target kinfuse_runtime
kinfuse=build/release/bin/kinfuse
mkdir -p "$out"

echo "== plugins"
"$kinfuse" plugins
echo "== simulate: 2 minutes of treadmill walking at 4 km/h, gait-lab magnetic field"
"$kinfuse" simulate --condition treadmill --speed-kmh 4 --minutes 2 --seed 1 --field gait_lab \
  --trial treadmill_4kmh_gaitlab_demo --out "$out/sim"
echo "== run: the 7-segment chain with model_ekf"
"$kinfuse" run --config configs/lower_body_7.yaml \
  --recording "$out/sim/treadmill_4kmh_gaitlab_demo.csv" --out "$out/run/model_ekf"
echo "== compare: model_ekf, mekf and gravity_ekf against the ground truth"
"$kinfuse" compare \
  --variant model_ekf=configs/lower_body_7.yaml \
  --variant mekf=configs/lower_body_7.yaml,*.filter=mekf \
  --variant gravity_ekf=configs/lower_body_7.yaml,*.filter=gravity_ekf \
  --recording "$out/sim/treadmill_4kmh_gaitlab_demo.csv" --out "$out/compare"
echo
echo "estimates: $out/run/model_ekf_estimates.csv (.mot, .sto beside it)"
echo "report:    $out/compare/report.html"
