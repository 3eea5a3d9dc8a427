"""IPAnema 1 from Python, notebook style: evaluate a grid of poses, draw a map (when
matplotlib is installed), run a small sweep and query it with polars.

    python examples/ipanema1.py [OUT_DIR]      # default: ./example-out
"""

import sys
from pathlib import Path

import numpy as np
import polars as pl

import cdpr

out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-out")
out.mkdir(parents=True, exist_ok=True)
repo = Path(__file__).resolve().parents[1]

# %% The robot: IPAnema 1 as imported from its CASPR model (eight cables, 3R3T, 25 kg),
# with WireX's rope (EA = 3.454e7 N) and the winch limit of 720 N.
spec = cdpr.import_robot(repo / "tests/fixtures/robots/caspr/IPAnema_1_cables.xml")
print("\n".join(spec.splitlines()[:4]))
anchors = [[-2.0, 1.5, 2.0], [2.0, 1.5, 2.0], [2.0, -1.5, 2.0], [-2.0, -1.5, 2.0],
           [-2.0, 1.5, 0.0], [2.0, 1.5, 0.0], [2.0, -1.5, 0.0], [-2.0, -1.5, 0.0]]
attach = [[-0.06, 0.06, 0.0], [0.06, 0.06, 0.0], [0.06, -0.06, 0.0], [-0.06, -0.06, 0.0]] * 2
robot = cdpr.Robot("3r3t", anchors, attach,
                   cable={"E": 1.1e11, "area": 3.14e-4, "lc": 0.0, "tau_min": 0.0, "tau_max": 720.0},
                   mass=25.0)

# %% A 73 x 53 grid in the slice z = 0.9 m, platform rolled by 5 degrees: one call.
x, y = np.meshgrid(np.linspace(-1.8, 1.8, 73), np.linspace(-1.3, 1.3, 53))
r = robot.evaluate(x, y, 0.9, rpy_deg=(5.0, 0.0, 0.0))
in_map = r["status"] == "feasible"
print(f"{in_map.sum()} of {in_map.size} poses in the map; "
      f"min kx {np.nanmin(np.where(in_map, r['kx'], np.nan)):.4g} N/m, "
      f"K at the centre:\n{np.array2string(r['K'][26, 36], precision=3)}")

# %% The map of kx (matplotlib is optional).
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    m = ax.pcolormesh(x, y, np.where(in_map, r["kx"], np.nan), shading="auto")
    fig.colorbar(m, label="kx (N/m)")
    ax.set(xlabel="x (m)", ylabel="y (m)", title="IPAnema 1, z = 0.9 m, roll 5 deg")
    fig.savefig(out / "ipanema1_kx.png", dpi=100)
    print("map:", out / "ipanema1_kx.png")
except ImportError:
    print("matplotlib is not installed: no map drawn")

# %% A small sweep: the quickstart spec (two orientations), then a polars query.
summary = cdpr.sweep(repo / "sweeps/spatial/quickstart.toml", out=out / "lake", progress=False)
print(f"swept {summary['jobs_computed']} jobs, {summary['poses_computed']} poses in {summary['elapsed_s']:.2f} s")
jobs = cdpr.scan(summary["lake"]).select("job_id", "roll_deg", "volume", "min_kx").sort("job_id").collect()
print(jobs)
assert jobs.height == summary["jobs_total"]
