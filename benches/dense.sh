#!/usr/bin/env bash
# How `sensorless analyze` scales with the size of a dense mesh (issue 20: 10³ to 10⁶ triangles):
# wall time and peak memory (GNU time's maximum resident set size), median of RUNS runs (default
# 3), for icospheres (every vertex on the hull), a UV sphere and scan-like noisy ellipsoids
# (benches/dense_meshes.py). Meshes of more than 20,000 vertices are thinned at a quarter of the
# part tolerance before their hull is taken (src/thinning.rs); the `kept` column says to how many.
#
# Usage: benches/dense.sh [RUNS]
#        SENSORLESS_BIN=path/to/sensorless benches/dense.sh   # time that binary, no build
#        DENSE_DIR=dir benches/dense.sh                        # where the meshes go (default: a temp dir)
set -euo pipefail
cd "$(dirname "$0")/.."

runs="${1:-3}"
bin="${SENSORLESS_BIN:-}"
if [ -z "$bin" ]; then
  cargo build --release --quiet
  bin=target/release/sensorless
fi
if ! [ -x /usr/bin/time ]; then
  echo "benches/dense.sh needs GNU time (/usr/bin/time; Debian package 'time')" >&2
  exit 1
fi
dir="${DENSE_DIR:-$(mktemp -d)}"
mkdir -p "$dir"

meshes=(ico:3 ico:4 ico:5 ico:6 ico:7 uv:1000000 ico:8 scan:1000 scan:10000 scan:100000 scan:1000000)
printf '%-18s %10s %10s %8s %10s %10s\n' mesh triangles vertices kept seconds peak_MB
for m in "${meshes[@]}"; do
  kind="${m%%:*}"
  n="${m##*:}"
  file="$dir/${kind}_${n}.stl"
  [ -f "$file" ] || python3 benches/dense_meshes.py "$kind" "$n" "$file" >/dev/null
  cat "$file" >/dev/null
  secs=()
  mems=()
  for _ in $(seq "$runs"); do
    /usr/bin/time -f "%e %M" -o "$dir/time.txt" "$bin" analyze "$file" --json >"$dir/out.json"
    read -r s k <"$dir/time.txt"
    secs+=("$s")
    mems+=("$k")
  done
  median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
  read -r tris verts kept < <(python3 -c '
import json, struct, sys
d = json.load(open(sys.argv[1]))
t = d["hull"].get("thinned")
with open(sys.argv[2], "rb") as f:
    f.seek(80)
    n = struct.unpack("<I", f.read(4))[0]
print(n, t["points"] if t else "-", t["kept"] if t else "-")' "$dir/out.json" "$file")
  printf '%-18s %10s %10s %8s %10s %10.0f\n' "${kind}_${n}" "$tris" "$verts" "$kept" \
    "$(median "${secs[@]}")" "$(echo "$(median "${mems[@]}") / 1024" | bc -l)"
done
