"""Damper power on random roads, and what a regenerative damper harvests of it (book Ch. 4).

Written once for floats, NumPy batches (a population, broadcast together) and CasADi expressions
through :mod:`workbench.models.backend`:

Random roads (Eq. 4.1–4.4)
    The instantaneous damper power is ``P = c v²`` with ``v = ẏ2 - ẏ1`` the damper
    (suspension) velocity (Eq. 4.1), so its mean is ``c E[v²]`` (Eq. 4.2 per unit
    time). :func:`damper_velocity_variance` gives ``E[v²]`` of the quarter car of
    :mod:`workbench.models.quarter_car` exactly from one Lyapunov equation; on an ISO
    8608 road (waviness 2, white road velocity of one-sided PSD ``S_v``) the result is
    ``c E[v²] = kt S_v / 4 = π² G_r V kt`` with ``G_r = G_d(n0) n0²``: independent of
    ``ms``, ``mu``, ``ks`` and ``cs`` and linear in the speed (Zuo & Zhang 2013, "Energy
    harvesting, ride comfort, and road handling of regenerative vehicle suspensions",
    J. Vib. Acoust. 135(1) 011002; the book's remark after Eq. 4.4).
    :func:`power_speed_sweep` is the speed sweep of the book's Fig. 4.10.
Regenerative electromagnetic damper
    A permanent-magnet motor (constant ``k_e`` in V·s/rad = N·m/A) driven through a
    ball screw or rack (ratio ``r`` in rad/m) into coil resistance ``R_c`` and load
    ``R_L``: ``emf = k_e r v``, ``i = emf/(R_c + R_L)``, motor torque ``k_e i``, damper
    force ``F = r k_e i / η_m`` for a transmission of efficiency ``η_m`` (rotor power
    ``η_m F v``), hence ``c_eq = (k_e r)² / (η_m (R_c + R_L))`` (Karnopp 1989,
    "Permanent magnet linear motors used as variable mechanical dampers for vehicle
    suspensions", Veh. Syst. Dyn. 18(4); Gupta, Mulcahy & Wang 2006, "Design of
    electromagnetic shock absorbers", Int. J. Mech. Mater. Des. 3). A linear motor is
    ``r = 1`` with ``k_e`` in V·s/m = N/A.

The harmonic road of Eq. 4.5–4.16 is :mod:`workbench.models.harmonic_power`, the obstacle energy
of Sec. 4.3 :mod:`workbench.models.obstacle_energy`. SI units throughout: m, s, kg, N, W, Ω.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from workbench.models import backend as bk
from workbench.models import lyapunov, quarter_car, road
from workbench.models.checks import broadcast_shape, check, positive

#: Keys of :func:`power_speed_sweep`, in order: speed (m/s), damper-velocity RMS (m/s),
#: mean damper power (W), RMS of the instantaneous damper power (W).
SWEEP_KEYS = ("speed", "velocity_rms", "mean_power", "power_rms")
#: Keys of :func:`regenerative_powers`, in order (W): mechanical power absorbed by the
#: damper, electrical power into the load, heat in the coil, transmission loss.
EM_POWER_KEYS = ("absorbed", "load", "coil", "transmission")


# ------------------------------------------------------------------ random roads
def mean_damper_power(c: Any, velocity_variance: Any) -> Any:
    """Mean power dissipated by a linear damper, ``P = c E[v²]`` (Eq. 4.1–4.2), W.

    Parameters
    ----------
    c
        Damping coefficient (N·s/m), > 0.
    velocity_variance
        Mean square of the damper (relative) velocity ``E[v²]`` (m²/s²), >= 0, from
        any model, e.g. :func:`damper_velocity_variance`.

    Floats, NumPy arrays (broadcast) or CasADi expressions.
    """
    check("c", c)
    check("velocity_variance", velocity_variance, strict=False, allowed=">= 0")
    return c * velocity_variance


def damper_velocity_variance(ms: Any, mu: Any, ks: Any, cs: Any, kt: Any,
                             velocity_psd: Any) -> Any:
    """Exact ``E[(ẏ2 - ẏ1)²]`` of the quarter car on white road velocity (m²/s²).

    Parameters
    ----------
    ms, mu
        Sprung and unsprung mass (kg).
    ks, cs
        Suspension stiffness (N/m) and damping (N·s/m).
    kt
        Tyre stiffness (N/m).
    velocity_psd
        One-sided PSD ``S_v`` of the road velocity (m²/s² per Hz), e.g.
        ``road.iso8608_velocity_psd("C", 20.0)``; ``S_v = 4π² G_d(n0) n0² V``.

    Every argument is a float, a NumPy array (broadcast together: a population, a
    speed grid) or a CasADi scalar; the result is of the same kind.

    Notes
    -----
    States ``x = (y1 - y_b, y2 - y1, ẏ1, ẏ2)`` of
    :func:`quarter_car.state_space` (the actuated model with ``F = 0``); the
    stationary covariance solves ``A P + P Aᵀ + B (S_v/2) Bᵀ = 0``
    (:func:`lyapunov.lyap`) and ``E[v²] = P33 + P22 - 2 P23`` (0-based state indices
    3 and 2). The closed form is ``E[v²] = kt S_v / (4 cs)`` (the tests check it).
    """
    positive(ms=ms, mu=mu, ks=ks, cs=cs, kt=kt)
    check("velocity_psd", velocity_psd, strict=False, allowed=">= 0")
    broadcast_shape(ms=ms, mu=mu, ks=ks, cs=cs, kt=kt, velocity_psd=velocity_psd)
    A, B, _, _ = quarter_car.state_space(ms, mu, ks, cs, kt)
    Q = bk.mtimes(B, bk.mtimes(bk.matrix([[0.5 * velocity_psd]]), bk.transpose(B)))
    P = lyapunov.lyap(A, Q)
    return bk.entry(P, 3, 3) + bk.entry(P, 2, 2) - 2 * bk.entry(P, 2, 3)


def power_speed_sweep(ms: float, mu: float, ks: float, cs: float, kt: float,
                      road_class: str, speeds: Any) -> dict[str, np.ndarray]:
    """Damper power of the quarter car against speed on an ISO 8608 road (Fig. 4.10).

    Parameters
    ----------
    ms, mu, ks, cs, kt
        Quarter car (kg, N/m, N·s/m) as in :func:`damper_velocity_variance`: floats
        or NumPy arrays of one batch shape.
    road_class
        ISO 8608 class ``"A"`` … ``"H"``.
    speeds
        Speeds (m/s), > 0, any shape, e.g. ``np.linspace(5, 60, 12)`` (the book's range).

    Returns
    -------
    dict
        :data:`SWEEP_KEYS`, each of shape ``speeds.shape + batch shape``: ``speed``,
        ``velocity_rms`` ``sqrt(E[v²])``, ``mean_power`` ``cs E[v²]`` and
        ``power_rms`` ``sqrt(E[(cs v²)²]) = sqrt(3) cs E[v²]`` (``v`` Gaussian).

    Notes
    -----
    On an ISO 8608 road the mean power is ``π² G_d(n0) n0² V kt``, exactly linear in
    ``V``. The book's Fig. 4.10 (67.5 W at 60 m/s, linear to 40 m/s and flatter above)
    does not state its vehicle or road; see ``docs/models.md``.
    """
    speeds = np.asarray(check("speeds", speeds), dtype=float)
    batch = broadcast_shape(ms=ms, mu=mu, ks=ks, cs=cs, kt=kt)
    V = speeds.reshape(speeds.shape + (1,) * len(batch))
    var = damper_velocity_variance(ms, mu, ks, cs, kt, road.iso8608_velocity_psd(road_class, V))
    mean = cs * var
    full = speeds.shape + batch
    return {"speed": np.broadcast_to(V, full).copy(), "velocity_rms": np.sqrt(var),
            "mean_power": mean, "power_rms": np.sqrt(3.0) * mean}


# ------------------------------------------------------------------ regenerative damper
def ball_screw_ratio(lead: Any) -> Any:
    """Transmission ratio ``2π / lead`` (rad/m) of a ball screw of ``lead`` (m per turn)."""
    check("lead", lead)
    return 2 * np.pi / lead


def rack_ratio(pinion_radius: Any, gear_ratio: Any = 1.0) -> Any:
    """Transmission ratio ``gear_ratio / pinion_radius`` (rad/m) of a rack and pinion.

    ``gear_ratio`` is the motor turns per pinion turn (>= 1 for a step-up gearbox).
    """
    check("pinion_radius", pinion_radius)
    check("gear_ratio", gear_ratio)
    return gear_ratio / pinion_radius


def _em_args(k_e: Any, ratio: Any, r_coil: Any, r_load: Any, efficiency: Any) -> None:
    positive(k_e=k_e, ratio=ratio)
    check("r_coil", r_coil, strict=False, allowed=">= 0")
    check("r_load", r_load, strict=False, allowed=">= 0")
    if not (bk.is_symbolic(r_coil, r_load)
            or np.all(np.asarray(r_coil, dtype=float) + np.asarray(r_load, dtype=float) > 0)):
        raise ValueError("r_coil + r_load must be > 0 (allowed: a circuit with resistance)")
    check("efficiency", efficiency, upper=1.0, allowed="in (0, 1]")


def regenerative_damping(k_e: Any, ratio: Any, r_coil: Any, r_load: Any,
                         efficiency: Any = 1.0) -> Any:
    """Equivalent damping coefficient of an electromagnetic damper (N·s/m).

    ``c_eq = (k_e r)² / (η_m (R_c + R_L))``.

    Parameters
    ----------
    k_e
        Motor constant (V·s/rad = N·m/A; for a linear motor V·s/m = N/A with
        ``ratio = 1``), > 0.
    ratio
        Transmission ratio ``r`` (rad/m): :func:`ball_screw_ratio`,
        :func:`rack_ratio`, or 1 for a linear motor.
    r_coil, r_load
        Coil and load resistance (Ω), >= 0 with a positive sum.
    efficiency
        Transmission efficiency ``η_m`` in (0, 1]: the rotor receives ``η_m`` of the
        mechanical power, so the damper force is ``r k_e i / η_m``.

    Floats, NumPy arrays (broadcast) or CasADi expressions. Derivation: the emf
    ``k_e r v`` drives ``i = k_e r v/(R_c + R_L)``; the motor torque ``k_e i`` needs the
    linear force ``r k_e i / η_m`` (Karnopp 1989; Gupta et al. 2006).
    """
    _em_args(k_e, ratio, r_coil, r_load, efficiency)
    return (k_e * ratio) ** 2 / (efficiency * (r_coil + r_load))


def regenerative_powers(k_e: Any, ratio: Any, r_coil: Any, r_load: Any,
                        velocity_variance: Any, efficiency: Any = 1.0) -> dict[str, Any]:
    """Mean powers of an electromagnetic damper at damper-velocity mean square ``E[v²]`` (W).

    Parameters
    ----------
    k_e, ratio, r_coil, r_load, efficiency
        As :func:`regenerative_damping`.
    velocity_variance
        ``E[v²]`` (m²/s²), >= 0: a random road (:func:`damper_velocity_variance` with
        ``cs`` the total damping, ``c_eq`` plus any passive damper) or ``V²/2`` for a
        sine of velocity amplitude ``V``.

    Returns
    -------
    dict
        :data:`EM_POWER_KEYS`: ``absorbed`` ``c_eq E[v²]``; ``load``
        ``η_m R_L/(R_c + R_L)`` of it (the electrical power delivered,
        ``E[i²] R_L``); ``coil`` ``η_m R_c/(R_c + R_L)`` of it (``E[i²] R_c``);
        ``transmission`` ``(1 - η_m)`` of it. They sum to ``absorbed``.
    """
    check("velocity_variance", velocity_variance, strict=False, allowed=">= 0")
    absorbed = regenerative_damping(k_e, ratio, r_coil, r_load, efficiency) * velocity_variance
    electrical = efficiency * absorbed
    total = r_coil + r_load
    return {"absorbed": absorbed, "load": electrical * r_load / total,
            "coil": electrical * r_coil / total, "transmission": absorbed - electrical}
