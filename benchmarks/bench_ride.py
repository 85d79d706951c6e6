"""Ride-model benchmark: exact Lyapunov RMS against time simulation, and vectorised throughput.

Run as ``python benchmarks/bench_ride.py``. Every figure is measured side by
side in this one run and printed as a ratio:

1. RMS ride responses of the quarter car (with the ISO 2631-1 Wk filter) on an
   ISO 8608 class-C road at 20 m/s, by one Lyapunov equation
   (``ride.random_rms``) and by time-domain simulation of a synthesised road
   (``road.iso8608_profile`` + ``ride.simulate``): wall time ratio and
   relative differences. Goals: >= 1000x faster, < 1 % apart.
2. Throughput for a population of 1000 candidates of the damper-tuning
   problem: ``ride.random_rms`` and the family's full ``Problem.evaluate``,
   against a per-candidate loop of ``scipy.linalg.solve_continuous_lyapunov``.
   Goal: >= 1e5 candidates/s.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable

import numpy as np
import scipy.linalg

from workbench.models import ride, road
from workbench.problems import Constraint, Objective, Problem, Variable
from workbench.problems.quarter_car import QuarterCarRide

CAR = dict(ms=400.0, mu=50.0, ks=20000.0, cs=1500.0, kt=200000.0)
ROAD_CLASS, SPEED = "C", 20.0
POPULATION = 1000
SPREAD: list[float] = []


def timed(fn: Callable[[], object], repeat: int) -> float:
    """Best wall time of ``repeat`` calls after one warm-up call (s).

    The best, not the mean: on a shared machine the other processes only ever
    add time. :data:`SPREAD` collects the median/best ratio of each figure.
    """
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    SPREAD.append(float(np.median(times) / np.min(times)))
    return float(np.min(times))


def simulated_rms(duration: float = 100.0, dt: float = 1e-3, seed: int = 1) -> dict[str, float]:
    """RMS by simulation: synthesise one period of road, drive it twice, keep the second."""
    _, z = road.iso8608_profile(ROAD_CLASS, SPEED * duration, SPEED * dt,
                                np.random.default_rng(seed), band=(0.01, 24.0))
    sim = ride.simulate(**CAR, road_profile=np.concatenate([z, z, z[:1]]), dt=dt,
                        settle=duration)
    return sim.rms


def lyapunov_vs_simulation() -> None:
    psd = road.iso8608_velocity_psd(ROAD_CLASS, SPEED)
    exact = ride.random_rms(**CAR, velocity_psd=psd)
    t_lyap = timed(lambda: ride.random_rms(**CAR, velocity_psd=psd), repeat=300)
    sim = simulated_rms()
    t_sim = timed(simulated_rms, repeat=3)
    print(f"1. RMS ride responses, ISO 8608 class {ROAD_CLASS} at {SPEED:g} m/s "
          f"(quarter car {CAR})")
    print(f"   Lyapunov (ride.random_rms):           {t_lyap * 1e6:10.1f} us")
    print(f"   time simulation (100 s at 1 kHz, road synthesis + 2 periods): {t_sim * 1e3:8.1f} ms")
    print(f"   speed ratio simulation / Lyapunov:     {t_sim / t_lyap:10.0f} x   (goal >= 1000 x)")
    rng = np.random.default_rng(0)
    ks, cs = rng.uniform(5e3, 1e5, POPULATION), rng.uniform(200.0, 1e4, POPULATION)
    t_pop = timed(lambda: ride.random_rms(CAR["ms"], CAR["mu"], ks, cs, CAR["kt"], psd),
                  repeat=30) / POPULATION
    print(f"   per candidate in a population of {POPULATION}: {t_pop * 1e6:8.2f} us, "
          f"ratio {t_sim / t_pop:.0f} x")
    print(f"   {'output':<16}{'Lyapunov':>14}{'simulation':>14}{'rel. diff':>12}")
    worst = 0.0
    for key in ride.RMS_KEYS:
        diff = sim[key] / float(exact[key]) - 1
        worst = max(worst, abs(diff))
        print(f"   {key:<16}{float(exact[key]):14.6g}{sim[key]:14.6g}{diff:+12.3%}")
    print(f"   largest relative difference:           {worst:10.3%}   (goal < 1 %)")


def damper_problem() -> Problem:
    family = QuarterCarRide()
    variables = [Variable("damping", 200.0, 10000.0, "N*s/m"),
                 Variable("spring_stiffness", 5000.0, 100000.0, "N/m")]
    fixed = {p.name: p.default for p in family.parameters
             if p.name not in {v.name for v in variables}}
    return Problem("damper_tuning", family, fixed, variables, [Objective("accel_wk_rms")],
                   [Constraint("travel_3sigma", upper=0.08),
                    Constraint("tyre_load_ratio", upper=1 / 3)])


def naive_rms(cs: np.ndarray, ks: np.ndarray, psd: float) -> np.ndarray:
    """One SciPy Lyapunov solve per candidate on the same 12-state system."""
    out = np.empty((len(cs), len(ride.RMS_KEYS)))
    for i, (c, k) in enumerate(zip(cs, ks)):
        A, B, C, _ = ride.ride_state_space(CAR["ms"], CAR["mu"], k, c, CAR["kt"])
        P = scipy.linalg.solve_continuous_lyapunov(A, -0.5 * psd * (B @ B.T))
        out[i] = np.sqrt(np.einsum("ij,jk,ik->i", C, P, C))
    return out


def throughput() -> None:
    problem = damper_problem()
    rng = np.random.default_rng(0)
    X = problem.lower + rng.random((POPULATION, 2)) * (problem.upper - problem.lower)
    cs, ks = X[:, 0], X[:, 1]
    psd = road.iso8608_velocity_psd(ROAD_CLASS, SPEED)

    def vectorised() -> dict[str, np.ndarray]:
        return ride.random_rms(CAR["ms"], CAR["mu"], ks, cs, CAR["kt"], psd)

    t_vec = timed(vectorised, repeat=30)
    t_eval = timed(lambda: problem.evaluate(X), repeat=30)
    n_naive = 200
    t_naive = timed(lambda: naive_rms(cs[:n_naive], ks[:n_naive], psd), repeat=3) / n_naive
    got = np.column_stack([vectorised()[k] for k in ride.RMS_KEYS])[:n_naive]
    loop = naive_rms(cs[:n_naive], ks[:n_naive], psd)
    agree = np.max(np.abs(got / loop - 1))
    # travel has a closed form for white road velocity: S (ms + mu) / (4 cs)
    travel = np.sqrt(psd * (CAR["ms"] + CAR["mu"]) / (4 * cs[:n_naive]))
    i = ride.RMS_KEYS.index("travel_rms")
    err_vec, err_loop = (np.max(np.abs(v[:, i] / travel - 1)) for v in (got, loop))
    rate_vec, rate_eval, rate_naive = POPULATION / t_vec, POPULATION / t_eval, 1 / t_naive
    print(f"2. Throughput, population of {POPULATION} (damping in [200, 10000] N*s/m, "
          f"stiffness in [5000, 100000] N/m)")
    print(f"   ride.random_rms (vectorised):        {rate_vec:12.3g} candidates/s "
          f"({t_vec * 1e3:.2f} ms per population)   (goal >= 1e5/s)")
    print(f"   Problem.evaluate (full family):      {rate_eval:12.3g} candidates/s "
          f"({t_eval * 1e3:.2f} ms per population)")
    print(f"   per-candidate SciPy Lyapunov loop:   {rate_naive:12.3g} candidates/s")
    print(f"   ratio vectorised / loop:             {rate_vec / rate_naive:12.0f} x   "
          f"(Problem.evaluate / loop: {rate_eval / rate_naive:.0f} x)")
    print(f"   largest relative difference vectorised vs loop: {agree:.1e} "
          f"(travel vs its closed form: vectorised {err_vec:.1e}, SciPy loop {err_loop:.1e})")


def main() -> None:
    print(f"bench_ride: Python {platform.python_version()}, NumPy {np.__version__}, "
          f"{os.cpu_count()} CPUs, best of repeated runs")
    lyapunov_vs_simulation()
    throughput()
    print(f"(median / best time of the repeats: {min(SPREAD):.2f} to {max(SPREAD):.2f}; "
          f"load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
