"""The Python package in a few lines: analyse a trimesh mesh, print its plan, plot its stable
poses. Run from the repository root after `pip install ./python` (and trimesh, matplotlib):

    python examples/python_quickstart.py [PART] [-o stable_poses.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")  # writes a file; no display needed
import matplotlib.pyplot as plt
import numpy as np
import trimesh

import sensorless


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("part", nargs="?", default="datasets/bundled/l_bracket.obj")
    ap.add_argument("-o", "--output", default="stable_poses.png")
    args = ap.parse_args()

    mesh = trimesh.load(args.part, force="mesh")
    doc = sensorless.analyze(mesh, name=args.part)  # the `analyze --json` document, as a dict

    plan = doc["plan"]
    print(f"{args.part}: plan {plan['status']}, goal {plan['goal']}, length {plan['length']}")
    for i, step in enumerate(plan["steps"], 1):
        print(f"  {i:2d}. {step['action']:<7} {np.degrees(step['angle']):9.3f} deg")
    if plan["status"] != "found":
        print(f"  why: {plan['reason']}")

    poses = sorted(doc["stable_poses"], key=lambda p: -p["probability"]["solid_angle"])
    labels = [f"face {p['face']}" for p in poses]
    x = np.arange(len(poses))
    fig, ax = plt.subplots(figsize=(max(4, 0.6 * len(poses) + 2), 3.5))
    for k, (estimator, label) in enumerate([("solid_angle", "solid angle"), ("gauss_map", "Gauss map")]):
        ax.bar(x + 0.4 * k - 0.2, [p["probability"][estimator] or 0 for p in poses], 0.4, label=label)
    ax.set_xticks(x, labels, rotation=45, ha="right")
    ax.set_ylabel("probability of coming to rest")
    ax.set_title(f"stable poses of {args.part}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.output, dpi=120)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
