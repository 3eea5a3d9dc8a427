"""Robot.evaluate: vectorised == per pose == the CLI's poses table, bit for bit; bad input
raises ValueError naming the field; two threads evaluate at the same time."""

import threading
import time

import numpy as np
import polars as pl
import pytest

import cdpr

IPANEMA_ANCHORS = [[-2.0, 1.5, 2.0], [2.0, 1.5, 2.0], [2.0, -1.5, 2.0], [-2.0, -1.5, 2.0],
                   [-2.0, 1.5, 0.0], [2.0, 1.5, 0.0], [2.0, -1.5, 0.0], [-2.0, -1.5, 0.0]]
IPANEMA_ATTACH = [[-0.06, 0.06, 0.0], [0.06, 0.06, 0.0], [0.06, -0.06, 0.0], [-0.06, -0.06, 0.0]] * 2
ROPE = {"E": 1.1e11, "area": 3.14e-4, "lc": 0.0, "tau_min": 0.0, "tau_max": 720.0}


def ipanema():
    return cdpr.Robot("3r3t", IPANEMA_ANCHORS, IPANEMA_ATTACH, ROPE, mass=25.0)


def crane():
    return cdpr.Robot("3t", [[-2, -1.5, 3], [2, -1.5, 3], [2, 1.5, 3], [-2, 1.5, 3]],
                      cable={"E": 57.3e9, "diameter": 0.0015, "lc": 0.3, "tau_min": 5, "tau_max": 500}, mass=10.0)


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def same(a, b):
    """Bit-identical floats (NaN == NaN only with the same bits)."""
    return a.shape == b.shape and np.array_equal(bits(a), bits(b))


def test_shapes_broadcast_and_every_poses_column_is_there():
    x = np.linspace(-1, 1, 5)[:, None]
    y = np.linspace(-1, 1, 4)[None, :]
    r = ipanema().evaluate(x, y, 1.0, rpy_deg=(5, 0, 2))
    assert r["status"].shape == (5, 4)
    assert r["tau"].shape == (5, 4, 8)
    assert r["K"].shape == (5, 4, 6, 6) and r["C"].shape == (5, 4, 6, 6)
    for c in ("kx", "ky", "kz", "krz", "kappa", "ellipsoid_volume", "k_rxry", "c_zz"):
        assert r[c].shape == (5, 4), c
    assert set(r["status"].ravel()) <= {"feasible", "infeasible", "singular", "not_pd"}
    assert (r["status"] == "feasible").any()
    # K is the k_<row><col> columns, C the c_ ones; C = K^-1 at feasible poses.
    assert same(r["K"][..., 2, 4], r["k_zry"])
    ok = r["status"] == "feasible"
    eye = np.einsum("...ij,...jk->...ik", r["K"][ok], r["C"][ok])
    assert np.max(np.abs(eye - np.eye(6))) < 1e-9


def test_vectorised_equals_pose_by_pose():
    robot = ipanema()
    rng = np.random.default_rng(1)
    x, y, z = rng.uniform(-1.8, 1.8, 40), rng.uniform(-1.3, 1.3, 40), rng.uniform(0.1, 1.9, 40)
    v = robot.evaluate(x, y, z, rpy_deg=(3, -2, 1), wrench={"fx": 5.0, "mz": 1.0})
    for i in range(len(x)):
        p = robot.evaluate(x[i], y[i], z[i], rpy_deg=(3, -2, 1), wrench={"fx": 5.0, "mz": 1.0})
        for name, col in v.items():
            if name == "status":
                assert p[name] == col[i]
            else:
                assert same(np.asarray(p[name]), col[i]), (name, i)


def test_vectorised_equals_the_cli_poses_table(tmp_path, run_cdpr):
    for robot, opts, extra in [
        (ipanema(), {"rpy_deg": (10, 0, 2.5)}, {"platform": {"roll_deg": 10, "pitch_deg": 0, "yaw_deg": 2.5}}),
        (crane(), {"wrench": {"fx": 3.0}}, {"wrench": {"fx": 3.0}}),
    ]:
        d = robot.spec_dict(extra)
        d["name"] = f"bits_{robot.kind}"
        d["grid"] = {"x": {"start": -1.8, "stop": 1.8, "step": 0.3},
                     "y": {"start": -1.3, "stop": 1.3, "step": 0.2},
                     "z": {"start": 0.1, "stop": 1.9, "step": 0.6}}
        d["output"] = {"poses": True}
        spec = tmp_path / f"{d['name']}.toml"
        spec.write_text(cdpr._toml(d))
        run_cdpr("sweep", spec, "--out", tmp_path / "lake", "--quiet")
        t = pl.read_parquet(tmp_path / "lake" / d["name"] / "poses" / "*.parquet").sort(["iz", "iy", "ix"])
        r = robot.evaluate(t["x"].to_numpy(), t["y"].to_numpy(), t["z"].to_numpy(), **opts)
        assert list(r["status"]) == t["status"].to_list()
        for name in t.columns:
            if name in ("job_id", "ix", "iy", "iz", "status"):
                continue
            if name == "tau":
                n = r["tau"].shape[1]
                lake = np.array([[np.nan] * n if row is None else [np.nan if v is None else v for v in row]
                                 for row in t["tau"].to_list()])
            else:
                lake = t[name].cast(pl.Float64).fill_null(np.nan).to_numpy()
            assert same(r[name], lake), name


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: cdpr.Robot("3t", [[0, 0, 3], [1, 0, 3], [0, 1], [1, 1, 3]], cable=ROPE, mass=1.0), "cables[2] (cable 3).anchor"),
        (lambda: cdpr.Robot("3t", [[0, 0, 3], [1, 0, 3], [0, 1, 3], [1, 1, 3]], cable=ROPE | {"E": -1.0}, mass=1.0), "cable.E"),
        (lambda: cdpr.Robot("3r3t", IPANEMA_ANCHORS, cable=ROPE, mass=25.0), "attach"),
        (lambda: cdpr.Robot("4t", IPANEMA_ANCHORS, cable=ROPE, mass=1.0), "robot.kind"),
        (lambda: ipanema().evaluate(0, 0, 1, policy="fastest"), "analysis.tension_policy"),
        (lambda: ipanema().evaluate(0, 0, 1, failure="cable:9"), "failure.modes"),
        (lambda: ipanema().evaluate(0, 0), "z"),
        (lambda: crane().evaluate(0, 0, 1, wrench={"mx": 1.0}), "wrench.mx"),
        (lambda: cdpr.Spec.from_dict({"name": "x y"}), "name"),
    ],
)
def test_bad_input_raises_value_error_naming_the_field(make, field):
    with pytest.raises(ValueError) as e:
        make()
    assert field in str(e.value), str(e.value)


def test_two_threads_evaluate_at_the_same_time():
    """Thread A runs one long kernel call; thread B runs short ones meanwhile. B can finish
    calls during the first 80 % of A's call only if A's call does not hold the GIL. The
    timestamps are taken right around the kernel calls (cdpr._core.evaluate), so the Python
    around them (spec text, reshaping) is outside A's interval; the last 20 % leaves room
    for the switch interval in which B may run after A's call returned and before A reads
    the clock (without the GIL release B ends 5 to 10 calls there, and none before)."""
    robot = crane()
    text = robot._spec_text(robot._options(0.0, (0, 0, 0), None, "max-stiffness", "complete", None))
    big = np.random.default_rng(2).uniform(-1.5, 1.5, (3, 200_000))
    big[2] += 1.5
    big = [np.ascontiguousarray(v) for v in big]
    small = [np.array([0.1]), np.array([0.2]), np.array([1.5])]
    a_span = {}
    b_ends = []
    done = threading.Event()

    def a():
        a_span["start"] = time.perf_counter()
        cdpr._core.evaluate(text, "t", *big, 1)
        a_span["end"] = time.perf_counter()
        done.set()

    def b():
        while not done.is_set():
            cdpr._core.evaluate(text, "t", *small, 1)
            b_ends.append(time.perf_counter())

    ta, tb = threading.Thread(target=a), threading.Thread(target=b)
    tb.start()
    ta.start()
    ta.join()
    tb.join()
    cut = a_span["start"] + 0.8 * (a_span["end"] - a_span["start"])
    inside = [t for t in b_ends if a_span["start"] < t < cut]
    assert len(inside) >= 3, f"{len(inside)} of B's {len(b_ends)} calls ended during A's call"
