"""Exact stationary statistics of a multi-input system against a time simulation good to 1 % RMS.

Run as ``python benchmarks/bench_spectral.py`` (part of ``make bench``). A random stable 14-state
system with four wheel inputs (rear axle delayed) on an ISO 8608 class C road: the per-candidate
time of :func:`workbench.models.spectral.output_variances` (adaptive quadrature, at three
tolerances) and of the fixed grid (:func:`workbench.models.spectral.grid_variances`) against
the exact sampled simulation :func:`workbench.models.spectral.simulate_delayed_white`
over the record that gives a 1 % standard error, measured side by side; the issue's goal is ≥ 1000×
at < 1 % difference.

The full car (:func:`benchmark_full_car`): the ``full_car_ride`` family's exact statistics for a
population of ``full_car_tuning`` candidates (``Problem.evaluate``, and CasADi per candidate) against an
exact time simulation of the car with its ISO 2631-1 weighting filters on seeded correlated two-track
roads (:func:`simulated_variances`; ``tests/problems/test_full_car_simulation.py`` checks it against the
family), over the record that gives the slowest-converging output a 1 % standard error, measured by a
pilot of independent roads.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import scipy.integrate
import scipy.linalg
import scipy.signal

from workbench.models import full_car, iso2631, ride, road, road_tracks, spectral
from workbench.problems import full_car_ride as fr
from workbench.problems import speed_sweep


def benchmark_exact_vs_simulation(n_candidates: int = 50, rtol: float = 1e-3, seed: int = 0,
                                  repeats: int = 3, sim_dt: float | None = None) -> dict:
    """Per-candidate time of the exact statistics against a time simulation good to 1 % RMS.

    A random stable 14-state system (7 modes, 5–80 rad/s, damping 0.05–0.5, well-conditioned
    eigenvectors) with 4 inputs (FL, FR, RL, RR) and 3 outputs, driven by ISO 8608 class C road
    velocity at 15 m/s, independent left/right tracks (white, so the simulation can be exact), the
    rear axle 0.18 s (2.7 m) behind. The exact statistics: :func:`spectral.output_variances` over a
    batch of ``n_candidates``; the simulation: exact sampled response (no discretisation error) with
    ``dt = sim_dt`` (default 1/20 of the fastest period; rounded so the delay is whole steps), over
    the record length that gives a 1 % standard error of the worst output's RMS,
    ``T = 2π ∫ S_y² dω / (0.02 σ²)²``. Times are the best of ``repeats``.
    """
    rng = np.random.default_rng(seed)
    n, m, p, V, L = 14, 4, 3, 15.0, 2.7
    A = np.empty((n_candidates, n, n))
    for k in range(n_candidates):
        wn, z = np.exp(rng.uniform(np.log(5), np.log(80), n // 2)), rng.uniform(0.05, 0.5, n // 2)
        wd = wn * np.sqrt(1 - z**2)
        modal = scipy.linalg.block_diag(*[np.array([[-zi * wi, di], [-di, -zi * wi]])
                                          for zi, wi, di in zip(z, wn, wd)])
        T = np.linalg.qr(rng.standard_normal((n, n)))[0] * np.exp(rng.uniform(-1, 1, n))
        A[k] = T @ modal @ np.linalg.inv(T)
    B, C = rng.standard_normal((n_candidates, n, m)), rng.standard_normal((n_candidates, p, n))
    D = np.zeros((n_candidates, p, m))
    road_c = road_tracks.iso8608_road("C")
    csd = lambda w: road_tracks.velocity_csd(w, V, road_c, "full", track_width=1.6, wheelbase=L,  # noqa: E731
                                             model="independent")
    t_exact = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        exact = spectral.output_variances(A, B, C, D, csd, rtol=rtol)
        t_exact = min(t_exact, (time.perf_counter() - start) / n_candidates)
    # the simulation of candidate 0
    w = np.logspace(-2, 4, 6001)
    S_y = spectral.psd(A[0], B[0], C[0], D[0], csd, w)
    T_rec = np.max(2 * np.pi * scipy.integrate.trapezoid(S_y**2, w, axis=0) / (0.02 * exact.value[0]) ** 2)
    dt = sim_dt or 2 * np.pi / (20 * np.abs(np.linalg.eigvals(A[0])).max())
    lag = int(round(L / V / dt))
    dt = L / V / lag
    level = road.iso8608_velocity_psd("C", V) / 2.0  # white intensity W = π × S per rad/s
    t_sim = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        y = spectral.simulate_delayed_white(A[0], B[0], C[0], level * np.eye(2), (0, 1, 0, 1),
                                            (0, 0, lag, lag), dt, int(T_rec / dt),
                                            np.random.default_rng(seed))
        t_sim = min(t_sim, time.perf_counter() - start)
    sim = np.mean(y[int(10.0 / dt):] ** 2, axis=0)
    # the fixed grid (frequency_grid + grid_variances, the route a family's model uses): one grid,
    # the CSD evaluated on it once, the same batch; 8 panels a decade for damping ratios ≥ 0.05
    omega, weights = spectral.frequency_grid(0.05, 200.0, 8, tail_decay=2.0, low_slope=0.0,
                                             max_spacing=0.5 * V / L)
    S = csd(omega)
    t_grid = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        grid = spectral.grid_variances(A, B, C, D, S, omega, weights)
        t_grid = min(t_grid, (time.perf_counter() - start) / n_candidates)
    return {"exact_s_per_candidate": t_exact, "simulation_s": t_sim, "speedup": t_sim / t_exact,
            "record_s": float(T_rec), "dt_s": dt, "evaluations": float(exact.evaluations.mean()),
            "max_rel_error_estimate": float(np.max(exact.error / exact.value)),
            "grid_s_per_candidate": t_grid, "grid_speedup": t_sim / t_grid, "grid_nodes": omega.size,
            "grid_max_rel_difference": float(np.max(np.abs(grid / exact.value - 1))),
            "simulation_rms_rel_difference": (np.sqrt(sim / exact.value[0]) - 1).tolist()}


# ------------------------------------------------------------------ the full car, time domain
#: The ISO 2631-1 seat axis of each seat row of ``full_car_ride`` (its ``seat_vtv`` description: Wk
#: vertical, Wd fore-aft and lateral, We roll and pitch).
FULL_CAR_SEAT_AXES = {"seat_accel_z": "seat_z", "seat_accel_x": "seat_x", "seat_accel_y": "seat_y",
                      "roll_accel": "seat_rx", "pitch_accel": "seat_ry"}
#: The rows the simulation integrates directly: the weighted seat rows, then the corner rows.
FULL_CAR_SIM_ROWS = (*FULL_CAR_SEAT_AXES, *(f"{kind}_{c}" for kind in ("travel", "tyre_load",
                                                                        "damper_velocity")
                                              for c in full_car.CORNERS))
#: The two road bands simulated, ``(f_low, f_high, dt, settle)`` (Hz, Hz, s, s). The first carries every
#: row but the tyre loads to ≤ 1e-9 of its variance above it (their spectra end by ~90 Hz); the tyre
#: loads fall only as ω⁻² above the wheel hop (≈ k_t × the road), so a second, short record at a fine
#: step carries the rest to 6 kHz. The bands meet between the first's last line (60.5 Hz) and the
#: second's first (61 Hz, 1 Hz apart on its 1 s record). Steps: ``f dt ≤ 0.06`` on each band's content
#: (the road velocity is held over a step: an error of order ``(π f dt)²``).
FULL_CAR_BANDS = ((0.05, 60.5, 1e-3, 10.0), (60.75, 6000.0, 1e-5, 0.5))
#: A second car for the checks: the IPOPT optimum's springs and dampers of ``full_car_tuning``
#: (docs/ride.md) with anti-roll bars, which the optimum has not.
FULL_CAR_TUNED = {"spring_stiffness_front": 18400.0, "spring_stiffness_rear": 10300.0,
                  "damping_front": 698.0, "damping_rear": 958.0,
                  "antiroll_stiffness_front": 15000.0, "antiroll_stiffness_rear": 8000.0}
#: Record of the tyre band (s): its lowest line is 61 Hz, so 1 s holds 61 cycles of it and ~6000 lines.
TYRE_BAND_RECORD = 1.0


def full_car_weighted_system(values: Mapping) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of the full car driven by the four road velocities, with the ISO 2631-1 weightings.

    States: the elevation-driven car of :func:`full_car_ride.displacement_system` (``q``, ``q̇``; Hurwitz),
    the four road elevations ``r`` (``ṙ`` is the input) and the weighting filter of each seat row
    (:func:`iso2631.weighting_state_space`) in series; outputs :data:`FULL_CAR_SIM_ROWS`. With the road
    elevation linear between samples the input is constant over a step and the zero-order hold is exact.
    """
    A, B, C, D = fr.displacement_system(values)
    n = A.shape[0]
    rows = [fr.ROWS.index(r) for r in FULL_CAR_SIM_ROWS]
    Cx = np.hstack([C, D])[rows]                  # the rows as functions of (q, q̇, r)
    filters = [iso2631.weighting_state_space(iso2631.SEATED_AXES[a].weighting)
               for a in FULL_CAR_SEAT_AXES.values()]
    size = n + 4 + sum(f[0].shape[0] for f in filters)
    Aa, Ba, Ca = np.zeros((size, size)), np.zeros((size, 4)), np.zeros((len(rows), size))
    Aa[:n, :n], Aa[:n, n:n + 4], Ba[n:n + 4] = A, B, np.eye(4)
    Ca[:, :n + 4] = Cx
    k = n + 4
    for i, (Af, Bf, Cf, _) in enumerate(filters):
        m = Af.shape[0]
        Aa[k:k + m, k:k + m], Aa[k:k + m, :n + 4] = Af, Bf @ Cx[i:i + 1]
        Ca[i] = 0.0
        Ca[i, k:k + m] = Cf[0]
        k += m
    return Aa, Ba, Ca


def _modal_mean_squares(A: np.ndarray, B: np.ndarray, C: np.ndarray, u: np.ndarray, dt: float,
                        x0: np.ndarray, keep: slice, chunk: int = 2**15) -> np.ndarray:
    """Mean squares of ``y[k] = C x[k]`` over the samples ``keep`` of ``x[k+1] = Φ x[k] + Γ u[k]``.

    ``(Φ, Γ)`` is :func:`ride.discretise` (exact zero-order hold); the recursion runs in the eigenbasis
    of ``Φ``, one first-order complex filter per mode (``scipy.signal.lfilter``), a chunk at a time."""
    Phi, Gamma = ride.discretise(A, B, dt)
    mu, V = np.linalg.eig(Phi)
    g, Cm = np.linalg.solve(V, Gamma.astype(complex)), C @ V
    state = mu * np.linalg.solve(V, x0.astype(complex))          # lfilter's state: μ ξ[k]
    total, count = np.zeros(C.shape[0]), 0
    for start in range(0, u.shape[0], chunk):
        f = u[start:start + chunk] @ g.T
        xi = np.empty_like(f)
        for j in range(mu.size):
            xi[:, j], state[j:j + 1] = scipy.signal.lfilter([1.0], [1.0, -mu[j]], f[:, j], zi=state[j:j + 1])
        # xi[i] is the state at step start + i + 1
        lo, hi = max(keep.start - start - 1, 0), min(keep.stop - start - 1, f.shape[0])
        if hi > lo:
            y = (xi[lo:hi] @ Cm.T).real
            total += np.sum(y**2, axis=0)
            count += hi - lo
    return total / count


def full_car_road(values: Mapping, speed: float, band_hz: tuple[float, float], period: float,
                  seed: int | Sequence[int], antithetic: bool = False) -> road_tracks.TrackProfiles:
    """The family's two-track road over ``band_hz`` at ``speed``: one period of ``period`` s of travel
    (:func:`road_tracks.synthesize_tracks`, seeded, spacing ``0.1 / n_high`` for the Hermite
    interpolation of :func:`road_tracks.wheel_inputs`). ``antithetic``: the same left track, and the part
    of the right track independent of it negated (``Z_R = ρ Z_L − √(1 − ρ²) Z_E``: ``Z_E``'s phases are
    uniform, so this road is as likely); a pair's mean of the left/right cross term ``2 Re(a b* Z_L Z_E*)``
    then vanishes line by line."""
    road = road_tracks.iso8608_road(str(values["road_class"]))
    track = 0.5 * (values["front_track"] + values["rear_track"])
    length = speed * period
    n_high = band_hz[1] / speed
    n_samples = int(np.ceil(10.0 * n_high * length))
    rng = np.random.default_rng(seed)
    tracks = road_tracks.synthesize_tracks(road, track, length, length / n_samples, rng,
                                           band=(band_hz[0] / speed, n_high), model=str(values["coherence"]))
    if not antithetic:
        return tracks
    n = np.fft.rfftfreq(n_samples, length / n_samples)
    rho = np.zeros(n.size)
    rho[1:] = road_tracks.coherency(road, n[1:], track, str(values["coherence"]))
    common = [np.fft.irfft(rho * np.fft.rfft(x), n=n_samples) for x in (tracks.left, tracks.left_slope)]
    return road_tracks.TrackProfiles(tracks.spacing, tracks.left, 2 * common[0] - tracks.right,
                                     tracks.left_slope, 2 * common[1] - tracks.right_slope, track)


def simulate_full_car(values: Mapping, tracks: road_tracks.TrackProfiles, speed: float, dt: float,
                      settle: float) -> dict[str, float]:
    """Mean squares of the family's rows over exactly one period of the periodic road ``tracks`` in steady
    state, by exact time stepping of :func:`full_car_weighted_system` (the rows of ``fr.ROWS``; the pitch
    and roll to the axles from the simulated travels, ``(Δ_rear − Δ_front)/L`` and the axles' mean of
    ``(Δ_L − Δ_R)/2t``).

    The car starts at rest on the road's first elevations and is driven over ``settle`` s of road, then
    over one period; the wheels' elevations come from :func:`road_tracks.wheel_inputs` (the rear wheels
    ``L / V`` behind) and are joined linearly between the steps. Over a whole period the sampled mean
    square is the sum over the synthesised lines of their power, whatever the phases (no leakage).
    """
    period = tracks.length / speed
    n_record, n_settle = int(round(period / dt)), int(round(settle / dt))
    if abs(n_record * dt - period) > 1e-9 * period:
        raise ValueError(f"the road's period {period:g} s must be a whole number of steps dt = {dt:g} s")
    twice = road_tracks.TrackProfiles(tracks.spacing, *(np.tile(x, 2) for x in (
        tracks.left, tracks.right, tracks.left_slope, tracks.right_slope)), tracks.track_width)
    L = values["cog_to_front_axle"] + values["cog_to_rear_axle"]
    _, z, _ = road_tracks.wheel_inputs(twice, speed, (n_settle + n_record) * dt, dt, "full", wheelbase=L)
    A, B, C = full_car_weighted_system(values)
    x0 = np.zeros(A.shape[0])
    n = fr.displacement_system(values)[0].shape[0]
    x0[n:n + 4] = z[0]                                   # at rest (q = 0) on the road r = z(0)
    # the travels' combinations ride along as two extra outputs
    col = {r: i for i, r in enumerate(FULL_CAR_SIM_ROWS)}
    tf, tr = 0.5 * values["front_track"], 0.5 * values["rear_track"]
    pitch, roll = np.zeros(len(col)), np.zeros(len(col))
    for c, p, r in zip(full_car.CORNERS, (-0.5 / L, -0.5 / L, 0.5 / L, 0.5 / L),
                       (0.25 / tf, -0.25 / tf, 0.25 / tr, -0.25 / tr), strict=True):
        pitch[col[f"travel_{c}"]], roll[col[f"travel_{c}"]] = p, r
    C = np.vstack([C, pitch @ C, roll @ C])
    ms = _modal_mean_squares(A, B, C, np.diff(z, axis=0) / dt, dt, x0, slice(n_settle, n_settle + n_record))
    return dict(zip((*FULL_CAR_SIM_ROWS, "pitch_to_axles", "roll_to_axles"), ms.tolist(), strict=True))


def simulated_variances(values: Mapping, speed: float, seed: int, period: float,
                        antithetic: bool = False) -> dict[str, float]:
    """The rows' variances at ``speed`` from :func:`simulate_full_car` over the two bands of
    :data:`FULL_CAR_BANDS` (independent roads, seeds ``(seed, 0)`` and ``(seed, 1)``; the variances of
    independent inputs add), the ride band over ``period`` s (with ``antithetic``: the mean over the
    pair of :func:`full_car_road`), the tyre band over :data:`TYRE_BAND_RECORD` (its lines are above
    2 cycle/m, where the left/right coherency is below 1e-7: the pair would repeat it)."""
    total: dict[str, float] = {}
    for band, (lo, hi, dt, settle) in enumerate(FULL_CAR_BANDS):
        record = period if band == 0 else TYRE_BAND_RECORD
        pair = (False, True) if antithetic and band == 0 else (False,)
        for partner in pair:
            tracks = full_car_road(values, speed, (lo, hi), record, (seed, band), antithetic=partner)
            for row, ms in simulate_full_car(values, tracks, speed, dt, settle).items():
                total[row] = total.get(row, 0.0) + ms / len(pair)
    return total


def full_car_outputs(values: Mapping, per_speed: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """The outputs of ``full_car_ride`` that a simulation gives, from the rows' variances at each speed of
    ``values["speeds"]``, by their documented definitions (docs/ride.md; ISO 2631-1 Eq. 9 by
    :func:`iso2631.vibration_total_value`)."""
    shares = speed_sweep.weights(values)
    vtv = [iso2631.vibration_total_value({axis: np.sqrt(v[row]) for row, axis in FULL_CAR_SEAT_AXES.items()})
           for v in per_speed]
    static = dict(zip("FR", fr.static_corner_loads(values), strict=True))
    damping = {"F": values["damping_front"], "R": values["damping_rear"]}
    corners = full_car.CORNERS
    return {
        "seat_vtv": float(np.dot(shares, vtv)),
        "seat_vtv_worst": float(max(vtv)),
        "seat_az_wk_rms": float(np.dot(shares, [np.sqrt(v["seat_accel_z"]) for v in per_speed])),
        "tyre_load_ratio_worst": max(np.sqrt(v[f"tyre_load_{c}"]) / static[c[0]] for v in per_speed
                                     for c in corners),
        "travel_3sigma_worst": 3 * max(np.sqrt(v[f"travel_{c}"]) for v in per_speed for c in corners),
        "pitch_rms_worst": max(np.sqrt(v["pitch_to_axles"]) for v in per_speed),
        "roll_rms_worst": max(np.sqrt(v["roll_to_axles"]) for v in per_speed),
        "damper_power": sum(damping[c[0]] * per_speed[0][f"damper_velocity_{c}"] for c in corners),
    }


def _output_differences(simulated: Mapping[str, float], exact: Mapping[str, object]) -> dict[str, float]:
    return {k: v / float(exact[k]) - 1 for k, v in simulated.items()}


def benchmark_full_car(n_candidates: int = 200, repeats: int = 3, pilot_seeds: int = 6,
                       pilot_period: float = 100.0, target: float = 0.01, seed: int = 0) -> list[dict]:
    """The family's exact statistics per candidate against a time simulation good to ``target`` (1 %).

    The exact side: ``Problem.evaluate`` of ``full_car_tuning`` on a population of ``n_candidates``
    (the baseline and random designs in the box, the way a population solver calls it), and one CasADi
    evaluation (``problem.symbolic()``, the function IPOPT calls) per candidate. The simulation side, for
    the baseline car and the IPOPT optimum's springs and dampers with anti-roll bars: plain seeded roads
    (:func:`simulated_variances`, the three speeds, both bands); a pilot of ``pilot_seeds`` roads of
    ``pilot_period`` s measures each output's seed-to-seed standard deviation ``s``, and the record that
    gives the slowest-converging output a ``target`` standard error is ``T = pilot_period (s / target)²``
    (rounded up to whole seconds). Then, ``repeats`` times and interleaved with the exact side, one
    simulation of ``T`` per speed (a fresh seed each time) is timed; the minimum of each side is kept
    and the simulated outputs are compared with the exact ones.
    """
    import casadi as ca

    from workbench.spec import load_spec

    problem = load_spec(Path(__file__).resolve().parents[1] / "problems" / "full_car_tuning.toml").build()
    rng = np.random.default_rng(seed)
    base = problem.baseline()
    box = problem.upper - problem.lower
    X = np.vstack([[base[n] for n in problem.variable_names],
                   problem.lower + rng.random((n_candidates - 1, problem.n_var)) * box])
    sym = problem.symbolic()
    casadi_f = ca.Function("full_car", [sym.x], [sym.f, sym.g])
    rows = []
    for label, x in (("baseline", base), ("optimum springs/dampers + bars", FULL_CAR_TUNED)):
        values = {**problem.parameters, **x}
        speeds = speed_sweep.speeds(values)
        exact = fr.FullCarRide().model(values)
        pilot = [_output_differences(full_car_outputs(values, [
            simulated_variances(values, v, 1000 + k, pilot_period) for v in speeds]), exact)
            for k in range(pilot_seeds)]
        names = list(pilot[0])
        spread = np.array([[d[name] for name in names] for d in pilot]).std(axis=0, ddof=1)
        slowest = names[int(np.argmax(spread))]
        record = float(np.ceil(pilot_period * (spread.max() / target) ** 2))
        t_exact = t_casadi = t_sim = np.inf
        worst = []
        for r in range(repeats):
            start = time.perf_counter()
            problem.evaluate(X)
            t_exact = min(t_exact, (time.perf_counter() - start) / n_candidates)
            start = time.perf_counter()
            for xi in X[:20]:
                casadi_f(xi)
            t_casadi = min(t_casadi, (time.perf_counter() - start) / 20)
            start = time.perf_counter()
            per_speed = [simulated_variances(values, v, 2000 + r, record) for v in speeds]
            t_sim = min(t_sim, time.perf_counter() - start)
            diff = _output_differences(full_car_outputs(values, per_speed), exact)
            worst.append(max(diff.items(), key=lambda kv: abs(kv[1])))
        rows.append({"candidate": label, "record_s_per_speed": record, "slowest_output": slowest,
                     "pilot_seed_sd": float(spread.max()), "exact_s_per_candidate": t_exact,
                     "casadi_s_per_candidate": t_casadi, "simulation_s": t_sim, "speedup": t_sim / t_exact,
                     "casadi_speedup": t_sim / t_casadi,
                     "simulation_worst_difference": [f"{k} {v:+.4f}" for k, v in worst]})
    return rows


if __name__ == "__main__":
    for r in (1e-2, 1e-3):
        result = benchmark_exact_vs_simulation(n_candidates=200, rtol=r, repeats=3)
        print(f"rtol {r:g}: " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                          for k, v in result.items()))
    for row in benchmark_full_car():
        print("full car, " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                       for k, v in row.items()))
