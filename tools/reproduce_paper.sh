#!/usr/bin/env bash
# Reproduces the evaluation of Slajpah et al. 2014 (section 3; docs/evaluation.md) on simulated
# walks: the paper's three conditions (treadmill 4 km/h, treadmill 6 km/h, the stairs loop) for
# several seeded subjects, each once with a homogeneous magnetic field and once with the field of
# a gait lab (`--field gait_lab`), run through the 7-segment chain with model_ekf and with the
# variants mekf, gravity_ekf, complementary and gyro_integration. Prints a Markdown table: our
# median absolute flexion errors and Pearson r per joint beside the paper's.
# The walks carry the exact IMU mounting (`--exact-description`: ideal conditions, as the paper's
# optically identified mounting); lab-like conditions are bench/calib/lab_conditions.sh.
#
# usage: tools/reproduce_paper.sh            (after building, e.g. cmake --preset release)
# environment (all optional):
#   KINFUSE   the kinfuse executable           (default build/release/bin/kinfuse)
#   OUT       output directory                 (default build/reproduce)
#   SUBJECTS  seeded subjects per condition    (default 3)
#   MINUTES   trial length, minutes            (default 15, as in the paper)
#   JOBS      parallel jobs                    (default: all cores)
#   FIELDS    magnetic fields                  (default "homogeneous gait_lab")
#   REPORT    1 = also write OUT/compare/report.html (large with many trials; default 0)
#   SCORE_SKIP seconds left out of every score at the start of each trial (default 0, as the
#             paper; compare --score-skip)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
KINFUSE=${KINFUSE:-$here/build/release/bin/kinfuse}
OUT=${OUT:-$here/build/reproduce}
SUBJECTS=${SUBJECTS:-3}
MINUTES=${MINUTES:-15}
JOBS=${JOBS:-$(nproc)}
FIELDS=${FIELDS:-homogeneous gait_lab}
REPORT=${REPORT:-0}
SCORE_SKIP=${SCORE_SKIP:-0}
config=$here/configs/lower_body_7.yaml

if [[ ! -x $KINFUSE ]]; then
  echo "reproduce_paper: $KINFUSE not found; build first (cmake --preset release &&" \
       "cmake --build --preset release) or set KINFUSE" >&2
  exit 2
fi

# Subjects: the paper's five males, 1.79 +- 0.07 m, 78 +- 8 kg; subject s uses seed s.
heights=(1.79 1.72 1.86 1.76 1.83 1.81 1.74 1.85)
masses=(78 70 86 74 82 80 72 84)

sim=$OUT/sim
mkdir -p "$sim"
jobs_file=$OUT/simulate.jobs
: >"$jobs_file"
for field in $FIELDS; do
  for cond in treadmill_4kmh treadmill_6kmh stairs_loop; do
    for ((s = 1; s <= SUBJECTS; s++)); do
      trial=${cond}_${field}_s$s
      case $cond in
        treadmill_4kmh) args="--condition treadmill --speed-kmh 4" ;;
        treadmill_6kmh) args="--condition treadmill --speed-kmh 6" ;;
        stairs_loop) args="--condition stairs_loop" ;;
      esac
      i=$(((s - 1) % ${#heights[@]}))
      [[ -f $sim/$trial.csv ]] && continue
      echo "$KINFUSE simulate $args --field $field --seed $s --minutes $MINUTES --exact-description" \
           "--height ${heights[$i]} --mass ${masses[$i]} --trial $trial --quiet --out $sim" \
           >>"$jobs_file"
    done
  done
done
echo "reproduce_paper: simulating $(wc -l <"$jobs_file") trials of $MINUTES min ($JOBS jobs)" >&2
if ! xargs -P "$JOBS" -I{} sh -c '{}' <"$jobs_file"; then
  echo "reproduce_paper: WARNING: some simulations failed (messages above); their" \
       "conditions are missing from the table" >&2
fi

recordings=()
for field in $FIELDS; do
  for cond in treadmill_4kmh treadmill_6kmh stairs_loop; do
    for ((s = 1; s <= SUBJECTS; s++)); do
      csv=$sim/${cond}_${field}_s$s.csv
      if [[ -f $csv ]]; then
        recordings+=(--recording "$csv")
      else
        echo "reproduce_paper: WARNING: $csv missing (simulation failed), left out" >&2
      fi
    done
  done
done

report=(--no-report)
[[ $REPORT == 1 ]] && report=()
echo "reproduce_paper: comparing 5 variants on $((${#recordings[@]} / 2)) recordings" >&2
"$KINFUSE" compare --jobs "$JOBS" "${report[@]}" --score-skip "$SCORE_SKIP" \
  --title "kinfuse: reproduction of Slajpah et al. 2014, section 3" \
  --variant "model_ekf=$config" \
  --variant "mekf=$config,*.filter=mekf" \
  --variant "gravity_ekf=$config,*.filter=gravity_ekf" \
  --variant "complementary=$config,*.filter=complementary" \
  --variant "gyro_integration=$config,*.filter=gyro_integration" \
  "${recordings[@]}" --out "$OUT/compare" --markdown "$OUT/compare/summary.md" >"$OUT/compare.log"

# The table: our values (the paper's in parentheses), per condition and field.
awk '/^Whole-trial median/{on=1} on' "$OUT/compare/summary.md" | tee "$OUT/paper_table.md"
echo >&2
echo "reproduce_paper: tables in $OUT/paper_table.md, tidy metrics in $OUT/compare/metrics.csv" >&2
