"""Flexible tyre on soft soil (Chan's deflected-tyre model as given in book Sec. 3.2, Eq. 3.65–3.84).

The tyre is a circle of radius ``R`` flattened by ``δ`` over the contact:
between the rear and front flat angles ``θ_b < 0 < θ_f`` the tread is a chord
at depth ``R - δ`` (``R_eff = (R - δ)/cos θ``); outside it the radial
deflection ratio ``z = 1 - R_eff/R`` decays exponentially (Eq. 3.67–3.71).
Angles are measured from the downward vertical, positive forward (towards the
entry angle ``θ_e``); ``θ_r`` is the rear (exit) angle, the contact runs over
``[-θ_r, θ_e]``. SI units; NumPy arrays (batch dimensions leading, quadrature
nodes last) or CasADi scalars through ``workbench.models.backend``.

Reconstructions of garbled printed forms (see ``docs/traction.md``): Eq. 3.65
and 3.71 are printed with ``R = 1`` (``1 - δ`` for ``1 - δ/R``) and the
exponential branches of Eq. 3.71 decay the *radius* instead of the deflection;
the book's ``ς`` is the ``ζ`` of Eq. 3.69; the rear branch of Eq. 3.76 is the
Wong–Reece form ``θ* = θ_e - (θ + θ_r)/(θ_N + θ_r) (θ_e - θ_N)``; the shear
displacement in Eq. 3.79 is Eq. 3.75 (integral from ``θ`` to ``θ_e``).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from workbench.models import backend as B
from workbench.models import terrain

NEWTON_STEPS = 12
QUADRATURE_NODES = 24


def beta(radius: Any, stiffness: Any, tension: Any) -> Any:
    """Carcass decay parameter ``β = R √(k/T)`` (Eq. 3.70): ``k`` radial stiffness per unit
    circumferential length and width (N/m³·m, i.e. N/m² per m of deflection), ``T`` tension (N/m)."""
    return radius * B.sqrt(stiffness / tension)


def zeta(radius: Any, damping: Any, omega: Any, stiffness: Any, tension: Any) -> Any:
    """Speed parameter ``ζ = R c ω / (2 √(k T))`` (Eq. 3.69); zero at rest (symmetric contact)."""
    return radius * damping * omega / (2.0 * B.sqrt(stiffness * tension))


def _rates(beta_: Any, zeta_: Any) -> tuple[Any, Any]:
    """Front and rear decay rates ``β(√(1+ζ²) ± ζ)`` of Eq. 3.67 and 3.68."""
    root = B.sqrt(1.0 + zeta_ ** 2)
    return beta_ * (root + zeta_), beta_ * (root - zeta_)


def flat_angle(deflection: Any, radius: Any, rate: Any) -> Any:
    """Angle ``|θ|`` where the flat contact ends (Eq. 3.67 front / 3.68 rear), rad.

    Root of ``z'(θ) = -rate · z(θ)`` with ``z(θ) = 1 - (1 - δ/R)/cos θ``
    (Eq. 3.65–3.66), multiplied through by ``cos² θ``:
    ``-(1 - δ/R) sin θ + rate (cos² θ - (1 - δ/R) cos θ) = 0``. The left side
    falls strictly on ``[0, arccos(1 - δ/R)]`` from ``rate δ/R`` to a negative
    value, so the root is unique; Newton from the small-angle root
    ``(√(1 + 2 rate² δ/R) - 1)/rate``.
    """
    c = 1.0 - deflection / radius

    def residual(t: Any) -> Any:
        return -c * B.sin(t) + rate * (B.cos(t) ** 2 - c * B.cos(t))

    def derivative(t: Any) -> Any:
        return -c * B.cos(t) + rate * B.sin(t) * (c - 2.0 * B.cos(t))

    start = (B.sqrt(1.0 + 2.0 * rate ** 2 * deflection / radius) - 1.0) / rate
    return B.newton(residual, derivative, start, NEWTON_STEPS)


def flat_angles(deflection: Any, radius: Any, beta_: Any, zeta_: Any = 0.0) -> tuple[Any, Any]:
    """``(θ_f, θ_b)``: front flat angle (> 0) and rear flat angle (< 0), Eq. 3.67–3.68."""
    front, rear = _rates(beta_, zeta_)
    return flat_angle(deflection, radius, front), -flat_angle(deflection, radius, rear)


def effective_radius(theta: Any, radius: Any, deflection: Any, beta_: Any, zeta_: Any = 0.0) -> Any:
    """Deflected tyre radius ``R_eff(θ)`` (Eq. 3.71, reconstructed), m.

    ``(R - δ)/cos θ`` on ``[θ_b, θ_f]``; ``R (1 - z_f e^{-k_f (θ - θ_f)})``
    ahead of ``θ_f`` and ``R (1 - z_b e^{k_b (θ - θ_b)})`` behind ``θ_b``,
    with ``z_{f,b} = z(θ_{f,b})`` (Eq. 3.65) and ``k_{f,b}`` the rates of
    Eq. 3.67–3.68: continuous with a continuous slope at both ends.
    """
    kf, kb = _rates(beta_, zeta_)
    tf, tb = flat_angles(deflection, radius, beta_, zeta_)
    flat = radius - deflection
    zf, zb = 1.0 - flat / (radius * B.cos(tf)), 1.0 - flat / (radius * B.cos(tb))
    ahead = radius * (1.0 - zf * B.exp(-kf * (theta - tf)))
    behind = radius * (1.0 - zb * B.exp(kb * (theta - tb)))
    return B.where(theta > tf, ahead, B.where(theta < tb, behind, flat / B.cos(theta)))


def contact_length(radius: Any, deflection: Any, beta_: Any, zeta_: Any = 0.0) -> Any:
    """Flat contact length ``l_p = (R - δ)(tan|θ_b| + tan θ_f)`` (Eq. 3.72), m."""
    tf, tb = flat_angles(deflection, radius, beta_, zeta_)
    return (radius - deflection) * (B.tan(-tb) + B.tan(tf))


def pressure_limit(width: Any, radius: Any, beta_: Any, inflation_pressure: Any, pressure_rate: Any,
                   point_stiffness: Any) -> Any:
    """Limit of the tyre's normal stress ``q_limit = b β/(2R²) (α p_i + c)`` (Eq. 3.77), Pa.

    ``point_stiffness`` ``c`` (N/m) is the carcass stiffness under a point load
    at zero inflation and ``pressure_rate`` ``α`` (m) its rate of change with
    the inflation pressure ``p_i`` (Pa).
    """
    return width * beta_ / (2.0 * radius ** 2) * (pressure_rate * inflation_pressure + point_stiffness)


def _inner(theta: Any, upper: Any, values: Any) -> tuple[Any, Any]:
    """Inner nodes on ``[θ_i, upper]`` for every outer node ``θ_i`` (nested quadrature).

    NumPy: ``(..., n, m)``; CasADi: an ``n x m`` matrix (symbolic if any of
    ``theta``, ``upper``, ``values`` is). Returns ``(nodes, span)``, ``span =
    upper - θ_i`` per outer node. The backend has no nested-quadrature
    primitive; this and :func:`_inner_sum` are the only local dispatch.
    """
    u, _ = B.gauss_legendre(QUADRATURE_NODES, 0.0, 1.0)
    if B.is_symbolic(theta, upper, values):
        span = upper - theta
        return ca.repmat(theta, 1, len(u)) + ca.mtimes(span, ca.DM(u).T), span
    span = np.asarray(upper)[..., None] - theta
    return theta[..., None] + span[..., None] * u, span


def _inner_sum(f: Any, span: Any) -> Any:
    _, w = B.gauss_legendre(QUADRATURE_NODES, 0.0, 1.0)
    if B.is_symbolic(f, span):
        return span * ca.mtimes(f, ca.DM(w))
    return span * np.sum(f * w, axis=-1)


def shear_displacement(theta: Any, entry_angle: Any, slip: Any, radius: Any, deflection: Any, beta_: Any,
                       zeta_: Any = 0.0) -> Any:
    """Longitudinal shear displacement ``j_x(θ) = ∫_θ^{θ_e} R_eff [1 - (1 - s) cos θ'] dθ'`` (Eq. 3.75), m.

    ``theta`` is a set of nodes (NumPy: ``(..., n)``; CasADi: a column), ``slip``
    and ``entry_angle`` are point quantities; the tyre geometry is fixed (floats).
    """
    nodes, span = _inner(theta, entry_angle, slip)
    if not B.is_symbolic(nodes):
        slip = np.asarray(slip, dtype=float)[..., None, None]
    f = effective_radius(nodes, radius, deflection, beta_, zeta_) * (1.0 - (1.0 - slip) * B.cos(nodes))
    return _inner_sum(f, span)


def tyre_forces(slip: Any, slip_angle: Any, entry_angle: Any, exit_angle: Any, max_stress_angle: Any,
                radius: Any, deflection: Any, width: Any, n: Any, cohesion: Any, k1: Any, k2: Any,
                unit_weight: Any, friction_angle: Any, shear_modulus_x: Any, shear_modulus_y: Any,
                stress_limit: Any, beta_: Any, zeta_: Any = 0.0) -> dict[str, Any]:
    """Vertical load, drawbar pull and lateral force of a flexible tyre (Eq. 3.76–3.84).

    Parameters
    ----------
    slip : longitudinal slip ``s_l`` (fraction); slip_angle : ``α`` (rad)
    entry_angle, exit_angle, max_stress_angle : ``θ_e``, ``θ_r`` (> 0, behind
        the vertical), ``θ_N`` (rad)
    radius, deflection, width : ``R``, ``δ``, ``b`` (m)
    n, cohesion, k1, k2, unit_weight, friction_angle : Reece pressure–sinkage
        (Eq. 3.59–3.60: ``n``, ``c`` in Pa, ``k1``, ``k2`` dimensionless,
        ``γ_s`` in N/m³) and Mohr–Coulomb ``φ`` (rad)
    shear_modulus_x, shear_modulus_y : Janosi–Hanamoto ``K_x``, ``K_y`` (m)
    stress_limit : ``q_limit`` (Pa), Eq. 3.77 (:func:`pressure_limit`)
    beta_, zeta_ : Eq. 3.69–3.70

    Returns
    -------
    dict with ``vertical_load`` (Eq. 3.80), ``drawbar_pull`` (Eq. 3.81),
    ``lateral_force`` (Eq. 3.84) in N and ``contact_length`` (Eq. 3.72) in m.
    """
    x, w = B.gauss_legendre(QUADRATURE_NODES)
    lo, hi = -exit_angle, entry_angle
    # nodes on [-θ_r, θ_e] for each point: NumPy (..., n), CasADi column
    like = (slip, slip_angle, entry_angle, exit_angle, max_stress_angle)
    theta = B.lift(0.5 * (hi + lo)) + B.lift(0.5 * (hi - lo)) * B.node_column(x, *like)
    theta = theta + 0.0 * B.lift(slip + slip_angle)  # the nodes take the points' batch shape / symbol type
    half = 0.5 * (hi - lo)
    r = effective_radius(theta, radius, deflection, beta_, zeta_)
    r_entry = B.lift(effective_radius(entry_angle, radius, deflection, beta_, zeta_))
    coeff = (cohesion * k1 + unit_weight * width * k2) * (r_entry / width) ** n
    te, tn, tr = B.lift(entry_angle), B.lift(max_stress_angle), B.lift(exit_angle)
    equivalent = B.where(theta >= tn, theta, te - (theta + tr) / (tn + tr) * (te - tn))  # Eq. 3.76
    sigma = coeff * B.maximum(B.cos(equivalent) - B.cos(te), 0.0) ** n
    sigma = B.minimum(sigma, stress_limit)  # Eq. 3.78
    jx = shear_displacement(theta, entry_angle, slip, radius, deflection, beta_, zeta_)
    tau = terrain.janosi_hanamoto(jx, sigma, cohesion, friction_angle, shear_modulus_x)  # Eq. 3.79
    jy = r * (1.0 - B.lift(slip)) * (te - theta) * B.tan(B.lift(slip_angle))  # Eq. 3.82
    tau_y = terrain.janosi_hanamoto(jy, sigma, cohesion, friction_angle, shear_modulus_y)  # Eq. 3.83

    def total(f: Any) -> Any:
        return width * half * B.integrate(f, w)

    return {
        "vertical_load": total(r * (sigma * B.cos(theta) + tau * B.sin(theta))),
        "drawbar_pull": total(r * (tau * B.cos(theta) - sigma * B.sin(theta))),
        "lateral_force": total(r * tau_y),
        "contact_length": contact_length(radius, deflection, beta_, zeta_),
    }
