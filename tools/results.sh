#!/usr/bin/env bash
# The project's results table: runs a fixed set of cases and writes docs/results.md with the
# commit, the date and the machine it ran on.
#   - simulated walks (`kinfuse simulate`), ideal (the exact mounting in the description) and
#     lab-like (IMUs strapped on 10 deg and 3 cm off the nominal description, gait-lab field,
#     `kinfuse calibrate` on each walk, with and without soft-tissue artefacts), scored with
#     `kinfuse compare` for the shipped chains;
#   - the single-IMU BROAD trials and the DIODEM arm from ../shared/data (skipped if missing);
#   - cost: the filter and chain benchmarks (Google Benchmark, median CPU time) and one compare
#     job's peak memory (/usr/bin/time -v), causal and offline, and the offline job's wall time
#     as a ratio to the causal one's.
#   The default chain and the single-IMU `vqf` are scored causally (what live use gets) and
#   offline (`mode=offline`, docs/offline.md) side by side: variants NAME and NAME_offline.
#
# usage: tools/results.sh          the full set (a few minutes on 2 cores); writes docs/results.md
#                                  and the headline block of README.md
#        tools/results.sh --ci     a small subset (1-minute walks, one BROAD trial, no
#                                  benchmarks) that checks the script works; writes only
#                                  OUT/results.md
# environment (optional): KINFUSE (default build/release/bin/kinfuse), BIN (the benchmarks'
#   directory, default: KINFUSE's), OUT (default build/results or build/results-ci),
#   MINUTES (length of the simulated walks, default 5; 1 with --ci), JOBS (default nproc),
#   KINFUSE_SHARED_DIR (default ../shared)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ci=0
case ${1:-} in
  --ci) ci=1 ;;
  "") ;;
  *) echo "usage: tools/results.sh [--ci]" >&2; exit 2 ;;
esac
KINFUSE=${KINFUSE:-$here/build/release/bin/kinfuse}
BIN=${BIN:-$(dirname "$KINFUSE")}
shared=${KINFUSE_SHARED_DIR:-$here/../shared}
JOBS=${JOBS:-$(nproc)}
if ((ci)); then
  OUT=${OUT:-$here/build/results-ci}; MINUTES=${MINUTES:-1}; doc=$OUT/results.md
else
  OUT=${OUT:-$here/build/results}; MINUTES=${MINUTES:-5}; doc=$here/docs/results.md
fi
if [[ ! -x $KINFUSE ]]; then
  echo "results: $KINFUSE not found; build first (cmake --preset release &&" \
       "cmake --build --preset release) or set KINFUSE" >&2
  exit 2
fi
configs=$here/configs
rm -rf "$OUT"
mkdir -p "$OUT"
log=$OUT/log.txt
: >"$log"
step() { echo "results: $*" >&2; }
run() { "$@" >>"$log" 2>&1 || { echo "results: failed: $* (see $log)" >&2; tail -20 "$log" >&2; exit 1; }; }

# Walks: group name -> simulate options; each group has the same trials.
if ((ci)); then
  trials=("treadmill_4kmh_s1:--condition treadmill --speed-kmh 4 --seed 1")
else
  trials=("treadmill_4kmh_s1:--condition treadmill --speed-kmh 4 --seed 1"
          "treadmill_4kmh_s2:--condition treadmill --speed-kmh 4 --seed 2"
          "treadmill_6kmh_s1:--condition treadmill --speed-kmh 6 --seed 1"
          "stairs_loop_s1:--condition stairs_loop --seed 1")
fi
lab="--field gait_lab --mount-error-deg 10 --lever-arm-error-cm 3"
declare -A group_args=(
  [ideal_homogeneous]="--exact-description"
  [ideal_gait_lab]="--exact-description --field gait_lab"
  [lab]="$lab"
  [lab_soft_tissue]="$lab --soft-tissue")
groups=(ideal_homogeneous ideal_gait_lab lab lab_soft_tissue)
((ci)) && groups=(ideal_homogeneous lab)

step "simulating ${#groups[@]} x ${#trials[@]} walks of $MINUTES min"
pids=()
for g in "${groups[@]}"; do
  for t in "${trials[@]}"; do
    name=${t%%:*}
    # shellcheck disable=SC2086
    "$KINFUSE" simulate ${t#*:} ${group_args[$g]} --minutes "$MINUTES" --trial "$name" --quiet \
      --out "$OUT/sim/$g" >>"$log" 2>&1 &
    pids+=($!)
    if ((${#pids[@]} >= JOBS)); then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
  done
done
for p in "${pids[@]}"; do wait "$p"; done
for g in "${groups[@]}"; do
  for t in "${trials[@]}"; do
    [[ -f $OUT/sim/$g/${t%%:*}.csv ]] || { echo "results: simulate failed (see $log)" >&2; exit 1; }
  done
done

step "calibrating the lab-like walks"
for g in "${groups[@]}"; do
  [[ $g == lab* ]] || continue
  for t in "${trials[@]}"; do
    name=${t%%:*}
    /usr/bin/time -f "%e %M" -o "$OUT/sim/$g/$name.calib_time" \
      "$KINFUSE" calibrate -q --config "$configs/lower_body_7.yaml" \
      --recording "$OUT/sim/$g/$name.csv" --out "$OUT/sim/$g/${name}_cal.yaml" >>"$log" 2>&1 ||
      { echo "results: calibrate failed on $g/$name (see $log)" >&2; exit 1; }
  done
done

# compare GROUP_OUT DESCRIPTION_MODE VARIANT... : every walk of a group, one description mode
# (exact/nominal: the file beside the walk; cal: the walk's calibration).
compare_group() {
  local g=$1 mode=$2 out=$3; shift 3
  local recs=() t name
  for t in "${trials[@]}"; do
    name=${t%%:*}
    if [[ $mode == cal ]]; then
      recs+=(--recording "$OUT/sim/$g/$name.csv,description=$OUT/sim/$g/${name}_cal.yaml")
    else
      recs+=(--recording "$OUT/sim/$g/$name.csv")
    fi
  done
  local vars=()
  for v in "$@"; do vars+=(--variant "$v"); done
  run "$KINFUSE" compare --no-report -j "$JOBS" "${vars[@]}" "${recs[@]}" --out "$OUT/compare/$out"
}
default="default=$configs/lower_body_7.yaml"
default_offline="default_offline=$configs/lower_body_7.yaml,mode=offline"
paper="paper=$configs/lower_body_7_paper.yaml"
magfree="magfree=$configs/lower_body_7_magfree.yaml"

step "scoring the simulated walks"
if ((ci)); then
  compare_group ideal_homogeneous exact ideal_homogeneous "$default" "$default_offline"
  compare_group lab cal lab_calibrated "$default" "$default_offline"
else
  compare_group ideal_homogeneous exact ideal_homogeneous "$default" "$default_offline" "$paper" \
    "$magfree"
  compare_group ideal_gait_lab exact ideal_gait_lab "$default" "$default_offline" "$paper" \
    "$magfree"
  compare_group lab nominal lab_nominal "$default" "$default_offline"
  compare_group lab cal lab_calibrated "$default" "$default_offline" "$paper" "$magfree"
  compare_group lab_soft_tissue cal lab_soft_tissue_calibrated "$default" "$default_offline" \
    "$magfree"
fi

# Real recordings (read in place from ../shared/data).
broad=()
if [[ -d $shared/data/broad ]]; then
  for f in "$shared"/data/broad/*.csv; do broad+=(--recording "$f,*.imu=imu"); done
  ((ci)) && broad=("${broad[@]:0:2}")
fi
if ((${#broad[@]} > 0)); then
  step "scoring BROAD ($((${#broad[@]} / 2)) trials)"
  single=$configs/single_segment.yaml
  vars=(--variant "vqf=$single" --variant "vqf_offline=$single,mode=offline")
  ((ci)) || vars+=(--variant "model_ekf=$single,*.filter=model_ekf")
  run "$KINFUSE" compare --no-report -j "$JOBS" "${vars[@]}" "${broad[@]}" --out "$OUT/compare/broad"
else
  step "no $shared/data/broad: BROAD skipped"
fi
if ((ci == 0)) && [[ -f $shared/data/diodem_arm/trial1.csv ]]; then
  step "scoring the DIODEM arm"
  run "$KINFUSE" compare --no-report -j "$JOBS" --variant "default=$configs/diodem_arm.yaml" \
    --variant "default_offline=$configs/diodem_arm.yaml,mode=offline" --recording "$shared/data/diodem_arm/trial1.csv" --out "$OUT/compare/diodem_arm"
fi

step "peak memory of one compare job"
first=${trials[0]%%:*}
/usr/bin/time -v "$KINFUSE" compare --no-report -j 1 --variant "$default" \
  --recording "$OUT/sim/ideal_homogeneous/$first.csv" --out "$OUT/memory" >>"$log" 2>"$OUT/memory.time" ||
  { echo "results: the memory run failed (see $OUT/memory.time)" >&2; exit 1; }
/usr/bin/time -v "$KINFUSE" compare --no-report -j 1 --variant "$default_offline" \
  --recording "$OUT/sim/ideal_homogeneous/$first.csv" --out "$OUT/memory_offline" >>"$log" \
  2>"$OUT/memory_offline.time" ||
  { echo "results: the offline memory run failed (see $OUT/memory_offline.time)" >&2; exit 1; }
step "wall time of one offline compare job against the causal one"
run "$KINFUSE" compare --no-report -j 1 --variant "$default" --variant "$default_offline" \
  --recording "$OUT/sim/ideal_homogeneous/$first.csv" --out "$OUT/offline_cost"

if ((ci == 0)); then
  step "benchmarks"
  if [[ -x $BIN/kinfuse_filters_bench ]]; then
    run "$BIN/kinfuse_filters_bench" --benchmark_filter='^BM_(model_ekf|mekf|gravity_ekf|vqf|complementary|gyro_integration)$' \
      --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
      --benchmark_format=json --benchmark_out="$OUT/bench_filters.json"
  fi
  if [[ -x $BIN/bench_chain_constraints ]]; then
    run "$BIN/bench_chain_constraints" --benchmark_filter='chain_step/(unconstrained|default_config|mag_off_heading_gauge)$' \
      --benchmark_repetitions=3 \
      --benchmark_report_aggregates_only=true --benchmark_format=json \
      --benchmark_out="$OUT/bench_chain.json"
  fi
  if [[ -x $BIN/bench_calib ]]; then
    run "$BIN/bench_calib" --benchmark_format=json --benchmark_out="$OUT/bench_calib.json"
  fi
fi

commit=$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)
if [[ $commit != unknown ]] && ! git -C "$here" diff --quiet HEAD -- . ':!docs/results.md' ':!README.md' 2>/dev/null; then
  commit="$commit (with uncommitted changes)"
fi
machine="$(nproc) cores, $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)"
readme=()
((ci)) || readme=(--readme "$here/README.md")
step "writing $doc"
python3 "$here/tools/results_table.py" --out "$OUT" --doc "$doc" --commit "$commit" \
  --date "$(date -u +%Y-%m-%d)" --machine "$machine" --load "$(cut -d' ' -f1-3 /proc/loadavg)" \
  --minutes "$MINUTES" --ci "$ci" --trials "${trials[*]%%:*}" "${readme[@]}"
