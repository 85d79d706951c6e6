"""Rigid wheel on deformable soil: the Wong–Reece model (book Sec. 3.2, Eq. 3.45–3.64).

Angles are measured at the axle from the downward vertical, positive towards
the front. The contact runs from the exit (rear) angle ``-theta_r`` to the
entry (front) angle ``theta_f``; the normal stress peaks at ``theta_m``.

Stresses
--------
* entry angle ``theta_f = arccos(1 - z / r)`` for sinkage ``z``;
* exit angle ``theta_r = c3 theta_f`` (``c3 = 0``: no rebound, the usual rigid-wheel choice);
* angle of maximum stress ``theta_m = (a0 + a1 s) theta_f`` (Wong & Reece 1967);
* normal stress, front region ``theta_m <= theta <= theta_f`` (Eq. 3.60):
  ``sigma = k r^n (cos(theta) - cos(theta_f))^n``;
  rear region ``-theta_r <= theta < theta_m`` (Eq. 3.61, corrected):
  ``sigma = k r^n (cos(theta_f - (theta + theta_r)/(theta_m + theta_r) (theta_f - theta_m))
  - cos(theta_f))^n``;
  ``k = k_c / b + k_phi`` for the Bekker law (Eq. 3.58) or
  ``(c k'_c + gamma_s b k'_phi) / b^n`` for Bekker–Reece (Eq. 3.59);
* shear displacement (Eq. 3.54; Eq. 3.45 is its zero-slip case)
  ``j = r ((theta_f - theta) - (1 - s)(sin(theta_f) - sin(theta)))``;
* shear stress by Janosi–Hanamoto (Eq. 3.52–3.53).

Forces (Eq. 3.62–3.64), integrals over ``[-theta_r, theta_f]``:
``Fz = r b ∫ (sigma cos + tau sin)``, ``DP = r b ∫ (tau cos - sigma sin)``,
``T = r² b ∫ tau``; gross thrust ``r b ∫ tau cos``, motion (compaction)
resistance ``r b ∫ sigma sin``.

Quadrature
----------
Each region is integrated by fixed Gauss–Legendre nodes ``t`` on ``[0, 1]``
after the substitution ``theta = theta_f - (theta_f - theta_m) t^3`` (front)
and ``theta = -theta_r + (theta_m + theta_r) t^3`` (rear). It clusters nodes
where the stress vanishes like ``(distance)^n`` (entry and exit), which makes
the integrand ``t^(3n+2)``-smooth, and splits at the kink at ``theta_m``. In
both regions the rear-law argument is then ``theta_f - (theta_f - theta_m) t^3``:
the normal stress takes the same values at the front and rear nodes. Twelve
nodes per region give 4e-8 relative or better on every catalogue soil.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from workbench.models import backend as bk
from workbench.models import terrain

#: Gauss–Legendre nodes per contact region (front and rear): 1e-6 relative
#: against adaptive quadrature on every catalogue soil (benchmarks/bench_wheel.py).
N_NODES = 12
#: Power ``p`` of the node substitution ``theta = theta_end - span t^p`` (module notes).
CLUSTERING = 3
#: Largest sinkage the model accepts, as a fraction of the radius (theta_f < 90°).
MAX_SINKAGE_RATIO = 0.999
#: Newton steps (log-sinkage) of the unrolled CasADi solve, from Bekker's closed form.
NEWTON_ITERATIONS = 12


@dataclass(frozen=True)
class WongReece:
    """Soil as a rigid wheel of a given width sees it, and the Wong–Reece constants.

    Fields are floats, NumPy arrays (broadcast together) or CasADi symbols.

    Attributes
    ----------
    modulus
        ``k`` in ``sigma = k h^n`` (N/m^(n+2)); :meth:`bekker` builds it.
    n
        Sinkage exponent (–).
    cohesion
        ``c`` (Pa).
    friction_angle
        ``phi`` (rad).
    shear_modulus
        Janosi–Hanamoto ``K`` (m).
    a0, a1
        ``theta_m = (a0 + a1 s) theta_f``.
    c3
        ``theta_r = c3 theta_f``.
    """

    modulus: Any
    n: Any
    cohesion: Any
    friction_angle: Any
    shear_modulus: Any
    a0: Any = 0.4
    a1: Any = 0.15
    c3: Any = 0.0

    @classmethod
    def bekker(cls, width: Any, k_c: Any, k_phi: Any, n: Any, cohesion: Any, friction_angle: Any,
               shear_modulus: Any, **coefficients: Any) -> WongReece:
        """Bekker law ``k = k_c / b + k_phi`` (Eq. 3.58)."""
        return cls(k_c / width + k_phi, n, cohesion, friction_angle, shear_modulus, **coefficients)


def entry_angle(sinkage: Any, radius: Any) -> Any:
    """Entry (front contact) angle ``theta_f = arccos(1 - z / r)``, rad (Fig. 3.14)."""
    return bk.arccos(1.0 - sinkage / radius)


def exit_angle(theta_f: Any, c3: Any) -> Any:
    """Exit (rear contact) angle magnitude ``theta_r = c3 theta_f``, rad."""
    return c3 * theta_f


def max_stress_angle(theta_f: Any, slip: Any, a0: Any, a1: Any) -> Any:
    """Angle of maximum normal stress ``theta_m = (a0 + a1 s) theta_f``, rad."""
    return (a0 + a1 * slip) * theta_f


def shear_displacement(theta: Any, theta_f: Any, slip: Any, radius: Any) -> Any:
    """Shear displacement ``j = r ((theta_f - theta) - (1 - s)(sin theta_f - sin theta))`` (Eq. 3.54), m."""
    return radius * ((theta_f - theta) - (1.0 - slip) * (bk.sin(theta_f) - bk.sin(theta)))


def normal_stress(theta: Any, theta_f: Any, theta_r: Any, theta_m: Any, radius: Any,
                  modulus: Any, n: Any) -> Any:
    """Normal stress on the rim at ``theta`` (Eq. 3.60 front, 3.61 corrected rear), Pa.

    Zero outside ``[-theta_r, theta_f]``. For plotting and checks; the force
    integrals evaluate the same law at their own nodes.
    """
    rear = theta_f - (theta + theta_r) / (theta_m + theta_r) * (theta_f - theta_m)
    psi = bk.where(theta >= theta_m, theta, rear)
    h = bk.maximum(radius * (bk.cos(psi) - bk.cos(theta_f)), 0.0)
    inside = (theta >= -theta_r) * (theta <= theta_f)
    return bk.where(inside, modulus * h**n, 0.0)


@lru_cache(maxsize=8)
def _nodes(n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """``t^p`` at GL nodes on [0, 1] and the weights of ``∫ f(t^p) p t^(p-1) dt``."""
    t, w = bk.gauss_legendre(n_nodes, 0.0, 1.0)
    return t**CLUSTERING, CLUSTERING * t ** (CLUSTERING - 1) * w


def forces(sinkage: Any, slip: Any, radius: Any, width: Any, soil: WongReece,
           n_nodes: int = N_NODES) -> dict[str, Any]:
    """Wong–Reece forces on a rigid wheel at a given sinkage and slip (Eq. 3.52–3.64).

    Parameters
    ----------
    sinkage
        ``z`` (m), ``0 < z < r``.
    slip
        Longitudinal slip ``s = 1 - V / (r omega)`` (Eq. 3.48).
    radius, width
        Wheel radius ``r`` and width ``b`` (m).
    soil
        :class:`WongReece` parameters.
    n_nodes
        Gauss–Legendre nodes per region.

    Returns
    -------
    dict
        ``vertical_load`` Fz (N, Eq. 3.63–3.64), ``drawbar_pull`` (N, Eq. 3.62),
        ``torque`` (N·m), ``gross_thrust`` and ``motion_resistance`` (N, the two
        terms of Eq. 3.62), ``entry_angle``, ``exit_angle``, ``max_stress_angle`` (rad).
    """
    tf = entry_angle(sinkage, radius)
    tr = exit_angle(tf, soil.c3)
    tm = max_stress_angle(tf, slip, soil.a0, soil.a1)
    tp, w = _nodes(n_nodes)
    tp = bk.node_column(tp, sinkage, slip, radius, width, soil.modulus, soil.shear_modulus,
                        soil.a0, soil.a1, soil.c3, soil.n, soil.cohesion, soil.friction_angle)
    r, b, s = bk.lift(radius), bk.lift(width), bk.lift(slip)
    tf_, tr_, tm_ = bk.lift(tf), bk.lift(tr), bk.lift(tm)
    psi = tf_ - (tf_ - tm_) * tp  # front nodes, and the rear law's argument (module notes)
    h = bk.maximum(r * (bk.cos(psi) - bk.cos(tf_)), 0.0)
    sigma = bk.lift(soil.modulus) * h ** bk.lift(soil.n)
    tau_max = terrain.shear_strength(sigma, bk.lift(soil.cohesion), bk.lift(soil.friction_angle))
    out = {"vertical_load": 0.0, "gross_thrust": 0.0, "motion_resistance": 0.0, "torque": 0.0}
    for theta, span in ((psi, tf_ - tm_), (-tr_ + (tm_ + tr_) * tp, tm_ + tr_)):
        j = shear_displacement(theta, tf_, s, r)
        tau = tau_max * (1.0 - bk.exp(-j / bk.lift(soil.shear_modulus)))
        c, sn = bk.cos(theta), bk.sin(theta)
        scale = r * b * span
        out["vertical_load"] += bk.integrate(scale * (sigma * c + tau * sn), w)
        out["gross_thrust"] += bk.integrate(scale * tau * c, w)
        out["motion_resistance"] += bk.integrate(scale * sigma * sn, w)
        out["torque"] += bk.integrate(scale * r * tau, w)
    out["drawbar_pull"] = out["gross_thrust"] - out["motion_resistance"]
    out.update(entry_angle=tf, exit_angle=tr, max_stress_angle=tm)
    return out


def vertical_load(sinkage: Any, slip: Any, radius: Any, width: Any, soil: WongReece,
                  n_nodes: int = N_NODES) -> Any:
    """Vertical load Fz the soil carries at sinkage ``z`` (Eq. 3.63–3.64), N."""
    return forces(sinkage, slip, radius, width, soil, n_nodes)["vertical_load"]


def tractive_efficiency(drawbar_pull: Any, torque: Any, slip: Any, radius: Any) -> Any:
    """Tractive (power) efficiency ``DP V / (T omega) = DP r (1 - s) / T`` (–).

    Drawbar power over input power with ``V = r omega (1 - s)`` (Eq. 3.48):
    the "tractive power efficiency" the book optimises in Sec. 5.3 (it gives
    no formula; this is the standard definition, Wong).
    """
    return drawbar_pull * radius * (1.0 - slip) / torque


# --------------------------------------------------------------- sinkage solve
def sinkage(load: Any, slip: Any, radius: Any, width: Any, soil: WongReece,
            n_nodes: int = N_NODES) -> Any:
    """Sinkage ``z`` at which the soil carries ``load``: ``Fz(z) = W`` (Eq. 3.64), m.

    NumPy: a vectorised safeguarded solve over the population (see
    :func:`_solve_numpy`); points with no root below ``MAX_SINKAGE_RATIO r``
    (or a non-positive load) are NaN — :func:`load_capacity` tells them apart
    beforehand. CasADi: ``NEWTON_ITERATIONS`` unrolled Newton steps on
    ``log Fz(exp u) = log W`` from Bekker's closed form, so the root has exact
    derivatives with respect to every parameter.
    """
    args = (slip, radius, width, soil)
    if bk.is_symbolic(load, slip, radius, width, *vars(soil).values()):
        return _solve_casadi(load, args, n_nodes)
    return _solve_numpy(load, args, n_nodes)


def load_capacity(slip: Any, radius: Any, width: Any, soil: WongReece,
                  n_nodes: int = N_NODES) -> Any:
    """Largest load the model carries, Fz at ``z = MAX_SINKAGE_RATIO r`` (N)."""
    return vertical_load(MAX_SINKAGE_RATIO * radius, slip, radius, width, soil, n_nodes)


def _initial_sinkage(load: Any, radius: Any, width: Any, soil: WongReece) -> Any:
    """Bekker's closed-form sinkage (Sec. 3.1.2), capped inside the wheel."""
    z0 = terrain.bekker_sinkage(load, width, 2.0 * radius, soil.modulus, soil.n)
    return bk.minimum(z0, 0.5 * radius)


def _solve_numpy(load: Any, args: tuple, n_nodes: int, tol: float = 1e-13,
                 max_iter: int = 60) -> np.ndarray:
    """Safeguarded secant on ``f(u) = log Fz(e^u) - log W``, vectorised over the points.

    ``f`` is nearly linear in ``u = log z`` (Fz ~ z^(n+1/2) at small sinkage), so
    secant steps from Bekker's closed form and 5 % above it converge in a few
    iterations. Every evaluated point narrows a bracket that starts as
    ``[1e-9 r, MAX_SINKAGE_RATIO r]``; a step that leaves the bracket is replaced
    by bisection, so every bracketed point converges. Points without a sign
    change (no root, non-positive load) are NaN.
    """
    slip, radius, width, soil = args
    shape = np.broadcast_shapes(np.shape(load), *(np.shape(a) for a in (slip, radius, width)),
                                *(np.shape(v) for v in vars(soil).values()))
    load = np.broadcast_to(np.asarray(load, dtype=float), shape)
    radius_b = np.broadcast_to(np.asarray(radius, dtype=float), shape)
    with np.errstate(all="ignore"):
        log_w = np.log(np.where(load > 0, load, np.nan))

    def f(u: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            return np.log(vertical_load(np.exp(u), slip, radius, width, soil, n_nodes)) - log_w

    lo, hi = np.log(1e-9 * radius_b), np.log(MAX_SINKAGE_RATIO * radius_b)
    bracketed = (f(lo) < 0) & (f(hi) > 0)
    with np.errstate(all="ignore"):
        u_prev = np.clip(np.log(_initial_sinkage(load, radius_b, width, soil)), lo, hi)
    f_prev = f(u_prev)
    u = np.minimum(u_prev + 0.05, hi)
    for _ in range(max_iter):
        fu = f(u)
        lo, hi = np.where(fu < 0, u, lo), np.where(fu > 0, u, hi)
        if not np.any(bracketed & (np.abs(fu) > tol) & (hi - lo > tol)):
            break
        with np.errstate(all="ignore"):
            step = u - fu * (u - u_prev) / (fu - f_prev)
        ok = np.isfinite(step) & (step > lo) & (step < hi)
        u_prev, f_prev = u, fu
        u = np.where(ok, step, 0.5 * (lo + hi))
    return np.where(bracketed, np.exp(u), np.nan)


def _solve_casadi(load: Any, args: tuple, n_nodes: int) -> Any:
    """Unrolled Newton on ``log Fz(exp u) - log W`` with exact derivatives."""
    slip, radius, width, soil = args
    values = (load, slip, radius, width, *vars(soil).values())
    p = ca.MX.sym("p", len(values))
    u = ca.MX.sym("u")
    sym_soil = WongReece(*(p[4 + i] for i in range(len(vars(soil)))))
    res = ca.log(vertical_load(ca.exp(u), p[1], p[2], p[3], sym_soil, n_nodes)) - ca.log(p[0])
    step = ca.Function("wong_reece_sinkage_residual", [u, p], [res, ca.jacobian(res, u)])
    pv = ca.vertcat(*values)
    u0 = ca.log(_initial_sinkage(load, radius, width, soil))
    root = bk.newton(lambda x: step(x, pv)[0], lambda x: step(x, pv)[1], u0, NEWTON_ITERATIONS)
    return ca.exp(root)
