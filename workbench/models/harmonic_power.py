"""Damper power on a harmonic road: the 1-DOF base-excited oscillator of book Eq. 4.5–4.16.

The model is ``m ÿ1 + c (ẏ1 - ẏ_b) + k (y1 - y_b) = 0`` on ``y_b = Y sin ωt``: relative amplitude,
energy per cycle, mean power, the road amplitude that uses a travel limit, and the dimensionless
power ``P_d(ζ, η)`` (Fig. 4.4–4.5). With ``u = y1 - y_b`` the equation is ``m ü + c u̇ + k u =
-m ÿ_b``; the book prints ``+m ÿ_b`` in Eq. 4.6 (its Eq. 4.7 has the right sign again). Floats,
NumPy arrays (broadcast) or CasADi expressions; SI units (kg, N·s/m, N/m, rad/s, m, J, W).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from workbench.models import backend as bk
from workbench.models.checks import check, positive


def natural_frequency(m: Any, k: Any) -> Any:
    """``ω_n = sqrt(k/m)`` (rad/s) of the 1-DOF model of Eq. 4.5."""
    positive(m=m, k=k)
    return bk.sqrt(k / m)


def damping_ratio(m: Any, c: Any, k: Any) -> Any:
    """``ζ = c / (2 sqrt(k m))`` of the 1-DOF model of Eq. 4.5."""
    positive(m=m, c=c, k=k)
    return c / (2 * bk.sqrt(k * m))


def _denominator(m: Any, c: Any, k: Any, omega: Any) -> Any:
    """``sqrt((k - m ω²)² + c² ω²)`` of Eq. 4.8 and 4.12–4.14."""
    return bk.sqrt((k - m * omega**2) ** 2 + (c * omega) ** 2)


def _harmonic_args(m: Any, c: Any, k: Any, omega: Any) -> None:
    positive(m=m, c=c, k=k, omega=omega)


def relative_amplitude(m: Any, c: Any, k: Any, omega: Any, amplitude: Any) -> Any:
    """Amplitude ``U`` of ``u = y1 - y_b = U sin(ωt - φ)`` (Eq. 4.8), m.

    ``U = m ω² Y / sqrt((k - m ω²)² + c² ω²)`` for the road ``y_b = Y sin ωt``
    (``amplitude`` Y in m, ``omega`` ω in rad/s; m in kg, c in N·s/m, k in N/m).
    Floats, NumPy arrays (broadcast) or CasADi expressions.
    """
    _harmonic_args(m, c, k, omega)
    check("amplitude", amplitude, strict=False, allowed=">= 0")
    return m * omega**2 * amplitude / _denominator(m, c, k, omega)


def energy_per_cycle(m: Any, c: Any, k: Any, omega: Any, amplitude: Any) -> Any:
    """Energy the damper dissipates per cycle ``E = π c ω U²`` (Eq. 4.10), J.

    Arguments as :func:`relative_amplitude`.
    """
    return np.pi * c * omega * relative_amplitude(m, c, k, omega, amplitude) ** 2


def harmonic_power(m: Any, c: Any, k: Any, omega: Any, amplitude: Any) -> Any:
    """Mean damper power ``P = E ω/(2π) = c m² ω⁶ Y² / (2((k - m ω²)² + c² ω²))`` (Eq. 4.11–4.12), W.

    Arguments as :func:`relative_amplitude`. Unbounded in ``ω`` at a fixed ``Y``
    (``P → c ω² Y²/2``: the wheel stands still and the damper sees the road velocity).
    """
    return 0.5 * c * omega**2 * relative_amplitude(m, c, k, omega, amplitude) ** 2


def max_road_amplitude(m: Any, c: Any, k: Any, omega: Any, travel_limit: Any) -> Any:
    """Road amplitude ``Y_max`` at which ``U`` reaches ``U_max`` (Eq. 4.13), m.

    ``Y_max = sqrt((k - m ω²)² + c² ω²) U_max / (m ω²)``; ``travel_limit`` is
    ``U_max`` (m), > 0. Floats, NumPy arrays or CasADi expressions.
    """
    _harmonic_args(m, c, k, omega)
    check("travel_limit", travel_limit)
    return _denominator(m, c, k, omega) * travel_limit / (m * omega**2)


def travel_limited_power(m: Any, c: Any, k: Any, omega: Any, travel_limit: Any) -> Any:
    """Mean power on the road of amplitude ``Y_max`` (Eq. 4.14), W.

    ``P = c m ω⁴ Y_max U_max / (2 sqrt((k - m ω²)² + c² ω²))`` with ``Y_max`` of
    :func:`max_road_amplitude`; it equals ``c ω² U_max² / 2`` and
    ``m ω³ Y_max U_max P_d(ζ, η)`` (Eq. 4.16).
    """
    y_max = max_road_amplitude(m, c, k, omega, travel_limit)
    return c * m * omega**4 * y_max * travel_limit / (2 * _denominator(m, c, k, omega))


def dimensionless_power(zeta: Any, eta: Any) -> Any:
    """``P_d = P/(m ω³ Y U_max) = ζ η / sqrt((1 - η²)² + (2ζη)²)`` (Eq. 4.15).

    Parameters
    ----------
    zeta
        Damping ratio ``c/(2 sqrt(k m))``, > 0.
    eta
        Frequency ratio ``ω/ω_n``, > 0.

    Notes
    -----
    ``P_d <= 1/2`` with equality exactly at ``η = 1`` for every ``ζ`` (the
    denominator is at least ``2ζη``): the maximum over ``η`` is at resonance and does
    not depend on the damping, which is the "inconsistency at η = 1" the book sees in
    Fig. 4.4. At any other ``η`` ``P_d`` rises with ``ζ`` towards ``1/2``.
    """
    check("zeta", zeta)
    check("eta", eta)
    return zeta * eta / bk.sqrt((1 - eta**2) ** 2 + (2 * zeta * eta) ** 2)


def optimal_damping_ratio(eta: Any) -> Any:
    """Damping ratio that maximises the power of Eq. 4.12 at a fixed road amplitude.

    ``ζ* = |1 - η²| / (2η)``: with ``c = 2ζ m ω_n``, Eq. 4.12 is
    ``P = m ω_n³ Y² ζ η⁶ / ((1 - η²)² + 4ζ²η²)``, whose ``ζ``-derivative vanishes
    where ``(1 - η²)² = 4ζ²η²``; there ``P = m ω_n³ Y² η⁵ / (4 |1 - η²|)`` and the
    travel is ``U = Y η² / (sqrt 2 |1 - η²|)``. At resonance ``ζ* → 0`` and the power is
    bounded only by the travel limit (Eq. 4.13–4.14). ``eta`` > 0, ≠ 1.
    """
    check("eta", eta)
    if not bk.is_symbolic(eta) and np.any(np.asarray(eta, dtype=float) == 1.0):
        raise ValueError("eta = 1 is not allowed (allowed: finite, > 0, != 1; at resonance "
                         "the optimum is ζ -> 0, limited by the travel)")
    return bk.sqrt((1 - eta**2) ** 2) / (2 * eta)
