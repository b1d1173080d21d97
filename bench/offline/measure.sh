#!/usr/bin/env bash
# Cost of offline and fixed-lag estimation against the causal run, on the shipped 7-segment
# chain (configs/lower_body_7.yaml) and simulated walks at 100 Hz: `kinfuse run` of the same
# recording file causally, with --offline and with --lag L, interleaved (causal, offline,
# fixed-lag, then the next round in another order) so that a busy machine slows every mode
# alike. Prints one row per walk length:
#   wall time of the causal run (median of the rounds, s) and of the two others as ratios to it;
#   peak resident memory of each (max RSS, /usr/bin/time -v, MB) and its growth per minute of
#   recording between the shortest and the longest walk (linear growth: the same slope).
# The times are of the whole command (reading the CSV, estimating, writing the three outputs),
# as a user sees them.
#
# usage: bench/offline/measure.sh [BUILD_DIR] [MINUTES...]   (default build/release, 5 10 15)
# environment: ROUNDS=3 (rounds per length), LAG=0.2 (fixed-lag window, s),
#   CONFIG=configs/lower_body_7.yaml, CPU= (pin every run with taskset -c CPU)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:-$here/build/release}
shift || true
lengths=("$@")
((${#lengths[@]})) || lengths=(5 10 15)
rounds=${ROUNDS:-3}
lag=${LAG:-0.2}
config=${CONFIG:-$here/configs/lower_body_7.yaml}
kinfuse=$build/bin/kinfuse
[[ -x $kinfuse ]] || { echo "measure: $kinfuse not found (build the target kinfuse)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "measure: /usr/bin/time not found (apt-get install time)" >&2; exit 2; }
pin=()
if [[ -n "${CPU:-}" ]]; then pin=(taskset -c "$CPU"); fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

modes=(causal offline fixed_lag)
flags_of() {
  case $1 in
    causal) ;;
    offline) echo --offline ;;
    fixed_lag) echo --lag "$lag" ;;
  esac
}

# One run: appends "wall_s max_rss_kB" to $work/<minutes>_<mode>.txt.
run_one() {
  local minutes=$1 mode=$2 csv=$3
  # shellcheck disable=SC2046
  "${pin[@]}" /usr/bin/time -f "%e %M" -o "$work/time.txt" "$kinfuse" run -q --config "$config" \
    --recording "$csv" --out "$work/out_$mode" $(flags_of "$mode") >"$work/run.log" 2>&1 ||
    { echo "measure: kinfuse run ($mode, $minutes min) failed:" >&2; cat "$work/run.log" >&2; exit 1; }
  cat "$work/time.txt" >>"$work/${minutes}_$mode.txt"
}

median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

for minutes in "${lengths[@]}"; do
  echo "measure: simulating a $minutes-minute walk" >&2
  "$kinfuse" simulate --minutes "$minutes" --seed 1 --trial "walk_$minutes" --quiet --out "$work" \
    >/dev/null
  csv=$work/walk_$minutes.csv
  for ((r = 0; r < rounds; r++)); do
    echo "measure: $minutes min, round $((r + 1)) of $rounds" >&2
    # Rotate the order each round (causal first, then offline first, ...).
    for ((k = 0; k < ${#modes[@]}; k++)); do
      run_one "$minutes" "${modes[$(((k + r) % ${#modes[@]}))]}" "$csv"
    done
  done
  rm -f "$csv"
done

printf '\n7-segment chain (%s), walks at 100 Hz, %s rounds, fixed lag %s s; %s cores, load %s\n\n' \
  "$(basename "$config")" "$rounds" "$lag" "$(nproc)" "$(cut -d' ' -f1-3 /proc/loadavg)"
echo "| walk | causal wall | offline / causal | fixed-lag / causal | causal peak | offline peak | fixed-lag peak |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
declare -A wall mem
for minutes in "${lengths[@]}"; do
  for mode in "${modes[@]}"; do
    wall[$minutes,$mode]=$(cut -d' ' -f1 "$work/${minutes}_$mode.txt" | median)
    mem[$minutes,$mode]=$(cut -d' ' -f2 "$work/${minutes}_$mode.txt" | sort -g | tail -1)
  done
  awk -v m="$minutes" -v c="${wall[$minutes,causal]}" -v o="${wall[$minutes,offline]}" \
    -v f="${wall[$minutes,fixed_lag]}" -v mc="${mem[$minutes,causal]}" \
    -v mo="${mem[$minutes,offline]}" -v mf="${mem[$minutes,fixed_lag]}" \
    'BEGIN { printf "| %s min | %.2f s | %.2f | %.2f | %.0f MB | %.0f MB | %.0f MB |\n",
             m, c, o / c, f / c, mc / 1024, mo / 1024, mf / 1024 }'
done
if ((${#lengths[@]} >= 2)); then
  a=${lengths[0]}
  b=${lengths[-1]}
  echo
  for mode in "${modes[@]}"; do
    awk -v a="$a" -v b="$b" -v ma="${mem[$a,$mode]}" -v mb="${mem[$b,$mode]}" -v mode="$mode" \
      'BEGIN { printf "%s: peak memory grows by %.2f MB per minute of recording (%s to %s min)\n",
               mode, (mb - ma) / 1024 / (b - a), a, b }'
  done
fi
