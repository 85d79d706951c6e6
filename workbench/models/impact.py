"""Discrete obstacles and impact forces (book Sec. 2.1, Eq. 2.1–2.11).

Two pieces:

Obstacle crossing (Eq. 2.6–2.8 profiles)
    A linear ride model — the quarter car of :mod:`workbench.models.quarter_car`, a rigid body
    on ``k`` corners of :mod:`workbench.models.sprung_body`, or the full car of
    :mod:`workbench.models.full_car` — crosses one discrete :class:`Obstacle` (raised-cosine
    bump, pothole, rectangular or trapezoidal cleat, one sine wave, triangle; the profiles of
    :mod:`workbench.models.road`) at a constant speed ``V``. The tyre is a point follower of
    stiffness ``kt``. In the coordinates ``q`` of those modules (measured from the static
    equilibrium under gravity, road elevations ``r``)::

        M q̈ + C q̇ + K q = K_r r + Σ_i e_i max(0, kt_i d_i - F0_i)      (unilateral tyre)

    with ``d_i = w_i - r_i`` the tyre deflection, ``F0_i`` the static tyre load and ``e_i`` the
    unit vector of wheel ``i``: the total tyre force ``F0_i - kt_i d_i`` cannot pull, so when it
    would the wheel flies (lift-off) under its suspension force and gravity. Without the
    ``max`` term (``unilateral=False``) the model is the linear one of those modules. The
    non-linear model is linear between lift-off and touch-down events, so it is integrated by
    :func:`scipy.integrate.solve_ivp` (DOP853) piece by piece between the profile's kinks, with
    event location on ``kt_i d_i - F0_i = 0``. :func:`quarter_car_crossing`,
    :func:`body_crossing` and :func:`full_car_crossing` return a :class:`Crossing`: time
    series, peak and minimum tyre force, airborne intervals, peak body acceleration, travel
    extremes and the energy the dampers dissipate (rest to rest: the exact linear free-decay
    tail is added, as in :func:`workbench.models.obstacle_energy.obstacle_energy`).

Rigid wheel on an obstacle edge (Eq. 2.3–2.4, 2.9–2.11)
    A rigid wheel of radius ``r``, mass ``m`` and centroidal inertia ``Ī`` touching the edge
    of a step of height ``h``. The book's contact angle ``θ`` (Fig. 2.2) is that of the line
    from the edge to the wheel centre above the road, ``sin θ = 1 - h/r``, so the edge's
    reaction ``N`` along that line has the horizontal and vertical components
    ``F_l = N cos θ`` and ``F_v = N sin θ`` of Eq. 2.11. :func:`edge_contact_angle`,
    :func:`edge_dynamics` (Eq. 2.9–2.11: the wheel pivoting on the edge, moment balance
    corrected), :func:`step_climb` (the quasi-static push, torque and friction to climb) and
    :func:`step_impact` (impulse–momentum, Eq. 2.3–2.4: the velocity change and mean force of
    the impact on the edge), with :func:`kelvin_voigt_contact` for a contact duration and
    restitution. These take floats, NumPy arrays (broadcast together) or CasADi expressions.

**Erratum, Eq. 2.10 (moment line).** The book prints
``N cos θ · l sin θ + N cos θ · l cos θ - T = Ī + m_t r²``: the right side has no angular
acceleration, the second term repeats ``N cos θ`` for ``N sin θ``, and a reaction along the
radius has no moment about the edge (about the centre its two components' moments cancel,
``N sin θ · r cos θ - N cos θ · r sin θ = 0``). The inertia ``Ī + m_t r²`` is that about the
edge (parallel axes), so the balance is taken there::

    (Ī + m r²) θ̈ = T + (N_t - R_r) r sin θ - m g r cos θ

(Eq. 2.10 corrected; ``θ̇`` the wheel's rotation rate while it pivots on the edge). See
``docs/models.md``.

SI units: m, s, kg, N, N·m, J, rad.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from workbench.models import backend as bk
from workbench.models import full_car, lyapunov, quarter_car, road
from workbench.models import sprung_body as sb
from workbench.models.checks import check

#: Standard gravity (m/s²) of the static tyre loads and of :func:`edge_dynamics`.
GRAVITY = 9.80665
#: Obstacle shapes of :class:`Obstacle`.
OBSTACLES = ("bump", "pothole", "cleat", "sine", "triangle")
#: Coordinates of :func:`quarter_car_crossing` (those of :func:`quarter_car.mass_matrix`).
QUARTER_CAR_COORDINATES = ("wheel", "body")
#: Keys of :func:`edge_dynamics`, in order: ``θ̈`` (rad/s²), centre acceleration ``a_x``,
#: ``a_y`` (m/s²), edge force components ``F_l`` (backwards), ``F_v`` (up), radial ``N``
#: and tangential (along the centre's path) components (N).
EDGE_KEYS = ("angular_acceleration", "accel_x", "accel_y", "longitudinal", "vertical", "normal",
             "tangential")
#: Keys of :func:`step_climb`, in order: contact angle ``θ`` (rad), the axle push of a towed wheel
#: (N), the torque of a driven wheel (N·m) and the friction coefficient the driven wheel needs.
CLIMB_KEYS = ("angle", "push", "torque", "friction")
#: Keys of :func:`step_impact`, in order: ``θ`` (rad); impulses on the wheel (N·s) along the radius
#: and the tangent, and horizontal and vertical; velocity change and velocity after (m/s);
#: rolling rate after (rad/s); kinetic energy lost (J); friction coefficient needed; mean
#: horizontal (backwards) and vertical force over the contact time (N).
IMPACT_KEYS = ("angle", "normal_impulse", "tangential_impulse", "impulse_x", "impulse_y",
               "delta_vx", "delta_vy", "vx", "vy", "omega", "energy_loss", "friction",
               "longitudinal_force", "vertical_force")
#: Keys of :func:`kelvin_voigt_contact`: contact duration (s) and coefficient of restitution.
CONTACT_KEYS = ("duration", "restitution")

_MAX_EVENTS = 10_000


# ------------------------------------------------------------------ argument checks
def _check_step(height: Any, radius: Any) -> None:
    """``0 <= h < r``: the edge must be below the wheel centre."""
    check("radius", radius)
    check("height", height, strict=False, allowed=">= 0 and < radius")
    if not bk.is_symbolic(height, radius) and np.any(np.asarray(height, dtype=float)
                                                     >= np.asarray(radius, dtype=float)):
        raise ValueError("height >= radius is not allowed (allowed: 0 <= height < radius; a step as "
                         "high as the wheel centre cannot be climbed by rolling)")


def _scalar(name: str, value: Any, **bounds: Any) -> float:
    """A checked float (simulations take floats; loop over a population)."""
    if bk.is_symbolic(value) or np.ndim(value) != 0:
        raise ValueError(f"{name} has shape {np.shape(value)} (allowed: a float; loop over a population)")
    check(name, value, **bounds)
    return float(value)


# ------------------------------------------------------------------ obstacles
@dataclass(frozen=True)
class Obstacle:
    """One discrete obstacle on level ground, starting at distance ``x = 0`` (book Eq. 2.6–2.8).

    Attributes
    ----------
    shape
        One of :data:`OBSTACLES`: ``"bump"`` the raised cosine ``h (1 - cos 2πx/l)/2``
        (:func:`road.bump`); ``"pothole"`` the same downwards, depth ``h``; ``"cleat"`` height
        ``h`` over length ``l`` with linear ramps of length ``ramp`` at both ends (Eq. 2.8,
        :func:`road.trapezoid`), a rectangular step when ``ramp = 0``; ``"sine"`` one wave
        ``h sin(2πx/l)`` (Eq. 2.6 with its range corrected, :func:`road.sinusoid`);
        ``"triangle"`` apex ``h`` at ``l/2`` (Eq. 2.7 corrected, :func:`road.triangle`).
    height
        ``h`` (m), > 0.
    length
        ``l`` (m), > 0.
    ramp
        Cleat ramp length (m), ``0 <= ramp <= l/2``; only for ``"cleat"``.
    """

    shape: str
    height: float
    length: float
    ramp: float = 0.0

    def __post_init__(self) -> None:
        if self.shape not in OBSTACLES:
            raise ValueError(f"shape = {self.shape!r} is not allowed (allowed: {', '.join(OBSTACLES)})")
        height = _scalar("height", self.height)
        length = _scalar("length", self.length)
        ramp = _scalar("ramp", self.ramp, strict=False, upper=0.5 * length,
                       allowed=">= 0 and <= length/2")
        if ramp and self.shape != "cleat":
            raise ValueError(f"ramp = {ramp!r} is given for shape {self.shape!r} (allowed: only a cleat "
                             "has ramps)")
        for name, value in (("height", height), ("length", length), ("ramp", ramp)):
            object.__setattr__(self, name, value)

    @property
    def kinks(self) -> tuple[float, ...]:
        """Distances (m) where the slope (for the rectangular cleat the elevation) is discontinuous."""
        inner = {"triangle": (0.5 * self.length,),
                 "cleat": (self.ramp, self.length - self.ramp)}.get(self.shape, ())
        return tuple(sorted({0.0, *inner, self.length}))

    @property
    def jumps(self) -> bool:
        """True for the rectangular cleat: the elevation jumps at ``x = 0`` and ``x = l``."""
        return self.shape == "cleat" and self.ramp == 0.0

    def elevation(self, x: Any) -> np.ndarray:
        """Road elevation (m) at distance ``x`` (m) from the start; zero off the obstacle."""
        x = np.asarray(x, dtype=float)
        h, length = self.height, self.length
        if self.shape == "bump":
            return np.asarray(road.bump(x, h, length))
        if self.shape == "pothole":
            return -np.asarray(road.bump(x, h, length))
        if self.shape == "sine":
            return np.asarray(road.sinusoid(x, h, length))
        if self.shape == "triangle":
            return np.asarray(road.triangle(x, h, length))
        if self.jumps:
            return np.where((x >= 0.0) & (x < length), h, 0.0)
        return np.asarray(road.trapezoid(x, 0.0, self.ramp, length - self.ramp, length, h))


# ------------------------------------------------------------------ crossing
@dataclass(frozen=True)
class Crossing:
    """One obstacle crossing (:func:`quarter_car_crossing`, :func:`body_crossing`, :func:`full_car_crossing`).

    Series are sampled at ``t = j dt``; the peaks and minima also include the state at every
    event and kink (both sides of a jump of the rectangular cleat). Per-corner arrays have the
    corner order of the model, body arrays its body DOFs (quarter car: heave only).
    """

    t: np.ndarray                   #: (N,) time (s); the first corner reaches the obstacle at t = 0
    coordinates: tuple[str, ...]    #: names of the columns of ``q`` and ``qdot``
    q: np.ndarray                   #: (N, n) coordinates from the static equilibrium (m, rad)
    qdot: np.ndarray                #: (N, n) their rates (m/s, rad/s)
    road: np.ndarray                #: (N, k) road elevation under each wheel (m)
    tyre_force: np.ndarray          #: (N, k) total tyre force (N, >= 0 with lift-off)
    travel: np.ndarray              #: (N, k) suspension travel (m, > 0 extension)
    body_accel: np.ndarray          #: (N, nb) body accelerations (m/s², rad/s²)
    static_load: np.ndarray         #: (k,) static tyre loads F0 (N)
    peak_tyre_force: np.ndarray     #: (k,) largest total tyre force (N)
    min_tyre_force: np.ndarray      #: (k,) smallest total tyre force (N; 0: lift-off; < 0: linear tyre pulls)
    airborne: tuple[tuple[tuple[float, float], ...], ...]  #: per corner, (lift-off, touch-down) times (s)
    airborne_time: np.ndarray       #: (k,) total time in the air (s)
    peak_body_accel: np.ndarray     #: (nb,) largest |body acceleration| (m/s², rad/s²)
    travel_max: np.ndarray          #: (k,) largest extension (m)
    travel_min: np.ndarray          #: (k,) smallest travel, i.e. largest compression if < 0 (m)
    damper_energy: float            #: energy dissipated by the dampers, rest to rest (J)
    tail_energy: float              #: the part of it after the last sample (linear free decay, J)

    @property
    def peak_dynamic_tyre_force(self) -> np.ndarray:
        """(k,) largest dynamic tyre force ``peak_tyre_force - static_load`` (N)."""
        return self.peak_tyre_force - self.static_load


@dataclass(frozen=True)
class _Car:
    """A linear ride model in second-order form, coordinates from the static equilibrium."""

    M: np.ndarray          # (n, n) mass matrix
    C: np.ndarray          # (n, n) damping matrix
    K: np.ndarray          # (n, n) stiffness matrix (tyres included)
    Kr: np.ndarray         # (n, k) road input matrix
    G: np.ndarray          # (k, n) travels s = G q
    weight: np.ndarray     # (n,) generalised gravity force
    body: list[int]        # body coordinate indices
    wheel: list[int]       # wheel coordinate indices, corner order
    kt: np.ndarray         # (k,) tyre stiffnesses
    x: np.ndarray          # (k,) corner positions ahead of the CoG (m)
    names: tuple[str, ...]


def _simulate(car: _Car, obstacle: Obstacle, speed: float, hit: np.ndarray, unilateral: bool,
              settle: float, dt: float | None, rtol: float) -> Crossing:
    """Integrate the crossing piece by piece between kinks and lift-off/touch-down events."""
    import scipy.integrate  # on first use: the CLI starts without SciPy

    n, k = car.M.shape[0], len(car.wheel)
    Minv = np.linalg.inv(car.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ car.K, -Minv @ car.C]])
    eig = np.linalg.eigvals(A)
    if np.max(eig.real) >= 0.0:
        raise ValueError("the linear car is not asymptotically stable (a mode without damping; "
                         "allowed: cs > 0 at the corners)")
    dt = 2 * np.pi / np.max(np.abs(eig)) / 100.0 if dt is None else _scalar("dt", dt)
    q0 = np.linalg.solve(car.K, car.weight)
    F0 = -car.kt * q0[car.wheel]                       # static tyre loads (road at 0)
    if np.any(F0 <= 0.0):
        raise ValueError("a static tyre load is not positive (allowed: a body whose weight every "
                         "tyre carries)")
    hit_x = car.x[hit]
    delay = np.where(hit, (np.max(hit_x) - car.x) / speed, 0.0)  # each wheel reaches x = 0 at t = delay
    breaks = sorted({float(d + kink / speed) for d, h in zip(delay, hit) if h for kink in obstacle.kinks})
    settle = np.ceil(settle / dt) * dt                 # the series end on the grid
    segments = list(zip([0.0] + breaks, breaks + [np.ceil((breaks[-1] + settle) / dt) * dt]))
    h = obstacle.height
    scale = np.concatenate([np.full(n, h), np.full(n, h * speed / obstacle.length), [np.sum(car.kt) * h**2]])

    def road_fn(ta: float, tb: float) -> Callable[[np.ndarray], np.ndarray]:
        if obstacle.jumps:  # constant over a piece: the side of the jump the piece lies on
            const = np.where(hit, obstacle.elevation(speed * (0.5 * (ta + tb) - delay)), 0.0)
            return lambda t: np.broadcast_to(const[:, None], (k, np.size(t)))
        return lambda t: np.where(hit[:, None], obstacle.elevation(speed * (np.atleast_1d(t)[None, :]
                                                                             - delay[:, None])), 0.0)

    def forces(Q: np.ndarray, V: np.ndarray, R: np.ndarray, air: np.ndarray) -> tuple[np.ndarray, ...]:
        """Accelerations, total tyre forces and lift-off function ``kt d - F0`` for columns of states."""
        D = Q[car.wheel] - R
        g = car.kt[:, None] * D - F0[:, None]
        f = -car.K @ Q - car.C @ V + car.Kr @ R
        tyre = -g
        if unilateral:
            f[car.wheel] += np.where(air[:, None], g, 0.0)
            tyre = np.where(air[:, None], 0.0, np.maximum(tyre, 0.0))  # >= 0 also at an event
        return Minv @ f, tyre, g

    samples: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    extremes: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def record(ts: np.ndarray, Z: np.ndarray, rfun: Callable[[np.ndarray], np.ndarray], air: np.ndarray,
               grid: bool) -> None:
        R = rfun(ts)
        acc, tyre, _ = forces(Z[:n], Z[n:2 * n], R, air)
        travel = car.G @ Z[:n]
        extremes.append((tyre, travel, acc[car.body]))
        if grid:
            samples.append((ts, Z, R, np.vstack([tyre, travel, acc[car.body]])))

    z = np.zeros(2 * n + 1)
    air = np.zeros(k, dtype=bool)
    flights: list[list[tuple[float, float]]] = [[] for _ in range(k)]
    lifted = np.full(k, np.nan)
    n_events = 0

    def switch(i: int, t: float) -> None:
        if air[i]:
            flights[i].append((float(lifted[i]), t))
        else:
            lifted[i] = t
        air[i] = not air[i]

    def reclassify(t: float, rfun: Callable[[np.ndarray], np.ndarray], margin: float,
                   keep: np.ndarray) -> None:
        """Switch every wheel but ``keep`` whose lift-off function is more than ``margin`` F0 past zero
        at ``t``: after a jump of the road (margin 1e-12), or after an event (margin 0) a wheel that
        crossed within rounding of the one that stopped the integration (the next integration starts
        beyond its crossing and would not see it)."""
        g0 = forces(z[:n, None], z[n:2 * n, None], rfun(np.array([t])), air)[2][:, 0]
        for i in np.flatnonzero(np.where(air, g0 < -margin * F0, g0 > margin * F0) & ~keep):
            switch(int(i), t)

    def integrate(ta: float, tb: float) -> None:
        nonlocal z, n_events
        rfun = road_fn(ta, tb)
        if unilateral:
            reclassify(ta, rfun, 1e-12, np.zeros(k, dtype=bool))
        t = ta
        while t < tb:
            mode = air.copy()

            def rhs(s: float, y: np.ndarray, mode: np.ndarray = mode) -> np.ndarray:
                acc = forces(y[:n, None], y[n:2 * n, None], rfun(np.array([s])), mode)[0][:, 0]
                v = y[n:2 * n]
                return np.concatenate([v, acc, [v @ car.C @ v]])

            events = []
            for i in range(k if unilateral else 0):
                def event(s: float, y: np.ndarray, i: int = i) -> float:
                    return float(car.kt[i] * (y[car.wheel[i]] - rfun(np.array([s]))[i, 0]) - F0[i])
                event.terminal = True  # type: ignore[attr-defined]
                event.direction = -1.0 if mode[i] else 1.0  # type: ignore[attr-defined]
                events.append(event)
            sol = scipy.integrate.solve_ivp(rhs, (t, tb), z, method="DOP853", rtol=rtol, atol=rtol * scale,
                                            events=events or None, dense_output=True)
            if sol.status == -1:
                raise RuntimeError(f"obstacle crossing: integration failed at t = {t:.6g} s: {sol.message}")
            t_stop, z_stop = float(sol.t[-1]), sol.y[:, -1]
            j = np.arange(np.ceil(t / dt - 1e-9), np.ceil(t_stop / dt - 1e-9))
            if j.size:
                record(j * dt, sol.sol(j * dt), rfun, mode, grid=True)
            record(np.array([t, t_stop]), np.column_stack([z, z_stop]), rfun, mode, grid=False)
            if sol.status == 1:
                n_events += 1
                if n_events > _MAX_EVENTS:
                    raise RuntimeError(f"obstacle crossing: more than {_MAX_EVENTS} lift-off/touch-down "
                                       "events (chattering contact)")
                stopped = np.array([te.size > 0 for te in sol.t_events])
                for i in np.flatnonzero(stopped):
                    switch(int(i), float(sol.t_events[i][0]))
                z = z_stop
                reclassify(t_stop, rfun, 0.0, stopped)
            t, z = t_stop, z_stop

    for ta, tb in segments:
        integrate(ta, tb)
    t_end = segments[-1][1]
    while np.any(air):  # still in flight: settle until every wheel is down
        integrate(t_end, t_end + settle)
        t_end += settle
    if samples[-1][0][-1] < t_end - 0.5 * dt:  # the last grid point, unless rounding put it in the loop
        record(np.array([t_end]), z[:, None], road_fn(t_end, t_end), air, grid=True)
    W = lyapunov.lyap(A.T, np.block([[np.zeros((n, n)), np.zeros((n, n))], [np.zeros((n, n)), car.C]]))
    tail = float(z[:2 * n] @ W @ z[:2 * n])
    t_all = np.concatenate([s[0] for s in samples])
    Z_all = np.hstack([s[1] for s in samples])
    R_all = np.hstack([s[2] for s in samples])
    out = np.hstack([s[3] for s in samples])
    tyre_x, travel_x, acc_x = (np.hstack([e[i] for e in extremes]) for i in range(3))
    nb = len(car.body)
    return Crossing(t=t_all, coordinates=car.names, q=Z_all[:n].T, qdot=Z_all[n:2 * n].T, road=R_all.T,
                    tyre_force=out[:k].T, travel=out[k:2 * k].T, body_accel=out[2 * k:2 * k + nb].T,
                    static_load=F0, peak_tyre_force=tyre_x.max(axis=1), min_tyre_force=tyre_x.min(axis=1),
                    airborne=tuple(tuple(f) for f in flights),
                    airborne_time=np.array([sum(b - a for a, b in f) for f in flights]),
                    peak_body_accel=np.abs(acc_x).max(axis=1), travel_max=travel_x.max(axis=1),
                    travel_min=travel_x.min(axis=1), damper_energy=float(z[-1]) + tail, tail_energy=tail)


def _run_args(speed: Any, settle: Any, rtol: Any) -> tuple[float, float, float]:
    return (_scalar("speed", speed), _scalar("settle", settle),
            _scalar("rtol", rtol, lower=1e-14, strict=False, upper=1e-3, allowed="in [1e-14, 1e-3]"))


def _obstacle(obstacle: Any) -> Obstacle:
    if not isinstance(obstacle, Obstacle):
        raise ValueError(f"obstacle = {obstacle!r} is not allowed (allowed: an impact.Obstacle)")
    return obstacle


def quarter_car_crossing(ms: float, mu: float, ks: float, cs: float, kt: float, obstacle: Obstacle,
                         speed: float, *, unilateral: bool = True, settle: float = 2.0,
                         dt: float | None = None, rtol: float = 1e-9) -> Crossing:
    """The quarter car (Eq. 3.85, :mod:`workbench.models.quarter_car`) crossing one obstacle.

    Parameters
    ----------
    ms, mu
        Sprung and unsprung mass (kg), > 0.
    ks, cs
        Suspension stiffness (N/m) and damping (N·s/m), > 0.
    kt
        Tyre stiffness (N/m), > 0. The static tyre load is ``F0 = (ms + mu) g``.
    obstacle
        An :class:`Obstacle`.
    speed
        Forward speed ``V`` (m/s), > 0; the road under the wheel is ``r(t) = obstacle.elevation(V t)``.
    unilateral
        True: the tyre cannot pull (lift-off); False: the linear point follower.
    settle
        Time (s) simulated after the wheel leaves the obstacle (longer while it is in the air);
        the damper energy after it is the exact linear free decay.
    dt
        Sample interval of the series (s); default a hundredth of the shortest natural period.
    rtol
        Relative tolerance of the integration (absolute tolerances scaled by the obstacle).

    Returns
    -------
    Crossing
        Coordinates :data:`QUARTER_CAR_COORDINATES` ``(y1, y2)`` (wheel, body, m, up), one corner,
        body DOF heave.

    Notes
    -----
    Floats only (a non-linear simulation; loop over a population). With ``unilateral=False``
    the result is the linear response of :func:`quarter_car.state_space` to the profile.
    """
    params = {name: _scalar(name, value) for name, value in
              dict(ms=ms, mu=mu, ks=ks, cs=cs, kt=kt).items()}
    speed, settle, rtol = _run_args(speed, settle, rtol)
    car = _Car(M=np.asarray(quarter_car.mass_matrix(params["ms"], params["mu"])),
               C=np.asarray(quarter_car.damping_matrix(params["cs"])),
               K=np.asarray(quarter_car.stiffness_matrix(params["ks"], params["kt"])),
               Kr=np.array([[params["kt"]], [0.0]]), G=np.array([[-1.0, 1.0]]),
               weight=-GRAVITY * np.array([params["mu"], params["ms"]]), body=[1], wheel=[0],
               kt=np.array([params["kt"]]), x=np.zeros(1), names=QUARTER_CAR_COORDINATES)
    return _simulate(car, _obstacle(obstacle), speed, np.ones(1, dtype=bool), bool(unilateral), settle, dt,
                     rtol)


def _hit(hit: Any, k: int) -> np.ndarray:
    if hit is None:
        return np.ones(k, dtype=bool)
    if not (isinstance(hit, (list, tuple)) and len(hit) == k and all(isinstance(h, bool) for h in hit)
            and any(hit)):
        raise ValueError(f"hit = {hit!r} is not allowed (allowed: {k} booleans, one per corner, at "
                         "least one True)")
    return np.array(hit)


def _body_car(dofs: tuple[str, ...], M: Any, C: Any, K: Any, Kr: Any, Gt: Any, ms: float, mu: Sequence[float],
              kt: Sequence[float], x: Sequence[float], names: tuple[str, ...]) -> _Car:
    nb, k = len(dofs), len(kt)
    return _Car(M=np.asarray(M), C=np.asarray(C), K=np.asarray(K), Kr=np.asarray(Kr), G=np.asarray(Gt).T,
                weight=-GRAVITY * np.array([ms] + [0.0] * (nb - 1) + list(mu)), body=list(range(nb)),
                wheel=list(range(nb, nb + k)), kt=np.asarray(kt, dtype=float), x=np.asarray(x, dtype=float),
                names=names)


def body_crossing(dofs: Sequence[str], *, ms: float, x: Sequence[float], y: Sequence[float],
                  ks: Sequence[float], cs: Sequence[float], mu: Sequence[float], kt: Sequence[float],
                  obstacle: Obstacle, speed: float, iy: float | None = None, ix: float | None = None,
                  bars: Any = (), hit: Sequence[bool] | None = None, unilateral: bool = True,
                  settle: float = 2.0, dt: float | None = None, rtol: float = 1e-9) -> Crossing:
    """A rigid body on ``k`` corners (:mod:`workbench.models.sprung_body`) crossing one obstacle.

    Parameters
    ----------
    dofs, ms, x, y, ks, cs, mu, kt, iy, ix, bars
        As :func:`sprung_body.state_space`, floats and per-corner lists of floats (``cs > 0``).
        Corner ``i`` at ``x_i`` reaches the obstacle ``(max x - x_i)/V`` after the front corners.
    obstacle, speed, unilateral, settle, dt, rtol
        As :func:`quarter_car_crossing`.
    hit
        Which corners run over the obstacle (default all), e.g. the left track only.

    Returns
    -------
    Crossing
        Coordinates ``sprung_body.names(dofs, k).coordinates`` (body DOFs, then wheels). The
        static tyre loads solve ``K q0 = -g (ms, 0…, mu_i)``: the sprung weight shared by the
        suspension (statically indeterminate on four corners) plus each wheel's weight.
    """
    dofs = tuple(dofs)
    body = dict(x=x, y=y, ks=ks, cs=cs, mu=mu, kt=kt)
    for name, value in body.items():
        if not (isinstance(value, (list, tuple)) and all(np.ndim(v) == 0 for v in value)):
            raise ValueError(f"{name} = {value!r} is not allowed (allowed: a list of floats, one per corner)")
        body[name] = [float(v) for v in value]
    for name, value in (("ms", ms), ("iy", iy), ("ix", ix)):
        if value is not None:
            _scalar(name, value)
    speed, settle, rtol = _run_args(speed, settle, rtol)
    k = len(body["kt"])
    xy = dict(x=body["x"], y=body["y"])
    car = _body_car(dofs, sb.mass_matrix(dofs, ms=ms, mu=body["mu"], iy=iy, ix=ix),
                    sb.damping_matrix(dofs, **xy, cs=body["cs"]),
                    sb.stiffness_matrix(dofs, **xy, ks=body["ks"], kt=body["kt"], bars=bars),
                    sb.road_input_matrix(dofs, kt=body["kt"]), sb.actuator_input_matrix(dofs, **xy),
                    float(ms), body["mu"], body["kt"], body["x"], sb.names(dofs, k).coordinates)
    return _simulate(car, _obstacle(obstacle), speed, _hit(hit, k), bool(unilateral), settle, dt, rtol)


def full_car_crossing(p: full_car.FullCarParams, obstacle: Obstacle, speed: float, *,
                      hit: Sequence[bool] | None = None, unilateral: bool = True, settle: float = 2.0,
                      dt: float | None = None, rtol: float = 1e-9) -> Crossing:
    """The full car (Eq. 3.100–3.106 corrected, :mod:`workbench.models.full_car`) crossing one obstacle.

    ``p`` has float fields (``csf, csr > 0``); ``hit`` selects corners in :data:`full_car.CORNERS`
    order (default all four: an obstacle across the road; ``(True, False, True, False)``: the left
    track). Coordinates :data:`full_car.COORDINATES`; other arguments as :func:`quarter_car_crossing`.
    """
    if not isinstance(p, full_car.FullCarParams):
        raise ValueError(f"p = {p!r} is not allowed (allowed: a full_car.FullCarParams)")
    for name in ("ms", "a", "b", "muf", "mur", "ktf", "ktr", "csf", "csr"):
        _scalar(f"FullCarParams.{name}", getattr(p, name))
    speed, settle, rtol = _run_args(speed, settle, rtol)
    mu, kt = [p.muf, p.muf, p.mur, p.mur], [p.ktf, p.ktf, p.ktr, p.ktr]
    car = _body_car(sb.BODY_DOFS, full_car.mass_matrix(p), full_car.damping_matrix(p),
                    full_car.stiffness_matrix(p), full_car.road_input_matrix(p),
                    full_car.actuator_input_matrix(p), p.ms, mu, kt, [p.a, p.a, -p.b, -p.b],
                    full_car.COORDINATES)
    return _simulate(car, _obstacle(obstacle), speed, _hit(hit, 4), bool(unilateral), settle, dt, rtol)


# ------------------------------------------------------------------ rigid wheel on an edge
def _sin_cos(height: Any, radius: Any) -> tuple[Any, Any]:
    """``sin θ = 1 - h/r`` and ``cos θ = sqrt(h (2r - h))/r`` of the edge contact angle."""
    return 1.0 - height / radius, bk.sqrt(height * (2.0 * radius - height)) / radius


def edge_contact_angle(height: Any, radius: Any) -> Any:
    """Contact angle ``θ`` (rad) of a wheel of radius ``r`` touching the edge of a step of height ``h``.

    ``θ`` is the book's angle (Fig. 2.2, Eq. 2.10–2.11) of the line from the edge to the wheel
    centre above the road, ``sin θ = 1 - h/r``: ``π/2`` on level ground, smaller for a higher
    step. The complementary angle from the vertical ``β = π/2 - θ`` has ``cos β = 1 - h/r``.
    ``0 <= h < r`` (m). Floats, NumPy arrays or CasADi expressions.
    """
    _check_step(height, radius)
    return bk.arccos(_sin_cos(height, radius)[1])


def edge_dynamics(mass: Any, inertia: Any, radius: Any, angle: Any, rate: Any = 0.0, *, torque: Any = 0.0,
                  push: Any = 0.0, rolling_resistance: Any = 0.0, g: float = GRAVITY) -> dict[str, Any]:
    """A rigid wheel pivoting on an obstacle edge: Eq. 2.9–2.11 solved (moment line corrected).

    Parameters
    ----------
    mass, inertia, radius
        ``m`` (kg, the wheel with the load it carries), centroidal inertia ``Ī`` (kg m²), ``r`` (m).
    angle, rate
        ``θ`` (rad, in (0, π): :func:`edge_contact_angle` at first contact, ``π/2`` with the centre
        above the edge, beyond it rolling down the far side of a thin wall) and ``θ̇`` (rad/s): the
        centre is at ``r (-cos θ, sin θ)`` from the edge and the wheel rolls forward over the edge
        at the rate ``θ̇`` (no slip at the edge).
    torque
        Drive torque ``T`` on the wheel (N·m, forward).
    push
        ``N_t``: horizontal force on the wheel at the axle (N, forward).
    rolling_resistance
        ``R_r``: horizontal resisting force at the axle (N).
    g
        Gravity (m/s²).

    Returns
    -------
    dict
        :data:`EDGE_KEYS`: ``θ̈`` from the moment balance about the edge
        ``(Ī + m r²) θ̈ = T + (N_t - R_r) r sin θ - m g r cos θ`` (Eq. 2.10, third line corrected);
        the centre acceleration ``a_x = r (θ̇² cos θ + θ̈ sin θ)``, ``a_y = r (θ̈ cos θ - θ̇² sin θ)``;
        ``F_l = N_t - R_r - m a_x`` and ``F_v = m (a_y + g)`` (Eq. 2.10 first lines, Eq. 2.11): the
        edge force on the wheel is ``(-F_l, F_v)``; its components along the radius
        ``N = F_l cos θ + F_v sin θ`` and along the centre's path ``F_l·(-sin θ) + F_v cos θ``.

    Notes
    -----
    Eq. 2.11 writes ``F_l = N cos θ`` and ``F_v = N sin θ``: the edge force along the radius.
    That holds when its tangential component ``(T - Ī θ̈)/r`` vanishes (moment balance about the
    centre), e.g. quasi-statically without torque; otherwise the edge must also supply friction.
    """
    for name, value in (("mass", mass), ("inertia", inertia), ("radius", radius)):
        check(name, value)
    check("angle", angle, upper=np.pi, upper_strict=True, allowed="in (0, pi)")
    for name, value in (("rate", rate), ("torque", torque), ("push", push),
                        ("rolling_resistance", rolling_resistance)):
        check(name, value, lower=-np.inf, strict=True, allowed="any")
    check("g", g, strict=False, allowed=">= 0")
    s, c = bk.sin(angle), bk.cos(angle)
    alpha = (torque + (push - rolling_resistance) * radius * s - mass * g * radius * c) / (
        inertia + mass * radius**2)
    ax = radius * (rate**2 * c + alpha * s)
    ay = radius * (alpha * c - rate**2 * s)
    fl = push - rolling_resistance - mass * ax
    fv = mass * (ay + g)
    return dict(zip(EDGE_KEYS, (alpha, ax, ay, fl, fv, fl * c + fv * s, -fl * s + fv * c)))


def step_climb(load: Any, height: Any, radius: Any, rolling_resistance: Any = 0.0) -> dict[str, Any]:
    """What a wheel needs to climb a step quasi-statically (Eq. 2.10–2.11 at rest, ``θ̈ = 0``).

    Parameters
    ----------
    load
        ``W``: vertical load on the wheel including its weight (N), > 0.
    height, radius
        Step height ``h`` and wheel radius ``r`` (m), ``0 <= h < r``.
    rolling_resistance
        ``R_r`` (N, >= 0), resisting at the axle.

    Returns
    -------
    dict
        :data:`CLIMB_KEYS`: ``angle`` ``θ`` (:func:`edge_contact_angle`); ``push``: the axle force of
        a towed wheel (``T = 0``), ``N_t = R_r + W cot θ``, for which the edge force is radial
        (Eq. 2.11: ``F_l = N cos θ = W cot θ``, ``F_v = N sin θ = W``); ``torque``: the drive
        torque of a wheel without push, ``T = r (W cos θ + R_r sin θ)``; ``friction``: the friction
        coefficient the driven wheel then needs at the edge, tangential over normal force
        ``(W cos θ + R_r sin θ)/(W sin θ - R_r cos θ)`` (``cot θ = tan β`` without ``R_r``).
        With ``cos β = 1 - h/r`` the push is ``W tan β``.
    """
    check("load", load)
    _check_step(height, radius)
    check("rolling_resistance", rolling_resistance, strict=False, allowed=">= 0")
    s, c = _sin_cos(height, radius)
    tangential = load * c + rolling_resistance * s
    return dict(zip(CLIMB_KEYS, (bk.arccos(c), rolling_resistance + load * c / s, radius * tangential,
                                 tangential / (load * s - rolling_resistance * c))))


def step_impact(mass: Any, inertia: Any, radius: Any, height: Any, speed: Any, contact_time: Any,
                restitution: Any = 0.0) -> dict[str, Any]:
    """Impulse–momentum estimate (Eq. 2.3–2.4) of a rolling wheel hitting the edge of a step.

    Parameters
    ----------
    mass, inertia, radius
        ``m`` (kg), centroidal inertia ``Ī`` (kg m²) and radius ``r`` (m) of a rigid wheel
        rolling without slip at ``speed`` ``V`` (m/s, > 0) on level ground, rate ``V/r``.
    height
        Step height ``h`` (m), ``0 <= h < r``.
    contact_time
        Duration ``Δt`` (s, > 0) of the impact, for the mean forces; e.g. the Kelvin–Voigt
        duration of :func:`kelvin_voigt_contact`.
    restitution
        ``e`` in [0, 1]: the normal velocity of the contact point after the impact is ``-e``
        times that before (0: the wheel ends pivoting on the edge).

    Returns
    -------
    dict
        :data:`IMPACT_KEYS`. The edge impulse ``J = J_n n + J_t t`` (``n`` from the edge to the
        centre, ``t`` along the centre's path) makes the contact point stick:
        ``J_n = m V cos θ (1 + e)`` and ``J_t = V (1 - sin θ) m Ī/(Ī + m r²)``; the finite forces
        (weight, axle) do no impulse in the short contact. Then ``m Δv = J`` (Eq. 2.4), the
        rolling rate ``V/r - r J_t/Ī``, the energy lost, the friction ``J_t/J_n`` the edge needs for
        no slip, and the mean forces ``F_l = -J_x/Δt`` (backwards) and ``F_v = J_y/Δt`` (Eq. 2.3).
        For ``e = 0`` the angular momentum about the edge is conserved,
        ``(Ī + m r²) ω' = m V (r - h) + Ī V/r`` (e.g. Meriam & Kraige, *Engineering Mechanics:
        Dynamics*, rigid-body impulse and momentum).
    """
    for name, value in (("mass", mass), ("inertia", inertia), ("speed", speed),
                        ("contact_time", contact_time)):
        check(name, value)
    _check_step(height, radius)
    check("restitution", restitution, strict=False, upper=1.0, allowed="in [0, 1]")
    s, c = _sin_cos(height, radius)
    jn = mass * speed * c * (1.0 + restitution)
    jt = speed * (1.0 - s) * mass * inertia / (inertia + mass * radius**2)
    jx, jy = -jn * c + jt * s, jn * s + jt * c
    vx, vy = speed + jx / mass, jy / mass
    omega = speed / radius - radius * jt / inertia
    loss = (0.5 * mass * speed**2 + 0.5 * inertia * (speed / radius) ** 2
            - 0.5 * mass * (vx**2 + vy**2) - 0.5 * inertia * omega**2)
    return dict(zip(IMPACT_KEYS, (bk.arccos(c), jn, jt, jx, jy, jx / mass, jy / mass, vx, vy, omega, loss,
                                  jt / jn, -jx / contact_time, jy / contact_time)))


def kelvin_voigt_contact(mass: Any, stiffness: Any, damping_ratio: Any = 0.0) -> dict[str, Any]:
    """Duration and restitution of a normal impact on a linear spring–damper contact.

    A mass ``m`` (kg) hitting a contact of stiffness ``k`` (N/m) and damping ratio
    ``ζ = c/(2 sqrt(k m))`` in [0, 1): the contact lasts half a damped period
    ``Δt = π/(ω_n sqrt(1 - ζ²))``, ``ω_n = sqrt(k/m)``, and ends with the restitution
    ``e = exp(-ζ π/sqrt(1 - ζ²))`` (separation where the deflection returns to zero). For a wheel
    on an edge ``m`` is the wheel's mass (the normal passes through its centre). Returns
    :data:`CONTACT_KEYS`.
    """
    check("mass", mass)
    check("stiffness", stiffness)
    check("damping_ratio", damping_ratio, strict=False, upper=1.0, upper_strict=True, allowed="in [0, 1)")
    root = bk.sqrt(1.0 - damping_ratio**2)
    return dict(zip(CONTACT_KEYS, (np.pi / (bk.sqrt(stiffness / mass) * root),
                                   bk.exp(-damping_ratio * np.pi / root))))
