"""cdpr from Python: the complete stiffness of cable-driven parallel robots.

The numbers come from the Rust kernel (``cdpr._core``, built with PyO3); this package
turns numpy inputs into the kernel's calls and its columns back into numpy arrays or
polars frames. Every input is checked by cdpr's own spec layer, so a bad value raises
``ValueError`` with the message ``cdpr plan`` would print, naming the field.

* ``Robot(kind, anchors, attach=None, cable=None, cables=None, *, mass, g=9.81)`` and
  ``robot.evaluate(x, y, z=None, ...)``: vectorised pose evaluation (GIL released,
  rayon threads), bit-identical to a lake's poses table;
* ``Spec.from_file(path)``, ``Spec.from_dict(d)``, ``spec.plan()``;
* ``sweep(spec_or_path, out="lake", ...)``: ``cdpr sweep`` with a progress line;
* ``scan(lake_dir, table="jobs")``: a polars LazyFrame over the part files cdpr reads;
* ``optimize(spec_or_path, seed=None, out="lake")``: ``cdpr optimize`` (GA + polish);
* ``import_robot(path)``: ``cdpr import`` (CASPR XML, WireX ``.wcrfx``) as spec text.
"""

from __future__ import annotations

import math
import os
import sys
import time
import tomllib
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from . import _core

__all__ = ["Robot", "Spec", "sweep", "scan", "optimize", "import_robot", "KINDS", "AXES"]

#: Robot kinds, as in a spec's ``[robot] kind``.
KINDS = ("2t", "1r2t", "3t", "3r3t")
#: The axes of K and C for each kind (their ``k_<row><col>`` column names).
AXES = {
    "2t": ("x", "y"),
    "1r2t": ("x", "y", "rz"),
    "3t": ("x", "y", "z"),
    "3r3t": ("x", "y", "z", "rx", "ry", "rz"),
}
_INDEX_COLUMNS = ("job_id", "ix", "iy", "iz")


# ---- TOML text from Python values (the spec layer reads it) ----

def _toml_value(v: Any) -> str:
    if isinstance(v, bool) or isinstance(v, np.bool_):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (Sequence, np.ndarray)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ValueError(f"{v!r}: not a number, string, list or table")


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else _toml_value(k)


def _toml(d: Mapping[str, Any]) -> str:
    """TOML text of a spec dict: scalars first, then tables, then arrays of tables."""
    lines = []
    tables = []
    for k, v in d.items():
        if isinstance(v, Mapping):
            tables.append((k, v))
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, Mapping) for x in v):
            tables.append((k, v))
        else:
            lines.append(f"{_key(k)} = {_toml_value(v)}")
    for k, v in tables:
        if isinstance(v, Mapping):
            lines.append(f"[{_key(k)}]")
            lines.extend(f"{_key(a)} = {_toml_value(b)}" for a, b in v.items())
        else:
            for entry in v:
                lines.append(f"[[{_key(k)}]]")
                lines.extend(f"{_key(a)} = {_toml_value(b)}" for a, b in entry.items())
    return "\n".join(lines) + "\n"


# ---- Robot ----

class Robot:
    """A cable robot, validated like a spec's ``[robot]``, ``[cable]`` and ``[[cables]]``.

    ``kind``: ``"2t"``, ``"1r2t"``, ``"3t"`` or ``"3r3t"``. ``anchors``: one point per
    cable (``[x, y]`` planar, ``[x, y, z]`` spatial, m). ``attach``: platform-frame
    attachments, required for 1r2t/3r3t, refused for 2t/3t. ``cable``: the ``[cable]``
    fields shared by every cable (``E``, ``diameter`` or ``area``, ``lc``, ``tau_min``,
    ``tau_max``); ``cables``: per-cable overrides (a list of dicts, or None). ``mass``
    (kg) and ``g`` (m/s^2; gravity along -Y planar, -Z spatial).

    Raises ``ValueError`` with the spec layer's message, naming the field (for example
    ``cables[2].anchor``).
    """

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
    ) -> None:
        self.kind = kind
        self.anchors = [list(map(float, a)) for a in anchors]
        self.attach = None if attach is None else [list(map(float, b)) for b in attach]
        self.cable = dict(cable or {})
        if cables is not None and len(cables) != len(self.anchors):
            raise ValueError(
                f"cables: {len(cables)} entries for {len(self.anchors)} anchors: give one per cable"
            )
        self.cables = [dict(c) for c in cables] if cables is not None else None
        self.mass = mass
        self.g = g
        _core.check_spec(self._spec_text({}), "cdpr.Robot")

    @property
    def spatial(self) -> bool:
        return self.kind in ("3t", "3r3t")

    @property
    def axes(self) -> tuple[str, ...]:
        return AXES[self.kind]

    def spec_dict(self, options: Mapping[str, Any]) -> dict[str, Any]:
        """The sweep spec (as a dict) of one job of this robot with ``options``."""
        entries = []
        for k, a in enumerate(self.anchors):
            e: dict[str, Any] = {"anchor": a}
            if self.attach is not None:
                if k >= len(self.attach):
                    raise ValueError(
                        f"attach: {len(self.attach)} points for {len(self.anchors)} anchors: give one per cable"
                    )
                e["attach"] = self.attach[k]
            if self.cables is not None:
                e.update(self.cables[k])
            entries.append(e)
        d: dict[str, Any] = {
            "name": "python",
            "robot": {"kind": self.kind, "mass": self.mass, "g": self.g},
            "cable": self.cable,
            "cables": entries,
        }
        d.update(options)
        grid: dict[str, Any] = {
            "x": {"start": 0.0, "stop": 0.0, "step": 1.0},
            "y": {"start": 0.0, "stop": 0.0, "step": 1.0},
        }
        if self.spatial:
            grid["z"] = 0.0
        d["grid"] = grid
        return d

    def _spec_text(self, options: Mapping[str, Any]) -> str:
        return _toml(self.spec_dict(options))

    def _options(self, phi_deg, rpy_deg, wrench, policy, stiffness, failure) -> dict[str, Any]:
        o: dict[str, Any] = {}
        platform: dict[str, float] = {}
        if self.kind == "1r2t" or phi_deg != 0:
            platform["phi_deg"] = phi_deg
        if self.kind == "3r3t" or tuple(rpy_deg) != (0, 0, 0):
            if len(rpy_deg) != 3:
                raise ValueError(f"rpy_deg: {len(rpy_deg)} values: give (roll, pitch, yaw) in degrees")
            for name, v in zip(("roll_deg", "pitch_deg", "yaw_deg"), rpy_deg):
                if v != 0 or self.kind == "3r3t":
                    platform[name] = v
        if platform:
            o["platform"] = platform
        if wrench:
            o["wrench"] = dict(wrench)
        if failure is not None:
            o["failure"] = {"modes": [failure]}
        o["analysis"] = {"tension_policy": policy, "stiffness": stiffness}
        return o

    def evaluate(
        self,
        x: Any,
        y: Any,
        z: Any = None,
        *,
        phi_deg: float = 0.0,
        rpy_deg: Sequence[float] = (0.0, 0.0, 0.0),
        wrench: Mapping[str, float] | None = None,
        policy: str = "max-stiffness",
        stiffness: str = "complete",
        failure: str | None = None,
        threads: int | None = None,
        as_frame: bool = False,
    ):
        """Evaluates the robot at the poses ``(x, y[, z])``.

        ``x``, ``y``, ``z``: numpy arrays (or numbers, lists) of any shape, broadcast
        together; ``z`` is required for spatial kinds and refused for planar ones.
        ``phi_deg`` (1r2t) or ``rpy_deg`` (3r3t: roll, pitch, yaw in degrees,
        ``R = Rz(yaw) Ry(pitch) Rx(roll)``); ``wrench``: ``{"fx": ..., "fy": ..., "fz": ...,
        "mx": ..., "my": ..., "mz": ...}`` (N, N m; the kind's components); ``policy``:
        ``"max-stiffness"``, ``"min-norm"`` or ``"centroid"``; ``stiffness``:
        ``"complete"`` or ``"conventional"``; ``failure``: ``"cable:N"`` or
        ``"motor:N@L"``; ``threads``: rayon threads (default: all cores).

        Returns a dict of numpy arrays of the broadcast shape S: ``status`` (str),
        ``tau`` (S + (n,)), ``K`` and ``C`` (S + (M, M)), and every poses-table column
        under its lake name (``x``, ``y``, ``z``, ``kx``, ``ky``, ``kz``, ``krz``,
        ``kappa``, ``k_xy``, ...; NaN where the lake has null). With ``as_frame=True``, a
        polars DataFrame of the poses-table columns instead (one row per pose, C order).
        The GIL is released while the kernel runs.
        """
        if self.spatial and z is None:
            raise ValueError(f"z: required for a {self.kind} robot")
        if not self.spatial and z is not None:
            raise ValueError(f"z: a {self.kind} robot is planar: give x and y only")
        arrays = np.broadcast_arrays(
            *(np.asarray(v, dtype=np.float64) for v in ((x, y) if z is None else (x, y, z)))
        )
        shape = arrays[0].shape
        flat = [np.ascontiguousarray(a.reshape(-1)) for a in arrays]
        if len(flat) == 2:
            flat.append(np.zeros_like(flat[0]))
        text = self._spec_text(self._options(phi_deg, rpy_deg, wrench, policy, stiffness, failure))
        cols = _core.evaluate(text, "cdpr.Robot", flat[0], flat[1], flat[2], threads)
        order = [c for c in cols.pop("__columns__", []) if c not in _INDEX_COLUMNS]
        if as_frame:
            return _frame(cols, order)
        out: dict[str, np.ndarray] = {}
        for name in order:
            v = cols[name]
            if name == "status":
                out[name] = np.asarray(v, dtype=object).reshape(shape)
            elif name == "tau":
                out[name] = v.reshape(shape + (v.shape[1],))
            else:
                out[name] = v.reshape(shape)
        out["K"] = self._matrix(out, "k", shape)
        out["C"] = self._matrix(out, "c", shape)
        return out

    def _matrix(self, cols: Mapping[str, np.ndarray], prefix: str, shape) -> np.ndarray:
        """K or C from the ``k_<row><col>`` columns (planar tables hold the upper triangle)."""
        ax = self.axes
        m = np.empty(shape + (len(ax), len(ax)))
        for i, a in enumerate(ax):
            for j, b in enumerate(ax):
                name = f"{prefix}_{a}{b}"
                if name not in cols:
                    name = f"{prefix}_{b}{a}"
                m[..., i, j] = cols[name]
        return m


def _frame(cols: Mapping[str, Any], order: Sequence[str]):
    import polars as pl

    series = []
    for name in order:
        v = cols[name]
        if name == "status":
            series.append(pl.Series(name, v, dtype=pl.String))
        elif name == "tau":
            s = pl.Series(name, v).cast(pl.List(pl.Float64))
            series.append(s.list.eval(pl.element().fill_nan(None)))
        else:
            series.append(pl.Series(name, v).fill_nan(None))
    return pl.DataFrame(series)


# ---- Spec, plan, sweep ----

class Spec:
    """A sweep spec (the TOML of ``cdpr sweep``), checked by cdpr's spec layer.

    ``Spec.from_file(path)`` reads a file; ``Spec.from_dict(d)`` takes the TOML's
    structure as a dict (``{"name": ..., "robot": {...}, "cables": [{...}, ...], ...}``).
    Errors raise ``ValueError`` naming file, line and field.
    """

    def __init__(self, text: str, file: str = "<spec>") -> None:
        _core.check_spec(text, file)
        self.text = text
        self.file = file
        self.name: str = tomllib.loads(text)["name"]

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> "Spec":
        p = Path(path)
        return cls(p.read_text(), str(p))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Spec":
        return cls(_toml(d), "<dict>")

    def plan(self) -> dict[str, Any]:
        """What ``cdpr plan`` shows: name, kind, cables, jobs, poses_per_job, poses,
        batch_jobs, batches and the odometer ``[(field, values), ...]``."""
        return _core.plan(self.text, self.file)

    def __repr__(self) -> str:
        return f"Spec({self.name!r}, file={self.file!r})"


def _spec(spec_or_path: "Spec | str | os.PathLike[str]") -> Spec:
    return spec_or_path if isinstance(spec_or_path, Spec) else Spec.from_file(spec_or_path)


def sweep(
    spec_or_path: "Spec | str | os.PathLike[str]",
    out: str | os.PathLike[str] = "lake",
    threads: int | None = None,
    shard: str | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Runs the sweep into ``out/<name>/`` as ``cdpr sweep`` does (resuming a lake of the
    same spec; ``[[plots]]`` are not drawn) and returns the summary: lake, spec_hash,
    jobs_total, jobs_computed, poses_computed, degenerate, batches_written, elapsed_s,
    resumed. ``shard``: ``"K/N"``. ``progress``: a progress line on stderr (a terminal
    or a notebook), updated while the kernel runs without the GIL."""
    spec = _spec(spec_or_path)
    run = _core.start_sweep(spec.text, spec.file, os.fspath(out), threads, shard)
    shown = False
    while True:
        done, total, jobs, jobs_total, finished = run.progress()
        if progress and total:
            pct = 100.0 * done / total
            sys.stderr.write(f"\r{spec.name}: {done:,}/{total:,} poses ({pct:5.1f} %), {jobs:,}/{jobs_total:,} jobs")
            sys.stderr.flush()
            shown = True
        if finished:
            break
        time.sleep(0.1)
    if shown:
        sys.stderr.write("\n")
    return run.join()


def scan(lake_dir: str | os.PathLike[str], table: str = "jobs"):
    """A polars LazyFrame over the part files of ``lake_dir/<table>/`` that cdpr's own
    readers use: dot files (temporary) and the inputs of a compaction that a merged file
    supersedes are left out, so each job counts once at every stage of a compaction."""
    import polars as pl

    if table not in ("jobs", "poses"):
        raise ValueError(f'table: "{table}": the lake has "jobs" and "poses"')
    files, _superseded = _core.part_files(os.path.join(os.fspath(lake_dir), table))
    if not files:
        raise ValueError(f"{os.path.join(os.fspath(lake_dir), table)}: no part files: run the sweep first")
    return pl.scan_parquet(files)


def optimize(
    spec_or_path: "Spec | str | os.PathLike[str]",
    seed: int | None = None,
    out: str | os.PathLike[str] = "lake",
    threads: int | None = None,
) -> dict[str, Any]:
    """``cdpr optimize``: searches the spec's swept fields (its ``[optimize]`` table) for
    the best map, writing ``out/<name>/optimize/history.parquet`` and ``best.toml`` as
    the CLI does (the same seed gives the same result on any thread count). Returns
    best_x, best_value, ga_best_value, ga_evaluations, polish_evaluations, generations,
    wall_s and the two paths (history, best)."""
    spec = _spec(spec_or_path)
    return _core.optimize(spec.text, spec.file, os.fspath(out), seed, threads)


def import_robot(
    path: str | os.PathLike[str], name: str | None = None, cable_set: str | None = None
) -> str:
    """``cdpr import``: the sweep spec text of a CASPR model (``*_cables.xml`` with its
    ``*_bodies.xml``) or a WireX ``.wcrfx``; its header says what was taken, guessed and
    ignored. Raises ``ValueError`` naming the element it cannot map."""
    return _core.import_robot(os.fspath(path), name, cable_set)
