#!/usr/bin/env python3
"""Wall time per mesh of Python trimesh's stable poses, to compare with `examples/pose_timing.rs`.

Times `trimesh.load(path, force="mesh").compute_stable_poses()` (load, hull, centre of mass,
stable faces and their quasi-static probabilities: trimesh's whole stable-pose pipeline, with its
defaults: sigma 0, one sample) for every mesh listed in DIR/MANIFEST.csv, each `--repeat` times in
a row (default 3), keeping each mesh's median; prints the median, the 90th percentile and the
total over meshes, like the Rust tool. A measurement tool, not part of CI.

Usage:
    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install trimesh numpy scipy networkx
    /tmp/venv/bin/python benches/trimesh_compare.py [DIR] [--repeat N] [--csv FILE]

DIR defaults to ../shared/datasets/real next to the crate.
"""

import argparse
import csv
import os
import statistics
import sys
import time
import warnings


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", nargs="?", default=os.path.join(here, "..", "..", "shared", "datasets", "real"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--csv")
    args = ap.parse_args()
    manifest = os.path.join(args.dir, "MANIFEST.csv")
    if not os.path.exists(manifest):
        print(f"skipped: no MANIFEST.csv in {args.dir}")
        return 0
    import numpy
    import trimesh

    with open(manifest) as f:
        paths = [row["path"] for row in csv.DictReader(f)]
    warnings.simplefilter("ignore")
    rows, failed = [], 0
    for rel in paths:
        path = os.path.join(args.dir, rel)
        runs = []
        try:
            for _ in range(max(1, args.repeat)):
                t0 = time.perf_counter()
                mesh = trimesh.load(path, force="mesh")
                transforms, probabilities = mesh.compute_stable_poses()
                runs.append(time.perf_counter() - t0)
        except Exception as e:  # a failure is counted, not timed
            print(f"{rel}: {type(e).__name__}: {e}", file=sys.stderr)
            failed += 1
            continue
        rows.append((rel, statistics.median(runs), len(probabilities), float(numpy.sum(probabilities))))
    times = sorted(r[1] for r in rows)

    def q(p):
        return times[min(len(times) - 1, round(p * (len(times) - 1)))]

    print(f"trimesh {trimesh.__version__}, numpy {numpy.__version__}: {len(rows)} meshes timed ({failed} failed), "
          f"median of {args.repeat} runs each")
    print(f"load + compute_stable_poses: median {1e3 * q(0.5):.3f} ms, p90 {1e3 * q(0.9):.3f} ms, "
          f"total {sum(times):.3f} s")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["path", "seconds", "poses", "probability_sum"])
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
