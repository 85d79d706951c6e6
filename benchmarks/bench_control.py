"""Active-suspension control benchmark (reference case, book Sec. 5.4), measured side by side.

Run as ``python benchmarks/bench_control.py``. In one run it prints:

1. the closed-loop H∞ norms our verified γ-bisection (:func:`hinf.hinf_synthesis`) achieves for the
   three blends, against the published 0.94 / 0.67 / 0.89 and against what ``control.hinfsyn``
   returns out of the box (its claimed γ and the norm its controller achieves), with the time of
   each synthesis and the ratio;
2. the time of a 200-frequency μ upper-bound sweep of one closed loop (the balanced H∞ design on
   the uncertain plant) by Osborne/Perron balancing, by the exact two-block golden-section scaling
   and by the LMI, and the ratio to the LMI (with the largest difference);
3. a full D–K iteration: peak μ per iteration, final peak μ (upper, lower), order and time;
4. the fixed-structure path: batched closed-loop RMS of 1000 PID candidates (one Lyapunov call)
   against a per-candidate loop over :func:`stochastic.road_rms`;
5. the median time of one MPC step (OSQP) for horizons 20 and 50.
"""

from __future__ import annotations

import time

import control
import numpy as np

from workbench.control import robust, stochastic
from workbench.control.dk import musyn
from workbench.control.fixed_structure import PID, FixedStructure
from workbench.control.hinf import hinf_synthesis, lower_lft
from workbench.control.interconnect import suspension_plant
from workbench.control.mpc import MpcSettings, simulate_mpc
from workbench.control.mu import mu_upper_balanced, mu_upper_lmi
from workbench.control.norms import hinf_norm
from workbench.control.response import bump
from workbench.control.uncertainty import uncertain_suspension_plant

PUBLISHED = {0.01: 0.94, 0.5: 0.67, 0.99: 0.89}


def _timed(fn, *args, **kw):
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    return out, time.perf_counter() - t0


def hinf_table() -> None:
    print("H∞ synthesis, reference case (achieved = independent Hamiltonian norm of the closed loop)")
    print(f"{'β':>5} {'published':>9} {'ours':>8} {'vs pub':>8} {'hinfsyn γ':>10} {'hinfsyn ach.':>12} "
          f"{'t ours (s)':>10} {'t hinfsyn':>10} {'ratio':>6}")
    for beta, published in PUBLISHED.items():
        plant = suspension_plant(beta)
        ours, t_ours = _timed(hinf_synthesis, plant, 2, 1)
        (k, _, gamma, _), t_ref = _timed(control.hinfsyn, plant, 2, 1)
        theirs = hinf_norm(lower_lft(plant, k, 2, 1)).norm
        print(f"{beta:5.2f} {published:9.2f} {ours.achieved:8.4f} {ours.achieved / published - 1:+8.2%} "
              f"{gamma:10.4f} {theirs:12.4f} {t_ours:10.3f} {t_ref:10.3f} {t_ours / t_ref:6.1f}")


def mu_sweep_table() -> None:
    k = hinf_synthesis(suspension_plant(0.5), 2, 1).controller
    unc = uncertain_suspension_plant(0.5)
    loop = lower_lft(unc.plant, k, 2, 1)
    omega = np.logspace(-1, 3, 200)
    M = robust.frequency_response(loop, omega)
    blocks = unc.structure.rp_blocks()
    bal, t_bal = _timed(lambda: np.asarray(mu_upper_balanced(M, blocks)[0]))
    two, t_two = _timed(lambda: robust.mu_upper_two_blocks(M, unc.structure.n_unc)[0])
    lmi, t_lmi = _timed(lambda: np.array([mu_upper_lmi(Mk, blocks)[0] for Mk in M]))
    print("\nμ_RP upper bound over 200 frequencies (balanced H∞ design, actuator uncertainty)")
    for name, val, t in (("balanced", bal, t_bal), ("two-block exact", two, t_two), ("LMI", lmi, t_lmi)):
        print(f"  {name:16s} {t:8.3f} s   LMI/this time {t_lmi / t:7.1f}x   peak {val.max():.5f}   "
              f"max rel. diff to LMI {np.max(np.abs(val / lmi - 1)):.2e}")


def dk_table() -> None:
    res, t = _timed(musyn, 0.5)
    print("\nD–K iteration (β = 0.5, actuator uncertainty)")
    for s in res.history:
        print(f"  iteration {s.iteration}: D order {s.order}, γ {s.gamma:.4f}, peak μ {s.mu_upper:.4f} "
              f"(lower {s.mu_lower:.4f}), K order {s.controller_order}, {s.seconds:.2f} s")
    print(f"  final peak μ_RP {res.mu_peak:.4f} (lower {res.mu_lower:.4f}), order "
          f"{res.controller.nstates}, total {t:.2f} s; {res.message}")


def fixed_structure_table() -> None:
    fs = FixedStructure(sd=PID("pid", 2e-3), ab=PID("p", 2e-3))
    plant, q = stochastic.road_plant(), stochastic.road_intensity("C", 20.0)
    rng = np.random.default_rng(0)
    gains = np.column_stack([rng.uniform(0, 15, 1000), rng.uniform(-1, 1, 1000), rng.uniform(0, 0.2, 1000),
                             rng.uniform(-0.1, 0.1, 1000)])
    batched, t_b = _timed(fs.loop_rms, gains, plant, q)
    stable = np.flatnonzero(np.isfinite(batched["accel_rms"]))[:100]
    per, t_p = _timed(lambda: [stochastic.road_rms(fs.controller(gains[i])) for i in stable])
    diff = max(abs(p["accel_rms"] / batched["accel_rms"][i] - 1) for p, i in zip(per, stable))
    per_candidate = t_p / len(stable)
    print(f"\nFixed-structure RMS, 1000 PID candidates: batched {t_b * 1e3:.1f} ms "
          f"({1000 / t_b:,.0f}/s) vs road_rms loop {per_candidate * 1e3:.2f} ms each: "
          f"{per_candidate * 1000 / t_b:.0f}x; max rel. diff {diff:.1e}")


def mpc_table() -> None:
    t = np.arange(0.0, 1.5 + 5e-4, 1e-3)
    print("\nMPC on the bump (OSQP, |fs| ≤ 1.5 kN, |sd| ≤ 40 mm soft)")
    for n in (20, 50):
        for preview in (False, True):
            run = simulate_mpc(MpcSettings(horizon=n, preview=preview, f_max=1500.0, sd_max=0.04), bump, t)
            p = run.response.peaks()
            step = 1e3 * np.median(run.step_time)
            print(f"  N = {n:2d}, preview {preview!s:5}: median step {step:.2f} ms, peaks sd "
                  f"{1e3 * p['sd_peak']:.1f} mm, ab {p['ab_peak']:.2f} m/s², fs {p['fs_peak']:.0f} N, "
                  f"{run.failures} failures")


if __name__ == "__main__":
    hinf_table()
    mu_sweep_table()
    dk_table()
    fixed_structure_table()
    mpc_table()
