"""Part libraries beyond one machine: the CLI's batch as Ray tasks.

``batch(inputs, output, ...)`` finds the parts as the CLI does (folders searched recursively,
files as given), skips those whose rows ``output`` already holds for the same file contents and
options (the CLI's resume key: canonical path, SHA-256 of the file, options fingerprint), and
analyses the rest as Ray tasks of ``chunk`` parts each. Rows are appended to ``output`` as tasks
finish (one JSON line per part, the CLI's rows), so a run that is stopped loses only the parts in
flight and ``batch`` again resumes it. When every part has a row the file is rewritten in the
CLI's order (by path), so that it equals ``sensorless batch``'s output but for timing. It holds
the CLI's lock on ``output`` meanwhile: a second writer, Ray batch or CLI, is refused. Ray
retries a task whose worker dies (``max_retries``); with ``parquet=`` the rows are also written as
a Parquet table (needs pyarrow).

It runs unchanged on a laptop (``ray.init()`` starts a local Ray) and on a cluster
(``ray.init(address="auto")`` or ``RAY_ADDRESS``): every worker must see the part files at the same
paths (a shared file system) and have this package installed. For job arrays without Ray
(Slurm, Kubernetes Indexed Jobs) use the CLI's ``--shard K/N`` and ``merge``
(``examples/slurm_batch.sh``).
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any, Dict, List, Optional, Sequence, Union

from . import SensorlessError, _call, _native, _options, _paths, _BATCH

__all__ = ["batch"]


def _analyse_chunk(parts: List[str], options: str, cwd: str) -> List[str]:
    # Rows name parts by the paths as the driver found them, which may be relative to its working
    # directory; Ray starts workers elsewhere.
    if not os.path.isdir(cwd):
        raise SensorlessError(
            "batch",
            f"the part paths are relative to {cwd}, which this worker does not have: "
            "give the inputs as absolute paths on a file system every worker shares",
        )
    os.chdir(cwd)
    # Each task's rows use one core: Ray schedules the tasks over the cores.
    return _call(_native.batch_rows, parts, options)


def batch(
    inputs: Union[str, os.PathLike, Sequence[Union[str, os.PathLike]]],
    output: Union[str, os.PathLike] = "results.jsonl",
    *,
    chunk: int = 4,
    max_retries: int = 3,
    progress: Optional[bool] = None,
    parquet: Optional[Union[str, os.PathLike]] = None,
    **options: Any,
) -> Dict[str, Any]:
    """Analyse every part under ``inputs`` as Ray tasks into ``output`` (module doc); returns the
    summary document of all its rows, as ``sensorless batch --json`` prints it.

    ``options`` are :func:`sensorless.batch`'s (``jobs`` is fixed to 1 per task). ``progress``
    shows a bar on standard error (default: when it is a terminal). Calls ``ray.init()`` when Ray
    is not initialised yet.
    """
    import ray

    if chunk < 1:
        raise SensorlessError("options", f"chunk must be at least 1, got {chunk}")
    options = dict(options)
    if options.get("jobs", 1) != 1:
        raise SensorlessError("options", "jobs is 1 per Ray task; scale with the cluster instead")
    options["jobs"] = 1
    native_options = _options(options, _BATCH, "batch")
    output = os.fspath(output)
    # The CLI's lock on the output: one writer at a time, whichever tool it is.
    lock = _call(_native.lock_output, output)
    try:
        return _run(ray, inputs, output, native_options, chunk, max_retries, progress, parquet)
    finally:
        lock.release()


def _run(ray, inputs, output, native_options, chunk, max_retries, progress, parquet):
    """The batch of :func:`batch` once its output is locked."""
    todo, kept = _call(_native.batch_pending, _paths(inputs), output, native_options)
    # The kept rows first, as the CLI's resume writes them; the new rows are appended as they come.
    tmp = output + ".partial"
    with open(tmp, "w", encoding="utf-8") as f:
        for line in kept:
            f.write(line + "\n")
    os.replace(tmp, output)

    if not ray.is_initialized():
        ray.init()
    task = ray.remote(num_cpus=1, max_retries=max_retries)(_analyse_chunk)
    chunks = [todo[i : i + chunk] for i in range(0, len(todo), chunk)]
    cwd = os.getcwd()
    pending = [task.remote(c, native_options, cwd) for c in chunks]
    show = sys.stderr.isatty() if progress is None else progress
    done_parts = 0
    with open(output, "a", encoding="utf-8") as out:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                rows = ray.get(ref)
                for line in rows:
                    out.write(line + "\n")
                out.flush()
                os.fsync(out.fileno())
                done_parts += len(rows)
            if show:
                print(f"\r{done_parts}/{len(todo)} parts", end="", file=sys.stderr, flush=True)
    if show:
        print(file=sys.stderr)
    _sort_rows(output)
    if parquet is not None:
        _write_parquet(output, os.fspath(parquet))
    return json.loads(_call(_native.batch_summary, output))


def _sort_rows(output: str) -> None:
    """Rewrites ``output`` in the CLI's row order (by the ``path`` field), atomically."""
    with open(output, encoding="utf-8") as f:
        lines = [l for l in f.read().splitlines() if l.strip()]
    lines.sort(key=lambda l: json.loads(l)["path"])
    tmp = output + ".sorted"
    with open(tmp, "w", encoding="utf-8") as f:
        f.writelines(l + "\n" for l in lines)
    os.replace(tmp, output)


def _write_parquet(output: str, path: str) -> None:
    """The rows as a Parquet table, one column per top-level field of a row (``path``,
    ``status``, ``seconds``, ``content``, ``options``, ``analysis``, ``findings``, ``error``, …):
    scalars as they are, objects (``analysis``, ``findings``, ``error``, whose shapes vary by part)
    as their JSON text; null where a row has no such field. Written beside ``path`` and renamed
    into place."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise SensorlessError("options", "parquet= needs pyarrow (pip install pyarrow)") from e
    rows = []
    with open(output, encoding="utf-8") as f:
        for line in f:
            if line.strip():
                rows.append(json.loads(line))
    names: List[str] = []
    for row in rows:
        names.extend(k for k in row if k not in names)
    def cell(v):
        return json.dumps(v) if isinstance(v, (dict, list)) else v
    columns = {k: [cell(r.get(k)) for r in rows] for k in names}
    tmp = path + ".partial"
    pq.write_table(pa.table(columns), tmp)
    os.replace(tmp, path)
