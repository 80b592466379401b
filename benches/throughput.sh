#!/usr/bin/env bash
# Throughput of `sensorless batch` on the project's meshes: the release binary over `datasets/` and
# `../shared/datasets/real` (when present), with --jobs 1 and --jobs 2, RUNS runs each (default 5).
# Reports the median wall time, parts per second and the 2-vs-1 scaling ratio.
#
# Usage: benches/throughput.sh [RUNS]
#        SENSORLESS_BIN=path/to/sensorless benches/throughput.sh   # time that binary, no build
#        BATCH_ARGS="--timeout-per-part 10" benches/throughput.sh  # extra arguments for every run
#        INPUTS="datasets" benches/throughput.sh                    # other folders
#
# Wall time is measured around the whole process (start-up, discovery, analysis, writing rows), as
# a user sees it. hyperfine is not assumed; the runs are repeated here and the median taken, which
# is robust to one slow run. The page cache is warmed by one untimed run first, so every timed run
# reads the meshes from memory.
set -euo pipefail
cd "$(dirname "$0")/.."

runs="${1:-5}"
if [ -n "${INPUTS:-}" ]; then
  read -r -a inputs <<<"$INPUTS"
else
  inputs=(datasets)
  if [ -d ../shared/datasets/real ]; then
    inputs+=(../shared/datasets/real)
  fi
fi
read -r -a extra <<<"${BATCH_ARGS:-}"

bin="${SENSORLESS_BIN:-}"
if [ -z "$bin" ]; then
  cargo build --release --quiet
  bin=target/release/sensorless
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

now() { date +%s.%N; }

# Untimed warm-up; also gives the number of parts.
parts="$("$bin" batch "${inputs[@]}" "${extra[@]}" -o "$work/warm.jsonl" --jobs 2 --json \
  | sed -n 's/^  "parts": \([0-9]*\),$/\1/p')"
echo "inputs: ${inputs[*]}  parts: $parts  runs per setting: $runs  cores: $(nproc)" \
  "load: $(cut -d' ' -f1-3 /proc/loadavg)  extra: ${extra[*]:-none}"

declare -A median
for jobs in 1 2; do
  times=()
  for ((r = 1; r <= runs; r++)); do
    start="$(now)"
    "$bin" batch "${inputs[@]}" "${extra[@]}" -o "$work/out.jsonl" --overwrite --jobs "$jobs" \
      >/dev/null
    end="$(now)"
    times+=("$(echo "$start $end" | awk '{printf "%.4f", $2 - $1}')")
  done
  median[$jobs]="$(printf '%s\n' "${times[@]}" | sort -g \
    | awk '{v[NR] = $1} END {if (NR % 2) print v[(NR + 1) / 2]; else printf "%.4f\n", (v[NR / 2] + v[NR / 2 + 1]) / 2}')"
  echo "jobs $jobs: runs ${times[*]} s; median ${median[$jobs]} s;" \
    "$(echo "$parts ${median[$jobs]}" | awk '{printf "%.1f", $1 / $2}') parts/s"
done
echo "scaling jobs 2 vs 1: $(echo "${median[1]} ${median[2]}" | awk '{printf "%.2f", $1 / $2}')x"
