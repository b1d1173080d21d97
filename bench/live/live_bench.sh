#!/usr/bin/env bash
# Latency of `kinfuse live` on the loopback, 7-segment chain (configs/lower_body_7.yaml): a
# simulated walk replayed by `kinfuse replay` into `kinfuse live`, the latency from the arrival
# of a frame's last datagram (the kernel's receive time) to the return of its publication
# (send()), as the summary line reports it, and the p99 from the read of that datagram off the
# socket (what kinfuse adds, without the wait for the CPU). Prints one table row per case:
#   100 Hz           one datagram per frame, 100 frames/s (700 IMU samples/s)
#   1 kHz aggregate  one datagram per source and frame (7 IMUs, 2 insoles, the reference),
#                    100 frames/s = 1000 datagrams/s
#   1 kHz frames     one datagram per frame, the walk at 10x: 1000 frames/s
# kinfuse live runs causally (its --lag is refused): no lag rows.
#
# usage: bench/live/live_bench.sh [BUILD_DIR] [SECONDS]   (default build/release, 30 s per case)
# environment: PORT=47310 (and PORT+1), CPU= (pin both processes with taskset -c CPU)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:-$here/build/release}
seconds=${2:-30}
kinfuse=$build/bin/kinfuse
port=${PORT:-47310}
pin=()
if [[ -n "${CPU:-}" ]]; then pin=(taskset -c "$CPU"); fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
minutes=$(awk -v s="$seconds" 'BEGIN { printf "%.4f", s / 60 }')
"$kinfuse" simulate --minutes "$minutes" --out "$work" --quiet
csv=$work/treadmill_4kmh_seed1.csv
desc=$work/treadmill_4kmh_seed1_description.yaml

row() {  # name, replay options
  local name=$1
  shift
  "${pin[@]}" "$kinfuse" live --config "$here/configs/lower_body_7.yaml" --description "$desc" \
    --listen "udp://127.0.0.1:$port" --publish "udp://127.0.0.1:$((port + 1))" \
    --duration $((seconds * 2 + 30)) >"$work/live.out" 2>"$work/live.err" &
  local pid=$!
  sleep 0.5
  "${pin[@]}" "$kinfuse" replay --recording "$csv" --to "udp://127.0.0.1:$port" --quiet "$@"
  wait "$pid"
  local s
  s=$(cat "$work/live.out")
  local frames datagrams p50 p99 p999 max lost
  frames=$(grep -o '[0-9]* samples' <<<"$s" | grep -o '^[0-9]*')
  datagrams=$(grep -o '[0-9]* datagrams:' <<<"$s" | grep -o '^[0-9]*')
  lost=$(grep -o '[0-9]* lost' <<<"$s" | grep -o '^[0-9]*')
  p50=$(grep -o 'latency p50 [0-9]*' <<<"$s" | grep -o '[0-9]*$')
  p99=$(grep -o ', p99 [0-9]*' <<<"$s" | head -1 | grep -o '[0-9]*$')
  p999=$(grep -o 'p99.9 [0-9]*' <<<"$s" | grep -o '[0-9]*$')
  max=$(grep -o 'max [0-9]*' <<<"$s" | head -1 | grep -o '[0-9]*$')
  read99=$(grep -o 'from the read: p50 [0-9]* us, p99 [0-9]*' <<<"$s" | grep -o '[0-9]*$')
  printf '| %-16s | %7s | %9s | %4s | %8s | %8s | %10s | %8s | %13s |\n' "$name" "$frames" \
    "$datagrams" "$lost" "$p50" "$p99" "$p999" "$max" "$read99"
}

printf '| %-16s | %7s | %9s | %4s | %8s | %8s | %10s | %8s | %13s |\n' case frames datagrams lost \
  "p50 us" "p99 us" "p99.9 us" "max us" "p99 read, us"
printf '|%s|\n' "------------------|---------|-----------|------|----------|----------|------------|----------|---------------"
row "100 Hz" --speed 1
row "1 kHz aggregate" --speed 1 --per-source
row "1 kHz frames" --speed 10
