"""Type stubs of the extension module ``cdpr._core`` (Rust, PyO3)."""

from typing import Any

import numpy as np
import numpy.typing as npt

VERSION: str

def check_spec(text: str, file: str) -> None:
    """Validates spec text; ValueError with the spec layer's ``file:line: field`` message."""

def plan(text: str, file: str) -> dict[str, Any]:
    """The facts ``cdpr plan`` prints."""

def evaluate(
    text: str,
    file: str,
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    z: npt.NDArray[np.float64],
    threads: int | None = None,
) -> dict[str, Any]:
    """Poses-table columns of job 0 of the spec at the 1-D poses (GIL released)."""

class SweepRun:
    def progress(self) -> tuple[int, int, int, int, bool]:
        """(poses done, poses to do, jobs done, jobs to do, finished)."""
    def join(self) -> dict[str, Any]:
        """Waits for the end; the run's summary."""

def start_sweep(
    text: str, file: str, out: str, threads: int | None = None, shard: str | None = None
) -> SweepRun:
    """Starts a sweep on its own thread (refusals raise ValueError first)."""

def part_files(dir: str) -> tuple[list[str], list[str]]:
    """(effective, superseded) part files of a table folder, as cdpr's readers list them."""

def import_robot(path: str, name: str | None = None, cable_set: str | None = None) -> str:
    """The spec text of a CASPR or WireX robot model."""

def optimize(
    text: str, file: str, out: str, seed: int | None = None, threads: int | None = None
) -> dict[str, Any]:
    """``cdpr optimize`` of the spec; the outcome (GIL released)."""
