"""Type stubs of the sensorless package (module doc in __init__.py)."""

import os
from typing import Any, Dict, Optional, Protocol, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class _MeshLike(Protocol):
    vertices: Any
    faces: Any

Part = Union[str, os.PathLike, Tuple[npt.ArrayLike, npt.ArrayLike], _MeshLike]
Inputs = Union[str, os.PathLike, Sequence[Union[str, os.PathLike]]]

class SensorlessError(Exception):
    kind: str
    message: str
    def __init__(self, kind: str, message: str) -> None: ...

def analyze(part: Part, *, name: Optional[str] = None, **options: Any) -> Dict[str, Any]: ...
def plan(part: Part, *, name: Optional[str] = None, **options: Any) -> Dict[str, Any]: ...
def graph(part: Part, *, name: Optional[str] = None, **options: Any) -> Dict[str, Any]: ...
def batch(
    inputs: Inputs,
    output: Union[str, os.PathLike] = "results.jsonl",
    *,
    resume: bool = False,
    overwrite: bool = False,
    **options: Any,
) -> Dict[str, Any]: ...
