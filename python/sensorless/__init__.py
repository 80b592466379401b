"""sensorless: can a part be put into one known pose without sensors, and how?

The Python face of the `sensorless` Rust library: the same analyses as the command-line tool,
returning its JSON documents (schema in the repository's ``docs/schema.md``) as dicts, with numpy
arrays where a user expects them (stable poses' ``normal``, ``polygon`` and ``transform``, the
4 x 4 rigid transform from the part frame to the pose's table frame, and the plan's final
``transform`` into its jaw frame). The work runs in Rust with the GIL released, so threads analyse in parallel.

A part is a path to a mesh file (STL, OBJ, OFF, PLY), a ``(vertices, faces)`` pair of arrays
(n x 3 floats, m x 3 vertex indices of closed, outward-facing triangles) or any object with
``.vertices`` and ``.faces`` (a ``trimesh.Trimesh``).

Keyword options are the CLI's flags with underscores, angles in degrees as the flags take them:

* part: ``units`` ("m", "mm", "in", "auto"), ``com`` (x, y, z), ``part_tolerance``,
  ``com_uncertainty`` (relative to the diagonal), ``coplanar_distance``, ``coplanar_angle``,
  ``marginal``, ``memory_budget`` (MiB);
* device: ``max_tilt``, ``tilt_model`` ("rolling", "pivot"), ``jaw_after_tilt`` ("stays",
  "far_side"), ``jaw_accuracy``, ``tilt_accuracy``, ``accuracy`` (degrees), ``jaw_friction``,
  ``jaw_height`` and ``jaw_width`` (relative to the diagonal), ``table_friction``,
  ``release_yaw`` (degrees), ``jaw_speed`` (diagonals per second of the part scaled to a 1 m
  diagonal, as the CLI's ``--jaw-speed``);
* ``analyze``: ``stability_copies``, ``pareto``, ``nearby`` (for a part without a plan, the
  plan on each device one setting away), ``drops`` (simulated drops), ``simulate`` (simulated
  executions of the plan);
* ``plan``: ``margin`` (default True), ``pareto``, ``nearby``, ``robust``;
* ``graph``: ``alpha_t`` (degrees, as the CLI's ``--alpha-t``);
* ``margin``: ``vertex_weight`` (relative to the diagonal);
* the simulator (``drop``, ``simulate``): ``trials``, ``seed``, ``restitution``, ``time_step``,
  ``max_time`` (seconds), ``solver_iterations`` (the constraint solver's substeps per time step,
  as the CLI's ``--solver-iterations``); ``drop`` also ``table_friction``, ``height`` (diagonals), ``speed``
  (diagonals per second), ``spin`` (degrees per second); ``simulate`` the device's options and
  ``noise_angle`` (degrees), ``noise_com`` (relative to the diagonal), ``grip_force`` (part
  weights, as the CLI's ``--grip-force``);
* ``batch``: the analysis options and ``jobs``, ``timeout_per_part`` (seconds), ``recompute``.

Errors raise :class:`SensorlessError`, whose ``kind`` is the error kind of the CLI's error
documents (``open_mesh``, ``truncated``, ``flat_hull``, …), ``options`` for a bad option.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Iterable, List, Optional, Sequence, Union

import numpy as np

from . import _native

__all__ = [
    "SensorlessError",
    "analyze",
    "plan",
    "graph",
    "margin",
    "drop",
    "simulate",
    "export",
    "report",
    "batch",
    "__version__",
]

__version__ = _native.version()


class SensorlessError(Exception):
    """An error of the sensorless library: ``kind`` (a stable snake_case name) and ``message``."""

    def __init__(self, kind: str, message: str):
        super().__init__(f"{kind}: {message}")
        self.kind = kind
        self.message = message

    def __reduce__(self):
        # Pickled (by Ray, multiprocessing) as its two fields, not as the formatted text.
        return (SensorlessError, (self.kind, self.message))


_PART = {
    "units",
    "com",
    "part_tolerance",
    "com_uncertainty",
    "coplanar_distance",
    "coplanar_angle",
    "marginal",
    "memory_budget",
}
_DEVICE = {
    "max_tilt",
    "tilt_model",
    "jaw_after_tilt",
    "jaw_accuracy",
    "tilt_accuracy",
    "accuracy",
    "jaw_friction",
    "jaw_height",
    "jaw_width",
    "table_friction",
    "release_yaw",
    "jaw_speed",
}
_ANALYZE = _PART | _DEVICE | {"stability_copies", "pareto", "nearby", "drops", "simulate"}
_PLAN = _PART | _DEVICE | {"margin", "pareto", "nearby", "robust"}
_GRAPH = _PART | _DEVICE | {"alpha_t"}
_BATCH = _ANALYZE | {"jobs", "timeout_per_part", "recompute"}
_MARGIN = _PART | _DEVICE | {"vertex_weight"}
_PLAN_DEVICE = _PART | _DEVICE
_PHYSICS = {"trials", "seed", "restitution", "time_step", "solver_iterations", "max_time"}
_DROP = _PART | _PHYSICS | {"table_friction", "height", "speed", "spin"}
_SIMULATE = _PART | _DEVICE | _PHYSICS | {"noise_angle", "noise_com", "grip_force"}


def _options(options: Dict[str, Any], allowed: set, command: str) -> str:
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise SensorlessError(
            "options",
            f"{command}() got unknown option(s) {', '.join(unknown)}; it takes {', '.join(sorted(allowed))}",
        )
    clean = {}
    for k, v in options.items():
        if v is None:
            continue
        if k == "com":
            v = [float(x) for x in np.asarray(v, dtype=float).reshape(3)]
        elif isinstance(v, np.generic):
            v = v.item()
        clean[k] = v
    return json.dumps(clean)


def _source(part: Any, name: Optional[str]):
    """The native form of a part: a path, or (vertex bytes, face bytes, name)."""
    if isinstance(part, (str, os.PathLike)):
        return os.fspath(part)
    if hasattr(part, "vertices") and hasattr(part, "faces"):
        vertices, faces = part.vertices, part.faces
    elif isinstance(part, (tuple, list)) and len(part) == 2:
        vertices, faces = part
    else:
        raise SensorlessError(
            "options",
            "a part is a path, a (vertices, faces) pair of arrays, or an object with .vertices and .faces",
        )
    v = np.ascontiguousarray(vertices, dtype="<f8")
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3:
        raise SensorlessError("options", f"vertices must be n x 3, got shape {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise SensorlessError("options", f"faces must be m x 3 triangles, got shape {f.shape}")
    if f.size and (not np.issubdtype(f.dtype, np.integer) or f.min() < 0 or f.max() >= len(v)):
        raise SensorlessError(
            "options", f"faces must be integer indices into the {len(v)} vertices"
        )
    f = np.ascontiguousarray(f, dtype="<u4")
    return (v.tobytes(), f.tobytes(), name or "<array>")


def _call(fn, *args):
    try:
        return fn(*args)
    except _native.NativeError as e:
        kind, message = e.args[0] if len(e.args) == 1 else e.args
        raise SensorlessError(kind, message) from None


def _arrays(doc: Dict[str, Any]) -> Dict[str, Any]:
    """Stable poses' normals, polygons and transforms, and the plan's final and partial
    transforms, as numpy arrays."""
    for pose in doc.get("stable_poses", []) or []:
        if "normal" in pose:
            pose["normal"] = np.asarray(pose["normal"], dtype=float)
        if "polygon" in pose:
            pose["polygon"] = np.asarray(pose["polygon"], dtype=float).reshape(-1, 2)
        if "transform" in pose:
            pose["transform"] = np.asarray(pose["transform"], dtype=float)
    plan = doc.get("plan") if "stable_poses" in doc else doc
    if isinstance(plan, dict):
        final = plan.get("final")
        if isinstance(final, dict) and final.get("transform") is not None:
            final["transform"] = np.asarray(final["transform"], dtype=float)
        partial = (plan.get("without_plan") or {}).get("partial") or {}
        for f in partial.get("finals", []) or []:
            if f.get("transform") is not None:
                f["transform"] = np.asarray(f["transform"], dtype=float)
    return doc


def analyze(part: Any, *, name: Optional[str] = None, **options: Any) -> Dict[str, Any]:
    """The ``sensorless analyze --json`` document of ``part`` (a dict; module doc for options).

    ``name`` labels an in-memory mesh in the document and in messages (default ``<array>``).
    """
    doc = _call(_native.analyze, _source(part, name), _options(options, _ANALYZE, "analyze"))
    return _arrays(json.loads(doc))


def plan(part: Any, *, name: Optional[str] = None, **options: Any) -> Dict[str, Any]:
    """The ``sensorless plan --json`` document of ``part``: the shortest plan, its margins, the
    paper's plan beside it, the tolerances (module doc for options)."""
    doc = _call(_native.plan, _source(part, name), _options(options, _PLAN, "plan"))
    return _arrays(json.loads(doc))


def graph(part: Any, *, name: Optional[str] = None, **options: Any) -> Dict[str, Any]:
    """The ``sensorless graph --json`` document of ``part``: the stable-state transference graph
    G_S(alpha_T) at ``alpha_t`` (degrees), else at the alpha_T the paper's Theorem chooses."""
    doc = _call(_native.graph, _source(part, name), _options(options, _GRAPH, "graph"))
    return json.loads(doc)


def _plan(plan: Any):
    """The native form of a plan: None, or (JSON text, name) from a plan document (a dict as
    :func:`plan` returns it, or any mapping with ``steps``, ``final`` and ``goal``) or a path to
    a ``plan --json`` file."""
    if plan is None:
        return None
    if isinstance(plan, (str, os.PathLike)):
        path = os.fspath(plan)
        try:
            with open(path, encoding="utf-8") as f:
                return (f.read(), path)
        except OSError as e:
            raise SensorlessError("options", f"plan: cannot read {path}: {e}") from None
    if isinstance(plan, dict):
        return (json.dumps(plan, default=_plain), "given")
    raise SensorlessError(
        "options", "a plan is a plan document (a dict, as plan() returns) or a path to one"
    )


def _plain(value: Any):
    """numpy values in a document given back as JSON."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def margin(
    part: Any, plan: Any = None, *, name: Optional[str] = None, **options: Any
) -> Dict[str, Any]:
    """The ``sensorless margin --json`` document: the robustness margins of ``plan`` (a plan
    document or a path to one; the shortest plan when None) on ``part``: each error kind alone
    and jointly, the re-centred plan and the Monte Carlo check."""
    doc = _call(
        _native.margin, _source(part, name), _plan(plan), _options(options, _MARGIN, "margin")
    )
    return json.loads(doc)


def drop(part: Any, *, name: Optional[str] = None, **options: Any) -> Dict[str, Any]:
    """The ``sensorless drop --json`` document: ``trials`` simulated drops of ``part`` in random
    orientations, the dynamic resting-pose distribution with Wilson intervals and its total
    variation to the quasi-static estimators."""
    doc = _call(_native.drop, _source(part, name), _options(options, _DROP, "drop"))
    return json.loads(doc)


def simulate(
    part: Any, plan: Any = None, *, name: Optional[str] = None, **options: Any
) -> Dict[str, Any]:
    """The ``sensorless simulate --json`` document: ``plan`` (a plan document or a path to one;
    the shortest verified plan when None) executed ``trials`` times in the rigid-body simulator
    from random drops, with errors uniform within ``noise_angle`` and ``noise_com``: the success
    rate with its Wilson interval and the failure modes."""
    doc = _call(
        _native.simulate,
        _source(part, name),
        _plan(plan),
        _options(options, _SIMULATE, "simulate"),
    )
    return json.loads(doc)


def export(
    part: Any,
    output: Union[str, os.PathLike],
    pose: Optional[int] = None,
    *,
    name: Optional[str] = None,
    **options: Any,
) -> Dict[str, Any]:
    """The ``sensorless export --json`` document: writes ``part`` to ``output`` (.stl, .obj,
    .off or .ply) as it rests on hull face ``pose`` (one of ``analyze``'s ``stable_poses``), in
    that face's table frame, or, when ``pose`` is None, in the final pose of the shortest plan
    for the device options, in its jaw frame (the jaw's face the plane y = 0)."""
    doc = _call(
        _native.export,
        _source(part, name),
        os.fspath(output),
        pose,
        _options(options, _PLAN_DEVICE, "export"),
    )
    out = json.loads(doc)
    out["transform"] = np.asarray(out["transform"], dtype=float)
    return out


def report(
    part: Any,
    output: Union[str, os.PathLike],
    *,
    alpha_t: Optional[float] = None,
    name: Optional[str] = None,
    **options: Any,
) -> Dict[str, Any]:
    """The ``sensorless report --json`` document (the review document): writes the part's
    self-contained HTML review report to ``output``; ``alpha_t`` (degrees) chooses the
    transference graph drawn; the options are ``analyze``'s."""
    doc = json.loads(
        _call(
            _native.report,
            _source(part, name),
            os.fspath(output),
            alpha_t,
            _options(options, _ANALYZE, "report"),
        )
    )
    _arrays(doc["analysis"])
    return doc


def batch(
    inputs: Union[str, os.PathLike, Sequence[Union[str, os.PathLike]]],
    output: Union[str, os.PathLike] = "results.jsonl",
    *,
    resume: bool = False,
    overwrite: bool = False,
    **options: Any,
) -> Dict[str, Any]:
    """The CLI's ``batch``: every part under ``inputs`` (folders searched recursively, files taken
    as given) analysed into ``output`` (one JSON row per part, as the CLI writes them), returning
    the summary document. ``resume`` keeps the rows of an earlier run with the same options and
    file contents; ``overwrite`` replaces ``output``; otherwise an existing ``output`` is an error.
    """
    if resume and overwrite:
        raise SensorlessError("options", "resume and overwrite exclude each other")
    mode = "resume" if resume else "overwrite" if overwrite else "new"
    summary = _call(
        _native.batch,
        _paths(inputs),
        os.fspath(output),
        mode,
        _options(options, _BATCH, "batch"),
    )
    return json.loads(summary)


def _paths(inputs) -> List[str]:
    if isinstance(inputs, (str, os.PathLike)):
        return [os.fspath(inputs)]
    return [os.fspath(p) for p in inputs]
