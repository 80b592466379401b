"""The Python package against the CLI, trimesh and itself (issue 19's acceptance).

The CLI binary is taken from $SENSORLESS_BIN, else the repository's target/debug (built by
`cargo test`), else target/release.
"""

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

import sensorless

ROOT = Path(__file__).resolve().parents[2]
DATASETS = ROOT / "datasets"
PARTS = sorted((DATASETS / "bundled").glob("*.obj")) + sorted((DATASETS / "paper").glob("*.obj"))


def cli() -> str:
    explicit = os.environ.get("SENSORLESS_BIN")
    if explicit:
        return explicit
    for profile in ["debug", "release"]:
        exe = ROOT / "target" / profile / "sensorless"
        if exe.exists():
            return str(exe)
    pytest.skip("no sensorless binary: run `cargo test` or `cargo build --release` first")


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([cli(), *args], cwd=ROOT, capture_output=True, text=True, check=False)


def plain(doc):
    """The document with numpy arrays as lists, as JSON has them."""
    return json.loads(json.dumps(doc, default=lambda a: a.tolist()))


def rel(p: Path) -> str:
    return str(p.relative_to(ROOT))


@pytest.fixture(autouse=True)
def at_root(monkeypatch):
    monkeypatch.chdir(ROOT)


@pytest.mark.parametrize("part", PARTS, ids=lambda p: p.stem)
def test_analyze_equals_the_cli_document(part):
    out = run_cli("analyze", rel(part), "--json")
    assert out.returncode == 0, out.stderr
    assert plain(sensorless.analyze(rel(part))) == json.loads(out.stdout)


def test_plan_equals_the_cli_document_with_options():
    part = rel(DATASETS / "bundled" / "l_bracket.obj")
    out = run_cli("plan", part, "--json", "--accuracy", "0.25", "--table-friction", "0.2")
    assert out.returncode == 0, out.stderr
    doc = sensorless.plan(part, accuracy=0.25, table_friction=0.2)
    assert plain(doc) == json.loads(out.stdout)
    assert doc["final"]["transform"].shape == (4, 4)
    assert doc["tolerances"]["device"]["table_friction"] == 0.2


def test_release_yaw_equals_the_cli_document():
    part = rel(DATASETS / "bundled" / "wedge.obj")
    out = run_cli("plan", part, "--json", "--release-yaw", "0")
    assert out.returncode == 0, out.stderr
    doc = sensorless.plan(part, release_yaw=0)
    assert plain(doc) == json.loads(out.stdout)
    assert doc["tolerances"]["device"]["release_yaw"] == 0.0
    # The default device's landings turn by 3.5°, and the wedge's plan changes with them.
    default = sensorless.plan(part)
    assert default["tolerances"]["device"]["release_yaw"] == pytest.approx(math.radians(3.5))
    assert default["steps"] != doc["steps"]


def test_nearby_devices_equal_the_cli_document():
    part = rel(DATASETS / "bundled" / "random_007.obj")
    out = run_cli("plan", part, "--json", "--nearby")
    assert out.returncode == 0, out.stderr
    doc = sensorless.plan(part, nearby=True)
    assert plain(doc) == json.loads(out.stdout)
    assert any(d["change"]["setting"] == "table_friction" and d["status"] == "found"
               for d in doc["nearby"])
    analysis = sensorless.analyze(part, nearby=True, stability_copies=0)
    assert [d["change"] for d in analysis["nearby"]] == [d["change"] for d in doc["nearby"]]


@pytest.mark.parametrize("flags,options", [((), {}), (("--alpha-t", "28.5"), {"alpha_t": 28.5}),
                                           (("--tilt-model", "pivot"), {"tilt_model": "pivot"})])
def test_graph_equals_the_cli_document(flags, options):
    part = rel(DATASETS / "paper" / "hexahedron.obj")
    out = run_cli("graph", part, "--json", *flags)
    assert out.returncode == 0, out.stderr
    assert sensorless.graph(part, **options) == json.loads(out.stdout)


def test_margin_equals_the_cli_document_and_the_plans_margin(tmp_path):
    part = rel(DATASETS / "bundled" / "box_1x2x3.obj")
    out = run_cli("margin", part, "--json", "--accuracy", "1")
    assert out.returncode == 0, out.stderr
    doc = sensorless.margin(part, accuracy=1)
    assert doc == json.loads(out.stdout)
    plan = sensorless.plan(part, accuracy=1)
    assert doc["margin"] == plan["margin"]
    assert doc["steps"] == plan["steps"]
    # A given plan (a document, or its file) gets the same margins, named by where it came from.
    given = sensorless.margin(part, plan, accuracy=1)
    assert given["plan_source"] == "given" and given["margin"] == doc["margin"]
    file = tmp_path / "plan.json"
    file.write_text(json.dumps(plain(plan)))
    from_file = sensorless.margin(part, file, accuracy=1)
    assert from_file["plan_source"] == str(file) and from_file["margin"] == doc["margin"]


def test_drop_equals_the_cli_document():
    part = rel(DATASETS / "bundled" / "cube.obj")
    out = run_cli("drop", part, "--json", "--trials", "40", "--seed", "3", "--table-friction", "0.5")
    assert out.returncode == 0, out.stderr
    doc = sensorless.drop(part, trials=40, seed=3, table_friction=0.5)
    assert doc == json.loads(out.stdout)
    assert doc["at_rest"] + doc["never_at_rest"]["count"] == 40


def test_simulate_equals_the_cli_document_for_the_shortest_and_a_given_plan(tmp_path):
    part = rel(DATASETS / "bundled" / "box_1x2x3.obj")
    flags = ("--trials", "3", "--seed", "2", "--noise-angle", "0.5")
    out = run_cli("simulate", part, "--json", *flags)
    assert out.returncode == 0, out.stderr
    doc = sensorless.simulate(part, trials=3, seed=2, noise_angle=0.5)
    assert doc == json.loads(out.stdout)
    assert doc["plan_source"] == "shortest"
    file = tmp_path / "plan.json"
    file.write_text(json.dumps(plain(sensorless.plan(part))))
    out = run_cli("simulate", part, "--json", "--plan", str(file), *flags)
    assert out.returncode == 0, out.stderr
    assert sensorless.simulate(part, file, trials=3, seed=2, noise_angle=0.5) == json.loads(out.stdout)
    out = run_cli("simulate", part, "--json", "--grip-force", "50", *flags)
    assert out.returncode == 0, out.stderr
    doc = sensorless.simulate(part, trials=3, seed=2, noise_angle=0.5, grip_force=50)
    assert doc == json.loads(out.stdout)
    assert doc["settings"]["jaw"]["grip"] == 50
    out = run_cli("simulate", part, "--json", "--jaw-speed", "0.1", *flags)
    assert out.returncode == 0, out.stderr
    doc = sensorless.simulate(part, trials=3, seed=2, noise_angle=0.5, jaw_speed=0.1)
    assert doc == json.loads(out.stdout)
    assert doc["settings"]["jaw"]["speed"] == 0.1
    assert doc["tolerances"]["device"]["jaw_speed"] == 0.1


def plans_at(part, option, values):
    """The plan documents (no margins) at each of a device option's values, each asserted equal
    to the CLI's with the matching flag and reporting the value under the device."""
    docs = []
    for v in values:
        doc = sensorless.plan(part, margin=False, **{option: v})
        flag = "--" + option.replace("_", "-")
        out = run_cli("plan", part, "--json", flag, str(v), "--no-margin")
        assert out.returncode == 0, out.stderr
        assert plain(doc) == json.loads(out.stdout)
        assert doc["tolerances"]["device"][option] == v
        docs.append(doc)
    return docs


def test_the_plan_s_kick_is_compared_with_the_device_s_jaw_speed():
    part = rel(DATASETS / "bundled" / "box_1x2x3.obj")
    slow, fast = plans_at(part, "jaw_speed", (0.1, 1.0))
    assert slow["kick"]["speed"] == fast["kick"]["speed"]
    assert 0.1 < slow["kick"]["speed"] < 1.0
    assert not slow["kick"]["exceeded"] and fast["kick"]["exceeded"]
    # Within the part's tolerances the least kick speed is lower: a jaw just below the nominal
    # one is clear of the impact on the box as drawn, not on every box within them.
    speed, low = slow["kick"]["speed"], slow["kick"]["speed_at_tolerance"]
    assert 0.97 * speed < low < 0.99 * speed
    assert not slow["kick"]["fragile"] and not fast["kick"]["fragile"]
    between = sensorless.plan(part, jaw_speed=(speed + low) / 2, margin=False)["kick"]
    assert between["fragile"] and not between["exceeded"]


def test_the_plan_s_jaw_reach_is_compared_with_the_device_s_jaw_width():
    part = rel(DATASETS / "bundled" / "box_1x2x3.obj")
    narrow, wide = plans_at(part, "jaw_width", (0.5, 4.0))
    # The box is 10 x 20 x 30: its 20 x 30 face's corners are hypot(10, 15) from the centre.
    needed = 2 * math.hypot(10, 15) / (10 * math.sqrt(14))
    assert abs(narrow["jaw_reach"]["needed"] - needed) < 1e-12
    assert narrow["jaw_reach"]["narrow"] and not wide["jaw_reach"]["narrow"]
    assert narrow["steps"] == wide["steps"]
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.plan(part, jaw_width=0)
    assert e.value.kind == "options" and "jaw_width" in e.value.message


def test_export_writes_the_pose_the_analysis_gives(tmp_path):
    part = rel(DATASETS / "bundled" / "l_bracket.obj")
    doc = sensorless.analyze(part)
    pose = doc["stable_poses"][0]
    assert pose["transform"].shape == (4, 4)
    out = tmp_path / "resting.obj"
    cli_out = tmp_path / "resting_cli.obj"
    written = sensorless.export(part, out, pose["face"])
    ran = run_cli("export", part, "--pose", str(pose["face"]), "-o", str(cli_out), "--json")
    assert ran.returncode == 0, ran.stderr
    cli_doc = json.loads(ran.stdout)
    assert plain(written) == {**cli_doc, "output": str(out)}
    np.testing.assert_array_equal(written["transform"], pose["transform"])
    assert out.read_bytes() == cli_out.read_bytes()
    # The written mesh is the part moved by the transform: its lowest points on the table.
    mesh = trimesh.load(out, force="mesh", process=False)
    original = trimesh.load(part, force="mesh", process=False)
    moved = trimesh.transform_points(original.vertices, pose["transform"])
    np.testing.assert_allclose(np.sort(mesh.vertices, axis=0), np.sort(moved, axis=0), atol=1e-9)
    assert abs(mesh.vertices[:, 2].min()) < 1e-9
    # By default, the plan's final pose in its jaw frame.
    final = sensorless.export(part, tmp_path / "final.stl")
    assert final["frame"] == "jaw" and final["face"] == doc["plan"]["final"]["face"]
    np.testing.assert_array_equal(final["transform"], doc["plan"]["final"]["transform"])


def test_report_equals_the_cli_report(tmp_path):
    part = rel(DATASETS / "bundled" / "wedge.obj")
    out = tmp_path / "wedge.html"
    cli_out = tmp_path / "wedge_cli.html"
    doc = sensorless.report(part, out, alpha_t=10.0, stability_copies=1)
    ran = run_cli("report", part, "-o", str(cli_out), "--alpha-t", "10", "--stability-copies", "1", "--json")
    assert ran.returncode == 0, ran.stderr
    assert plain(doc) == json.loads(ran.stdout)
    assert out.read_bytes() == cli_out.read_bytes()
    assert doc["analysis"]["stable_poses"][0]["transform"].shape == (4, 4)
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.report(part, out, trials=3)
    assert e.value.kind == "options"


def test_a_bad_plan_or_simulator_option_raises_an_options_error():
    part = rel(DATASETS / "bundled" / "cube.obj")
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.simulate(part, {"steps": []})
    assert e.value.kind == "options" and "not a plan document" in e.value.message
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.drop(part, trials=0)
    assert e.value.kind == "options"
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.drop(part, noise_angle=1.0)
    assert e.value.kind == "options" and "noise_angle" in e.value.message
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.drop(part, trials=2, solver_iterations=0)
    assert e.value.kind == "options" and "solver iterations" in e.value.message
    doc = sensorless.drop(part, trials=2, solver_iterations=3)
    assert doc["physics"]["solver_iterations"] == 3


def test_a_trimesh_mesh_and_its_file_give_the_same_answer():
    for name in ["box_1x2x3", "l_bracket", "hexagonal_prism", "random_001"]:
        path = DATASETS / "bundled" / f"{name}.obj"
        from_file = sensorless.analyze(rel(path))
        mesh = trimesh.load(path, force="mesh", process=False)
        from_mesh = sensorless.analyze(mesh, name=name)
        assert from_mesh["part"]["path"] == name
        for key in ["status", "goal", "length", "symmetry_order"]:
            assert from_mesh["plan"][key] == from_file["plan"][key], (name, key)
        probs = lambda d: sorted(p["probability"]["solid_angle"] for p in d["stable_poses"])
        np.testing.assert_allclose(probs(from_mesh), probs(from_file), rtol=0, atol=1e-12)
        # The same part as a (vertices, faces) pair.
        pair = sensorless.analyze((np.asarray(mesh.vertices), np.asarray(mesh.faces)))
        assert pair["plan"]["status"] == from_file["plan"]["status"]


@pytest.mark.parametrize("name", ["box_1x1x2", "box_1x2x3", "cube", "regular_tetrahedron"])
def test_stable_poses_agree_with_trimesh(name):
    path = DATASETS / "bundled" / f"{name}.obj"
    mesh = trimesh.load(path, force="mesh")
    transforms, probabilities = mesh.compute_stable_poses()
    doc = sensorless.analyze(rel(path))
    poses = doc["stable_poses"]
    assert len(poses) == len(probabilities)
    for transform, probability in zip(transforms, probabilities):
        # The face trimesh puts on the table: its outward normal, in the part's frame, points down.
        down = transform[:3, :3].T @ np.array([0.0, 0.0, -1.0])
        match = [p for p in poses if np.linalg.norm(p["normal"] - down) < 1e-6]
        assert len(match) == 1, (name, down)
        assert abs(match[0]["probability"]["solid_angle"] - probability) < 1e-6


def test_a_bad_mesh_raises_an_exception_naming_the_defect(tmp_path):
    open_box = tmp_path / "open.obj"
    # A cube without its top: two of its triangles missing.
    v = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
    f = [(1, 3, 2), (1, 4, 3), (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 4, 8), (3, 8, 7),
         (4, 1, 5), (4, 5, 8)]
    open_box.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in v)
                        + "".join(f"f {a} {b} {c}\n" for a, b, c in f))
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.analyze(str(open_box))
    assert e.value.kind == "open_mesh"
    cli_error = json.loads(run_cli("analyze", str(open_box), "--json").stdout)["error"]
    assert cli_error["kind"] == e.value.kind and cli_error["message"] == e.value.message
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.analyze((np.zeros((3, 3)), np.array([[0, 1, 5]])))
    assert e.value.kind == "options" and "indices" in e.value.message
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.plan(rel(PARTS[0]), jaw_hieght=0.1)
    assert e.value.kind == "options" and "jaw_hieght" in e.value.message
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.plan(rel(PARTS[0]), table_friction=-1)
    assert e.value.kind == "options" and "table_friction" in e.value.message


def test_a_mesh_over_the_memory_budget_is_too_large_from_a_file_and_from_arrays(tmp_path):
    # An icosphere of 5,120 triangles; a budget of 1 MiB holds 3,495 at 300 bytes each.
    sphere = trimesh.creation.icosphere(subdivisions=4)
    path = tmp_path / "ball.stl"
    sphere.export(path)
    for part in (str(path), sphere):
        with pytest.raises(sensorless.SensorlessError) as e:
            sensorless.analyze(part, memory_budget=1)
        assert e.value.kind == "too_large" and "memory budget" in e.value.message
    cli_error = json.loads(run_cli("analyze", str(path), "--memory-budget", "1", "--json").stdout)
    assert cli_error["error"]["message"] == sensorless_error(str(path)).message
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.analyze(str(path), memory_budget=0)
    assert e.value.kind == "options"


def sensorless_error(part):
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.analyze(part, memory_budget=1)
    return e.value


def test_two_threads_analyse_at_once_and_the_gil_is_released():
    part = rel(DATASETS / "paper" / "hexahedron.obj")
    alone = plain(sensorless.analyze(part))
    results = {}
    ticks = [0]
    during = {}

    def work(key):
        before = ticks[0]
        results[key] = plain(sensorless.analyze(part))
        during[key] = ticks[0] - before

    threads = [threading.Thread(target=work, args=(k,)) for k in "ab"]
    for t in threads:
        t.start()
    # This thread runs Python while both analyse: it could not if they held the GIL.
    while any(t.is_alive() for t in threads):
        ticks[0] += 1
    for t in threads:
        t.join()
    assert results["a"] == alone and results["b"] == alone
    assert during["a"] > 0 and during["b"] > 0


def rows(path: Path):
    """Rows keyed by path, timing aside."""
    out = {}
    for line in path.read_text().splitlines():
        row = json.loads(line)
        row.pop("seconds")
        out[row["path"]] = row
    return out


@pytest.fixture(scope="module")
def cli_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "cli.jsonl"
    done = subprocess.run([cli(), "batch", "datasets/", "-o", str(out)], cwd=ROOT,
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    return rows(out)


def test_batch_equals_the_cli_rows(cli_rows, tmp_path):
    out = tmp_path / "py.jsonl"
    summary = sensorless.batch("datasets/", out)
    assert summary["parts"] == len(cli_rows)
    assert rows(out) == cli_rows
    # Resumed with the same options: nothing analysed again, nothing lost.
    again = sensorless.batch("datasets/", out, resume=True)
    assert again["ran"] == 0 and again["skipped"] == len(cli_rows)
    assert rows(out) == cli_rows


@pytest.fixture(scope="module")
def local_ray():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_ray_batch_equals_the_cli_rows_and_resumes(local_ray, cli_rows, tmp_path):
    import sensorless.ray

    out = tmp_path / "ray.jsonl"
    table = tmp_path / "ray.parquet"
    summary = sensorless.ray.batch("datasets/", out, chunk=8, parquet=table)
    assert summary["parts"] == len(cli_rows)
    assert rows(out) == cli_rows
    # The Parquet table holds the same rows: scalars as columns, objects as their JSON text.
    pq = pytest.importorskip("pyarrow.parquet")
    got = pq.read_table(table).to_pylist()
    jsonl = [json.loads(l) for l in out.read_text().splitlines()]
    assert len(got) == len(jsonl)
    for g, want in zip(got, jsonl):
        back = {k: (json.loads(v) if k in ("analysis", "findings", "error") and v is not None else v)
                for k, v in g.items() if v is not None}
        assert back == want
    # A second run finds every row done and schedules nothing.
    summary = sensorless.ray.batch("datasets/", out)
    assert rows(out) == cli_rows


def test_ray_batch_and_the_cli_refuse_an_output_the_other_writes(local_ray, tmp_path):
    import sensorless.ray

    out = tmp_path / "locked.jsonl"
    held = sensorless._native.lock_output(str(out))
    with pytest.raises(sensorless.SensorlessError) as e:
        sensorless.ray.batch("datasets/bundled/cube.obj", out)
    assert e.value.kind == "batch" and "another batch" in e.value.message
    done = run_cli("batch", "datasets/bundled/cube.obj", "-o", str(out))
    assert done.returncode != 0 and "another batch" in done.stderr
    held.release()
    summary = sensorless.ray.batch("datasets/bundled/cube.obj", out)
    assert summary["parts"] == 1


def worker_pids():
    """Processes running a Ray task of the batch (Ray names them after the task)."""
    pids = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmdline = (proc / "cmdline").read_bytes().decode(errors="replace")
        except OSError:
            continue
        if "_analyse_chunk" in cmdline:
            pids.append(int(proc.name))
    return pids


def test_ray_batch_completes_when_a_worker_is_killed(local_ray, cli_rows, tmp_path):
    import sensorless.ray

    out = tmp_path / "killed.jsonl"
    outcome = {}
    runner = threading.Thread(
        target=lambda: outcome.setdefault("summary", sensorless.ray.batch("datasets/", out, chunk=1))
    )
    runner.start()
    killed = None
    while runner.is_alive() and killed is None:
        # Kill a worker once rows are arriving, while others are still to come.
        pids = worker_pids()
        if pids and out.exists() and len(out.read_text().splitlines()) >= 2:
            killed = pids[0]
            os.kill(killed, signal.SIGKILL)
        time.sleep(0.01)
    runner.join()
    assert killed is not None, "the batch finished before a worker could be killed"
    assert outcome["summary"]["parts"] == len(cli_rows)
    assert rows(out) == cli_rows


def test_the_job_array_script_and_merge_give_the_cli_rows(cli_rows, tmp_path):
    env = dict(os.environ, PATH=f"{Path(cli()).parent}{os.pathsep}{os.environ['PATH']}")
    for k in range(3):
        env.update(SLURM_ARRAY_TASK_ID=str(k), SLURM_ARRAY_TASK_COUNT="3")
        done = subprocess.run(["bash", "examples/slurm_batch.sh", "datasets/", str(tmp_path)],
                              cwd=ROOT, env=env, capture_output=True, text=True, check=False)
        assert done.returncode == 0, done.stderr
    merged = tmp_path / "library.jsonl"
    shards = sorted(str(p) for p in tmp_path.glob("shard-*.jsonl"))
    done = run_cli("merge", str(merged), *shards)
    assert done.returncode == 0, done.stderr
    assert rows(merged) == cli_rows


def test_the_quick_start_example_runs(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "poses.png"
    done = subprocess.run([sys.executable, "examples/python_quickstart.py", "-o", str(out)],
                          cwd=ROOT, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert "plan found" in done.stdout and out.stat().st_size > 0
