"""Type stubs of the ``cdpr`` package."""

import os
from typing import Any, Mapping, Sequence

import numpy as np
import numpy.typing as npt
import polars as pl

KINDS: tuple[str, ...]
AXES: dict[str, tuple[str, ...]]

_ArrayLike = npt.ArrayLike

class Robot:
    kind: str
    anchors: list[list[float]]
    attach: list[list[float]] | None
    cable: dict[str, float]
    cables: list[dict[str, float]] | None
    mass: float
    g: float
    def __init__(
        self,
        kind: str,
        anchors: Sequence[Sequence[float]],
        attach: Sequence[Sequence[float]] | None = None,
        cable: Mapping[str, float] | None = None,
        cables: Sequence[Mapping[str, float]] | None = None,
        *,
        mass: float,
        g: float = 9.81,
    ) -> None: ...
    @property
    def spatial(self) -> bool: ...
    @property
    def axes(self) -> tuple[str, ...]: ...
    def spec_dict(self, options: Mapping[str, Any]) -> dict[str, Any]: ...
    def evaluate(
        self,
        x: _ArrayLike,
        y: _ArrayLike,
        z: _ArrayLike | None = None,
        *,
        phi_deg: float = 0.0,
        rpy_deg: Sequence[float] = (0.0, 0.0, 0.0),
        wrench: Mapping[str, float] | None = None,
        policy: str = "max-stiffness",
        stiffness: str = "complete",
        failure: str | None = None,
        threads: int | None = None,
        as_frame: bool = False,
    ) -> dict[str, np.ndarray] | pl.DataFrame: ...

class Spec:
    text: str
    file: str
    name: str
    def __init__(self, text: str, file: str = "<spec>") -> None: ...
    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> Spec: ...
    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Spec: ...
    def plan(self) -> dict[str, Any]: ...

def sweep(
    spec_or_path: Spec | str | os.PathLike[str],
    out: str | os.PathLike[str] = "lake",
    threads: int | None = None,
    shard: str | None = None,
    progress: bool = True,
) -> dict[str, Any]: ...
def scan(lake_dir: str | os.PathLike[str], table: str = "jobs") -> pl.LazyFrame: ...
def optimize(
    spec_or_path: Spec | str | os.PathLike[str],
    seed: int | None = None,
    out: str | os.PathLike[str] = "lake",
    threads: int | None = None,
) -> dict[str, Any]: ...
def import_robot(
    path: str | os.PathLike[str], name: str | None = None, cable_set: str | None = None
) -> str: ...
