"""Wong–Reece rigid-wheel benchmark: vectorised model against per-point SciPy.

Run as ``python benchmarks/bench_wheel.py``. For a population of wheel loads
and slips on a catalogue soil, the sinkage at the given load is solved and the
drawbar pull, torque and tractive efficiency computed, two ways in this one run:

* ``workbench.models.wheel`` — fixed Gauss–Legendre quadrature (``N_NODES`` per
  contact region) and a vectorised safeguarded secant solve over the population;
* :func:`reference` — a straightforward implementation, point by point:
  ``scipy.integrate.quad`` for every integral, ``scipy.optimize.brentq`` for
  the sinkage.

It prints the largest relative difference (the accuracy goal is 1e-6) and the
throughput ratio (goal >= 500x). Tests use :func:`reference` as the independent
second method.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy import integrate, optimize

from workbench.models import soils, wheel

RADIUS, WIDTH, SHEAR_MODULUS = 0.4, 0.3, 0.025
POPULATION = 1000
REFERENCE_POINTS = 40
QUAD = dict(epsabs=0.0, epsrel=1e-9, limit=200)


def reference(load: float, slip: float, radius: float, width: float, soil: soils.Soil,
              shear_modulus: float, a0: float = 0.4, a1: float = 0.15,
              c3: float = 0.0) -> dict[str, float]:
    """Wong–Reece by adaptive quadrature and bracketing, one point (Eq. 3.54–3.64).

    Written from the equations independently of ``workbench.models.wheel``.
    """
    k = soil.k_c / width + soil.k_phi
    tan_phi = math.tan(soil.phi)

    def stresses(theta: float, tf: float, tm: float, tr: float) -> tuple[float, float]:
        if theta >= tm:
            arg = theta
        else:
            arg = tf - (theta + tr) / (tm + tr) * (tf - tm)
        sigma = k * (radius * max(math.cos(arg) - math.cos(tf), 0.0)) ** soil.n
        j = radius * ((tf - theta) - (1 - slip) * (math.sin(tf) - math.sin(theta)))
        tau = (soil.c + sigma * tan_phi) * (1 - math.exp(-j / shear_modulus))
        return sigma, tau

    def integral(z: float, fn) -> float:
        tf = math.acos(1 - z / radius)
        tm, tr = (a0 + a1 * slip) * tf, c3 * tf
        total = 0.0
        for lo, hi in ((-tr, tm), (tm, tf)):
            if hi > lo:
                total += integrate.quad(lambda t: fn(t, *stresses(t, tf, tm, tr)), lo, hi,
                                        **QUAD)[0]
        return radius * width * total

    def fz(z: float) -> float:
        return integral(z, lambda t, s, tau: s * math.cos(t) + tau * math.sin(t))

    z = optimize.brentq(lambda z: fz(z) - load, 1e-9 * radius, wheel.MAX_SINKAGE_RATIO * radius,
                        xtol=1e-15, rtol=1e-13)
    thrust = integral(z, lambda t, s, tau: tau * math.cos(t))
    resistance = integral(z, lambda t, s, tau: s * math.sin(t))
    torque = radius * integral(z, lambda t, s, tau: tau)
    dp = thrust - resistance
    return {"sinkage": z, "drawbar_pull": dp, "torque": torque,
            "tractive_efficiency": dp * radius * (1 - slip) / torque}


def vectorised(load: np.ndarray, slip: np.ndarray, soil: soils.Soil) -> dict[str, np.ndarray]:
    """The workbench model for a population."""
    ws = wheel.WongReece.bekker(WIDTH, soil.k_c, soil.k_phi, soil.n, soil.c, soil.phi,
                                SHEAR_MODULUS)
    z = wheel.sinkage(load, slip, RADIUS, WIDTH, ws)
    out = wheel.forces(z, slip, RADIUS, WIDTH, ws)
    return {"sinkage": z, "drawbar_pull": out["drawbar_pull"], "torque": out["torque"],
            "tractive_efficiency": wheel.tractive_efficiency(out["drawbar_pull"], out["torque"],
                                                             slip, RADIUS)}


def best_time(fn, repeat: int) -> float:
    """Best wall time of ``repeat`` calls after a warm-up (s): the least disturbed run."""
    fn()
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    rng = np.random.default_rng(0)
    load = rng.uniform(2e3, 5e3, POPULATION)
    slip = rng.uniform(0.02, 0.4, POPULATION)
    print(f"Wong–Reece rigid wheel r = {RADIUS} m, b = {WIDTH} m, K = {SHEAR_MODULUS} m; "
          f"{wheel.N_NODES} Gauss–Legendre nodes per region; population {POPULATION}")
    ratios = []
    for name in ("dry_sand", "sandy_loam", "heavy_clay", "lete_sand"):
        soil = soils.SOILS[name]
        t_vec = best_time(lambda soil=soil: vectorised(load, slip, soil), 5)
        ours = vectorised(load, slip, soil)
        idx = np.arange(REFERENCE_POINTS)
        t0 = time.perf_counter()
        refs = [reference(load[i], slip[i], RADIUS, WIDTH, soil, SHEAR_MODULUS) for i in idx]
        t_ref = (time.perf_counter() - t0) / REFERENCE_POINTS * POPULATION
        diff = max(abs(ours[k][i] / r[k] - 1) for i, r in zip(idx, refs, strict=True) for k in r)
        ratios.append(t_ref / t_vec)
        print(f"  {name:18s} vectorised {t_vec * 1e3:7.1f} ms / {POPULATION} points "
              f"({POPULATION / t_vec:9.0f}/s)   quad+brentq {t_ref:6.1f} s (per point "
              f"{t_ref / POPULATION * 1e3:5.1f} ms, {REFERENCE_POINTS} timed)   "
              f"ratio {t_ref / t_vec:6.0f}x   max rel diff {diff:.1e}")
    print(f"throughput ratio: min {min(ratios):.0f}x (goal >= 500x)")


if __name__ == "__main__":
    main()
