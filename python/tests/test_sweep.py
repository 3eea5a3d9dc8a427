"""cdpr.sweep equals `cdpr sweep` row for row; Spec and plan; cdpr.scan counts each job
once at every stage of an interrupted compaction (staged by hand, as
tests/it/lake_readers.rs stages one: a temp leftover, the merged file renamed in beside
its inputs, inputs partly removed, finished)."""

import shutil

import polars as pl
import pytest

import cdpr

SPEC = """name = "py_sweep"
[robot]
kind = "3t"
mass = 10.0
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [-2.0, -1.5, 3.0]
[[cables]]
rail = { segment = { from = [2.0, -1.5, 2.0], to = [2.0, -1.5, 3.0] } }
at = { start = 0.0, stop = 1.0, step = 0.25 }
[[cables]]
anchor = [2.0, 1.5, 3.0]
[[cables]]
anchor = [-2.0, 1.5, 3.0]
[wrench]
fz = [0.0, -20.0]
[grid]
x = { start = -1.0, stop = 1.0, step = 0.25 }
y = { start = -1.0, stop = 1.0, step = 0.25 }
z = { start = 0.5, stop = 2.5, step = 0.5 }
[output]
poses = true
batch_jobs = 1
"""


@pytest.fixture(scope="module")
def lakes(tmp_path_factory, run_cdpr):
    d = tmp_path_factory.mktemp("sweep")
    spec = d / "py_sweep.toml"
    spec.write_text(SPEC)
    run_cdpr("sweep", spec, "--out", d / "cli", "--quiet")
    summary = cdpr.sweep(spec, out=d / "py", threads=2, progress=True)
    return d, spec, summary


def test_spec_and_plan():
    s = cdpr.Spec(SPEC, "py_sweep.toml")
    p = s.plan()
    assert (p["name"], p["kind"], p["jobs"], p["batches"]) == ("py_sweep", "3t", 10, 10)
    assert p["poses_per_job"] == 9 * 9 * 5
    assert [d for d in p["odometer"] if d[1] > 1] == [("cables[1].at", 5), ("wrench.fz", 2)]
    assert cdpr.Spec.from_dict({
        "name": "py_sweep", "robot": {"kind": "3t", "mass": 10.0},
        "cable": {"E": 57.3e9, "diameter": 0.0015, "tau_min": 5.0, "tau_max": 500.0},
        "cables": [{"anchor": [-2, -1.5, 3]}, {"anchor": [2, -1.5, 3]}, {"anchor": [2, 1.5, 3]}, {"anchor": [-2, 1.5, 3]}],
        "grid": {"x": {"start": -1, "stop": 1, "step": 0.5}, "y": {"start": -1, "stop": 1, "step": 0.5}, "z": 1.5},
    }).plan()["poses"] == 25
    with pytest.raises(ValueError, match=r"py_sweep.toml:23: grid.x.step"):
        cdpr.Spec(SPEC.replace("step = 0.25 }\ny", "step = 0.0 }\ny", 1), "py_sweep.toml")


def test_a_python_sweep_equals_the_cli_lake_row_for_row(lakes):
    d, _, summary = lakes
    assert summary["jobs_computed"] == 10 and summary["poses_computed"] == 10 * 405
    assert summary["lake"].endswith("py/py_sweep")
    for table, by in [("jobs", ["job_id"]), ("poses", ["job_id", "iz", "iy", "ix"])]:
        cli = pl.read_parquet(d / "cli" / "py_sweep" / table / "*.parquet").sort(by)
        py = pl.read_parquet(d / "py" / "py_sweep" / table / "*.parquet").sort(by)
        assert cli.columns == py.columns
        assert cli.equals(py, null_equal=True), table
    # Rerunning resumes: nothing left to compute.
    again = cdpr.sweep(d / "py_sweep.toml", out=d / "py", progress=False)
    assert again["jobs_computed"] == 0 and again["jobs_before"] == 10


def test_scan_counts_each_job_once_through_an_interrupted_compaction(lakes, run_cdpr, tmp_path):
    d = lakes[0]
    pristine = d / "cli" / "py_sweep"
    merged_lake = tmp_path / "merged"
    shutil.copytree(pristine, merged_lake)
    run_cdpr("compact", merged_lake)
    merged = sorted((merged_lake / "jobs").glob("*.parquet"))
    assert len(merged) == 1 and "-b" in merged[0].name[7:]
    lake = tmp_path / "lake"
    shutil.copytree(pristine, lake)
    inputs = sorted((lake / "jobs").glob("*.parquet"))
    assert len(inputs) == 10

    def counted():
        ids = cdpr.scan(lake).select("job_id").collect()["job_id"]
        return ids.len(), ids.n_unique()

    assert counted() == (10, 10)
    # A temp file of the merge (a dot file).
    (lake / "jobs" / ".part-b00000000-b00000009.parquet.tmp").write_bytes(merged[0].read_bytes())
    assert counted() == (10, 10)
    # The merged file renamed in, its inputs all still there: a plain glob counts twice.
    shutil.copy(merged[0], lake / "jobs" / merged[0].name)
    assert pl.scan_parquet(lake / "jobs" / "*.parquet").select(pl.len()).collect().item() == 20
    assert counted() == (10, 10)
    # Inputs partly removed, then all; the temp file gone.
    for f in inputs[:4]:
        f.unlink()
    assert counted() == (10, 10)
    for f in inputs[4:]:
        f.unlink()
    (lake / "jobs" / ".part-b00000000-b00000009.parquet.tmp").unlink()
    assert counted() == (10, 10)
    assert cdpr.scan(lake, "poses").select(pl.len()).collect().item() == 10 * 405
    with pytest.raises(ValueError, match="table"):
        cdpr.scan(lake, "nope")


OPTIMIZE = """name = "small"
[robot]
kind = "2t"
mass = 2.0
[cable]
E = 57.3e9
diameter = 0.0015
lc = 0.3
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [0.0, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 150, stop = 250, step = 5 }
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = { start = 290, stop = 390, step = 5 }
[grid]
x = { start = -1.0, stop = 1.0, step = 0.2 }
y = { start = -1.0, stop = 1.0, step = 0.2 }
[optimize]
objective = "area"
population = 10
generations = 8
polish = { max_evaluations = 20 }
"""


def test_optimize_equals_the_cli(tmp_path, run_cdpr):
    spec = tmp_path / "small.toml"
    spec.write_text(OPTIMIZE)
    run_cdpr("optimize", spec, "--out", tmp_path / "cli", "--seed", 7, "--quiet")
    o = cdpr.optimize(spec, seed=7, out=tmp_path / "py", threads=2)
    assert o["generations"] > 0 and len(o["best_x"]) == 2
    cli_best = (tmp_path / "cli" / "small" / "optimize" / "best.toml").read_text()
    assert open(o["best"]).read() == cli_best
    cli_h = pl.read_parquet(tmp_path / "cli" / "small" / "optimize" / "history.parquet")
    assert pl.read_parquet(o["history"]).equals(cli_h, null_equal=True)
    with pytest.raises(ValueError, match="optimize"):
        cdpr.optimize(cdpr.Spec(OPTIMIZE.split("[optimize]")[0], "small.toml"), seed=1, out=tmp_path)
