#!/usr/bin/env bash
# The README's main command: installs what is missing, builds kinfuse (release), simulates a
# short treadmill walk with exact ground truth and a strap-on (unknown) IMU mounting, calibrates
# the mounting from the recording, runs it through the 7-segment chain, and compares the default
# settings, the paper's formulation and mekf in the report.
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
echo "== simulate: 2 minutes of treadmill walking at 4 km/h, gait-lab magnetic field, IMUs strapped"
echo "   on 10 deg off their nominal mounting and 3 cm off their nominal place (nominal description)"
trial=treadmill_4kmh_gaitlab_demo
"$kinfuse" simulate --condition treadmill --speed-kmh 4 --minutes 2 --seed 1 --field gait_lab \
  --mount-error-deg 10 --lever-arm-error-cm 3 --trial "$trial" --out "$out/sim"
echo "== calibrate: IMU mounting and lever arms from the standing start and the walk"
"$kinfuse" calibrate --config configs/lower_body_7.yaml --recording "$out/sim/$trial.csv" \
  --out "$out/sim/${trial}_cal.yaml"
echo "== run: the 7-segment chain with the calibration"
"$kinfuse" run --config configs/lower_body_7.yaml --recording "$out/sim/$trial.csv" \
  --description "$out/sim/${trial}_cal.yaml" --out "$out/run/lower_body_7"
echo "== compare: default chain settings, the paper's formulation and mekf against the ground truth"
"$kinfuse" compare \
  --variant default=configs/lower_body_7.yaml \
  --variant paper=configs/lower_body_7_paper.yaml \
  --variant mekf=configs/lower_body_7.yaml,*.filter=mekf \
  --recording "$out/sim/$trial.csv,description=$out/sim/${trial}_cal.yaml" --out "$out/compare"
echo
echo "calibration: $out/sim/${trial}_cal.yaml"
echo "estimates:   $out/run/lower_body_7_estimates.csv (.mot, .sto, _events.csv beside it)"
echo "report:      $out/compare/report.html"
