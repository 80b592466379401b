"""Issue 19's performance targets, measured (no assertions: timings go in the issue notes).

    python python/benchmarks/overhead.py analyze CLI_BIN [ROUNDS]
        `sensorless.analyze` per bundled part against the CLI's `analyze --json` (a process per
        part, its JSON parsed), median over rounds; target: Python under 5 % more.
    python python/benchmarks/overhead.py ray CLI_BIN [ROUNDS]
        `sensorless.ray.batch` over ../shared/datasets/real on a local 2-CPU Ray against the CLI's
        `batch -j 2`, wall time, median over rounds; target: within 1.5x.

Run from the repository root with the package installed (`pip install ./python`, plus ray).
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import sensorless

ROOT = Path(__file__).resolve().parents[2]


def analyze(cli: str, rounds: int) -> None:
    parts = sorted((ROOT / "datasets" / "bundled").glob("*.obj")) + sorted(
        (ROOT / "datasets" / "paper").glob("*.obj"))
    cli_t, py_t = [], []
    for r in range(rounds):
        t = time.perf_counter()
        for p in parts:
            out = subprocess.run([cli, "analyze", str(p), "--json"], capture_output=True, check=True)
            json.loads(out.stdout)
        cli_t.append(time.perf_counter() - t)
        t = time.perf_counter()
        for p in parts:
            sensorless.analyze(str(p))
        py_t.append(time.perf_counter() - t)
        print(f"round {r}: cli {cli_t[-1]:.3f} s, python {py_t[-1]:.3f} s", flush=True)
    mc, mp = statistics.median(cli_t), statistics.median(py_t)
    n = len(parts)
    print(f"{n} parts, median per part: cli {1000 * mc / n:.2f} ms, python {1000 * mp / n:.2f} ms, "
          f"python/cli {mp / mc:.3f}")


def ray_batch(cli: str, rounds: int) -> None:
    import ray
    import sensorless.ray

    real = str(ROOT.parent / "shared" / "datasets" / "real")
    d = tempfile.mkdtemp()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    cli_t, ray_t = [], []
    for r in range(rounds):
        t = time.perf_counter()
        subprocess.run([cli, "batch", real, "-o", f"{d}/cli.jsonl", "--overwrite", "-j", "2"],
                       capture_output=True, check=True)
        cli_t.append(time.perf_counter() - t)
        if os.path.exists(f"{d}/ray.jsonl"):
            os.remove(f"{d}/ray.jsonl")
        t = time.perf_counter()
        sensorless.ray.batch(real, f"{d}/ray.jsonl", chunk=4, progress=False)
        ray_t.append(time.perf_counter() - t)
        print(f"round {r}: cli {cli_t[-1]:.2f} s, ray {ray_t[-1]:.2f} s", flush=True)
    mc, mr = statistics.median(cli_t), statistics.median(ray_t)
    print(f"median wall: cli {mc:.2f} s, ray {mr:.2f} s, ray/cli {mr / mc:.2f}")


if __name__ == "__main__":
    what, cli = sys.argv[1], sys.argv[2]
    rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 3
    {"analyze": analyze, "ray": ray_batch}[what](cli, rounds)
