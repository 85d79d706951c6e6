"""CoG identification benchmark: coverage of the stated confidence regions, and estimation time.

Run as ``python benchmarks/bench_cog.py``. A known vehicle (4.5 t at (0.95, 0.04, 1.05) m,
L = 2.4 m, tracks 1.6/1.8 m, radii 0.45/0.75 m) is weighed with the standard 10-reading design
and σ = 60 N noise 1000 times; the fraction of repeats whose 95 % regions (joint 4-D ellipsoid,
side- and plan-view ellipses) contain the truth is printed with its binomial standard error.
Then the median time of :func:`workbench.models.cog.estimate_cog` for 10, 100 and 10 000 readings,
side by side for the linear stage by Clarabel, by the normal equations and skipped.
"""

from __future__ import annotations

import time

import numpy as np

from workbench.models import cog
from workbench.models.stability import RigidVehicle, VehicleGeometry

GEOMETRY = VehicleGeometry(2.4, 1.6, 1.8, radius_front=0.45, radius_rear=0.75)
TRUTH = RigidVehicle(GEOMETRY, 4500.0, 0.95, 0.04, 1.05)
THETA = np.array([4500.0, 0.95, 0.04, 1.05])


def coverage(repeats: int = 1000) -> None:
    rng = np.random.default_rng(0)
    design = cog.WeighingDesign.standard()
    hits = np.zeros(3)
    for _ in range(repeats):
        readings = cog.synthesise_readings(TRUTH, design, 60.0, rng)
        est = cog.estimate_cog(readings, GEOMETRY, linear_solver=None)
        hits += [est.covers(THETA), est.ellipse(("x_G", "z_G")).contains(THETA[[1, 3]]),
                 est.ellipse(("x_G", "y_G")).contains(THETA[[1, 2]])]
    se = np.sqrt(0.95 * 0.05 / repeats)
    print(f"coverage of the 95 % regions over {repeats} repeats (binomial s.e. {se:.3f}):")
    for name, h in zip(("joint ellipsoid", "side-view ellipse", "plan-view ellipse"), hits / repeats):
        print(f"  {name:18s} {h:.3f}  ({(h - 0.95) / 0.95:+.1%} of nominal)")


def timing() -> None:
    rng = np.random.default_rng(1)
    print("estimate_cog, median time:")
    print(f"  {'readings':>8} {'clarabel':>10} {'normal eq.':>10} {'no linear':>10}")
    for n in (10, 100, 10_000):
        design = cog.WeighingDesign.standard().repeat(max(1, n // 10))
        readings = cog.synthesise_readings(TRUTH, design, 60.0, rng)
        times = []
        for solver in ("clarabel", "normal", None):
            runs = []
            for _ in range(5 if n < 10_000 else 3):
                t0 = time.perf_counter()
                cog.estimate_cog(readings, GEOMETRY, linear_solver=solver)
                runs.append(time.perf_counter() - t0)
            times.append(np.median(runs))
        print(f"  {len(readings.value):8d} " + " ".join(f"{1e3 * t:8.1f} ms" for t in times))


if __name__ == "__main__":
    coverage()
    timing()
