"""Shared fixtures: the repository, the cdpr binary (``CDPR_BIN``, else the workspace's
target dir), and a runner for it."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _binary() -> Path | None:
    if "CDPR_BIN" in os.environ:
        return Path(os.environ["CDPR_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("debug", "release"):
        p = target / profile / "cdpr"
        if p.exists():
            return p
    return None


@pytest.fixture(scope="session")
def cdpr_bin() -> Path:
    b = _binary()
    if b is None or not b.exists():
        pytest.fail("no cdpr binary: run `cargo build` or set CDPR_BIN")
    return b


@pytest.fixture(scope="session")
def run_cdpr(cdpr_bin):
    def run(*args, ok=True):
        p = subprocess.run([str(cdpr_bin), *map(str, args)], capture_output=True, text=True)
        if ok:
            assert p.returncode == 0, f"cdpr {args}: {p.stderr}"
        return p

    return run


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO
