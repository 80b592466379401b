import os
from typing import Any, Dict, Optional, Sequence, Union

def batch(
    inputs: Union[str, os.PathLike, Sequence[Union[str, os.PathLike]]],
    output: Union[str, os.PathLike] = "results.jsonl",
    *,
    chunk: int = 4,
    max_retries: int = 3,
    progress: Optional[bool] = None,
    parquet: Optional[Union[str, os.PathLike]] = None,
    **options: Any,
) -> Dict[str, Any]: ...
