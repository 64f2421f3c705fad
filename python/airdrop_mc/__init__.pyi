import os
from typing import Any, Dict, Literal, Mapping, Optional, Tuple, Union, overload

import pyarrow

PathLike = Union[str, os.PathLike[str]]

__version__: str

class InputError(ValueError):
    """Bad input, refused before anything runs or is written."""

    path: str
    value: str
    rule: str

@overload
def simulate(
    scenario: Optional[PathLike] = ...,
    set: Optional[Mapping[str, Any]] = ...,
    seed: int = ...,
    trace: Literal[False] = ...,
    trace_every: int = ...,
) -> Dict[str, Any]: ...
@overload
def simulate(
    scenario: Optional[PathLike] = ...,
    set: Optional[Mapping[str, Any]] = ...,
    seed: int = ...,
    *,
    trace: Literal[True],
    trace_every: int = ...,
) -> Tuple[Dict[str, Any], pyarrow.Table]: ...
def run(
    spec: Optional[PathLike] = ...,
    out: Optional[PathLike] = ...,
    threads: Optional[int] = ...,
    runs: Optional[int] = ...,
    set: Optional[Mapping[str, Any]] = ...,
    resume: bool = ...,
    progress: bool = ...,
    dry_run: bool = ...,
) -> Dict[str, Any]: ...
@overload
def read(out: PathLike, polars: Literal[False] = ..., sort: bool = ...) -> pyarrow.Table: ...
@overload
def read(out: PathLike, polars: Literal[True], sort: bool = ...) -> Any: ...
def metadata(out: PathLike) -> Dict[str, str]: ...
def status(out: PathLike) -> Dict[str, Any]: ...
def compare(dir_a: PathLike, dir_b: PathLike) -> Dict[str, Any]: ...
def sensitivity(
    out: PathLike, outputs: Optional[list] = ..., event: Optional[str] = ...
) -> pyarrow.Table: ...
