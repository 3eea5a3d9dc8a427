"""Every golden case (tests/golden/, copies of shared/golden/) through Robot.evaluate, at
the tolerances the files state: max|b - a| <= tol * max|a|."""

import json

import numpy as np
import pytest

import cdpr
from conftest import REPO

PLANAR = json.loads((REPO / "tests/golden/planar_poses.json").read_text())
SPATIAL = json.loads((REPO / "tests/golden/spatial_poses.json").read_text())


def close(b, a, tol, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, what
    scale = np.max(np.abs(a))
    assert np.max(np.abs(b - a)) <= tol * scale, f"{what}: {b} vs {a}"


def with_spare(kind, anchors, attach):
    """A golden robot with fewer than M + 1 cables (the robot after a failure) cannot be
    built (the spec layer needs n >= M + 1): add a spare cable far away and fail it, so
    the kernel solves the robot of the case (``failure`` and the spare's index)."""
    m = len(cdpr.AXES[kind])
    if len(anchors) >= m + 1:
        return anchors, attach, None
    d = len(anchors[0])
    spare_attach = None if attach is None else attach + [[0.0] * d]
    return anchors + [[10.0] * d], spare_attach, f"cable:{len(anchors) + 1}"


def cable_of(c):
    out = {"E": c["E"], "area": c["area"]} if "E" in c else {"E": c["EA"], "area": 1.0}
    out.update(lc=c["lc"], tau_min=c["tau_min"], tau_max=c["tau_max"])
    return out


@pytest.mark.parametrize("case", PLANAR["cases"], ids=lambda c: c["name"])
def test_planar_golden_case(case):
    kind = "1r2t" if case["attach"] else "2t"
    anchors, attach, failure = with_spare(kind, case["anchors"], case["attach"])
    robot = cdpr.Robot(kind, anchors, attach, cable_of(PLANAR["cable"]), mass=case["mass"], g=PLANAR["g"])
    fx, fy, mz = case["wrench"]
    wrench = {"fx": fx, "fy": fy} | ({"mz": mz} if kind == "1r2t" else {})
    r = robot.evaluate(*case["pose"], phi_deg=case["phi_deg"], wrench=wrench, failure=failure,
                       policy=case.get("policy") or "max-stiffness")
    n = len(case["anchors"])
    m = len(robot.axes)
    r2 = len(case["anchors"]) - m == 2
    tol = 1e-7 if r2 else 1e-9
    if case["feasible"]:
        close(r["tau"][:n], case["tau"], tol, "tau")
        # The poses table (v1) holds K's upper triangle: compare it.
        iu = np.triu_indices(m)
        close(r["K"][iu], np.asarray(case["K"])[iu], tol, "K")
        close(r["C"][iu], np.asarray(case["compliance"])[iu], tol, "C")
    else:
        assert r["status"] != "feasible"


@pytest.mark.parametrize("case", SPATIAL["cases"], ids=lambda c: c["name"])
def test_spatial_golden_case(case):
    kind = case["kind"]
    if len(case["anchors"]) < len(cdpr.AXES[kind]) + 1 and case["failure"]:
        pytest.fail("a golden robot with too few cables and a failure of its own")
    if case["name"] == "3r3t_planar_reduction":
        # Four cables on a 3r3t robot (a planar rectangle in z = 0, status singular): the
        # spec layer, and so cdpr.Robot, refuses fewer than M + 1 = 7 cables; the model's
        # own tests check this case through the Rust API.
        with pytest.raises(ValueError, match="needs at least 7"):
            cdpr.Robot(kind, case["anchors"], case["attach"], cable_of(case["cable"]), mass=case["mass"])
        return
    robot = cdpr.Robot(kind, case["anchors"], case["attach"], cable_of(case["cable"]), mass=case["mass"], g=SPATIAL["g"])
    names = ["fx", "fy", "fz", "mx", "my", "mz"][: len(case["wrench"])]
    wrench = {k: v for k, v in zip(names, case["wrench"])}
    failure = case["failure"][0] if case["failure"] else None
    rpy = case["rpy_deg"] or (0.0, 0.0, 0.0)
    r = robot.evaluate(*case["pose"], rpy_deg=rpy, wrench=wrench, policy=case["policy"], failure=failure)
    assert r["status"] == case["status"], case["name"]
    if case.get("K") is None or case["status"] not in ("feasible", "not_pd"):
        return  # the lake (and so evaluate) has no K where the map has none
    tol = 1e-4 if case.get("redundancy") == 2 and case["policy"] == "max-stiffness" else 1e-9
    close(r["tau"], case["tau"], tol, "tau")
    close(r["K"], case["K"], tol, "K")
    if case.get("compliance") is not None:
        close(r["C"], case["compliance"], tol, "C")
