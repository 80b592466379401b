#!/usr/bin/env bash
# Throughput of `sensorless batch`: parts per second at 1 and 2 worker threads and the scaling
# ratio, for each input set separately (by default `datasets/` and `../shared/datasets/real`, when
# present), as the median of RUNS runs (default 3) with fixed, printed options.
#
# Usage: benches/throughput.sh [RUNS]
#        SENSORLESS_BIN=path/to/sensorless benches/throughput.sh   # time that binary, no build
#        BATCH_ARGS="--plan-budget-seconds 1" benches/throughput.sh # other analysis options
#        INPUTS="datasets" benches/throughput.sh                    # other input sets (one each)
#        JOBS="1 2" benches/throughput.sh                           # thread counts
#
# The options are fixed: BATCH_ARGS defaults to the batch defaults written out
# (`--plan-budget-seconds 10 --plan-budget-beliefs 100000 --plan-budget-work 1000000`), so a change
# of default does not silently change what is measured. The work budget (state transitions) binds
# first on real parts and does not depend on the machine's load; the wall-time budget is a safety
# net (a part that reaches it costs the whole budget at any thread count, and a loaded machine
# gets less done in it). Each run's outcome counts are printed so that runs with different
# outcomes are seen.
#
# Wall time is measured around the whole process (start-up, discovery, analysis, writing rows), as
# a user sees it. hyperfine is not assumed; the runs are repeated here and the median taken, which
# is robust to one slow run. The meshes are read once beforehand so that every run reads them from
# the page cache.
set -euo pipefail
cd "$(dirname "$0")/.."

runs="${1:-3}"
if [ -n "${INPUTS:-}" ]; then
  read -r -a inputs <<<"$INPUTS"
else
  inputs=(datasets)
  if [ -d ../shared/datasets/real ]; then
    inputs+=(../shared/datasets/real)
  fi
fi
read -r -a extra <<<"${BATCH_ARGS:---plan-budget-seconds 10 --plan-budget-beliefs 100000 --plan-budget-work 1000000}"
read -r -a jobs_list <<<"${JOBS:-1 2}"

bin="${SENSORLESS_BIN:-}"
if [ -z "$bin" ]; then
  cargo build --release --quiet
  bin="${CARGO_TARGET_DIR:-target}/release/sensorless"
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

now() { date +%s.%N; }
median() {
  sort -g | awk '{v[NR] = $1} END {if (NR % 2) print v[(NR + 1) / 2]; else printf "%.4f\n", (v[NR / 2] + v[NR / 2 + 1]) / 2}'
}
# "ok N timeout N …" and the plan outcomes from a summary printed with --json.
outcomes() {
  python3 -c '
import json, sys
s = json.load(sys.stdin)
c = lambda d, k: d.get(k, {}).get("count", "?")
st, pl = s["status"], s["plan"]
print(s["parts"], "|", " ".join(f"{k} {c(st, k)}" for k in ("ok", "error", "timeout", "panic")),
      "| plan:", " ".join(f"{k} {c(pl, k)}" for k in ("orientable", "up_to_symmetry", "not_orientable", "budget_exhausted")))
' 2>/dev/null || echo "? | (summary not parsed)"
}

echo "binary: $bin  cores: $(nproc)  runs per setting: $runs  options: ${extra[*]}"
for input in "${inputs[@]}"; do
  find "$input" -type f -exec cat {} + >/dev/null
  declare -A med=()
  parts="?"
  for jobs in "${jobs_list[@]}"; do
    times=()
    for ((r = 1; r <= runs; r++)); do
      load="$(cut -d' ' -f1 /proc/loadavg)"
      start="$(now)"
      "$bin" batch "$input" "${extra[@]}" -o "$work/out.jsonl" --overwrite --jobs "$jobs" --json \
        >"$work/summary.json"
      end="$(now)"
      t="$(echo "$start $end" | awk '{printf "%.3f", $2 - $1}')"
      times+=("$t")
      summary="$(outcomes <"$work/summary.json")"
      parts="${summary%% *}"
      echo "  $input jobs $jobs run $r: $t s (load before ${load}) parts ${summary}"
    done
    med[$jobs]="$(printf '%s\n' "${times[@]}" | median)"
    echo "$input: jobs $jobs median ${med[$jobs]} s over ${times[*]};" \
      "$(echo "$parts ${med[$jobs]}" | awk '{printf "%.2f", $1 / $2}') parts/s"
  done
  if [ -n "${med[1]:-}" ] && [ -n "${med[2]:-}" ]; then
    echo "$input: scaling jobs 2 vs 1: $(echo "${med[1]} ${med[2]}" | awk '{printf "%.2f", $1 / $2}')x"
  fi
  unset med
done
