"""The Ray batch on a multi-node Ray cluster (issue 19: "runs unchanged on a laptop and on a
cluster"): three Ray nodes on this machine, each its own raylet and object store as on separate
hosts, the head node (where the driver runs) with no CPU, so that every task runs on another
node. The rows must equal the CLI's."""

import json
import subprocess
from pathlib import Path

import pytest

from test_sensorless import ROOT, cli, rows


@pytest.fixture()
def cluster():
    ray = pytest.importorskip("ray")
    from ray.cluster_utils import Cluster

    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 0, "include_dashboard": False})
    c.add_node(num_cpus=1)
    c.add_node(num_cpus=1)
    c.wait_for_nodes()
    ray.init(address=c.address, log_to_driver=False)
    yield ray
    ray.shutdown()
    c.shutdown()


def test_ray_batch_on_a_multi_node_cluster_equals_the_cli_rows(cluster, tmp_path, monkeypatch):
    import sensorless.ray

    monkeypatch.chdir(ROOT)
    alive = [n for n in cluster.nodes() if n["Alive"]]
    assert len(alive) == 3
    assert cluster.cluster_resources().get("CPU") == 2
    want = tmp_path / "cli.jsonl"
    done = subprocess.run([cli(), "batch", "datasets/", "-o", str(want)], cwd=ROOT,
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    out = tmp_path / "cluster.jsonl"
    summary = sensorless.ray.batch("datasets/", out, chunk=4, progress=False)
    assert summary["parts"] == len(rows(want))
    assert rows(out) == rows(want)
