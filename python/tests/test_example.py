"""The example script runs to the end (its asserts included) in a temp folder."""

import subprocess
import sys

from conftest import REPO


def test_example_runs(tmp_path):
    p = subprocess.run([sys.executable, str(REPO / "examples/ipanema1.py"), str(tmp_path)],
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "poses in the map" in p.stdout and "swept 2 jobs" in p.stdout
