"""Road roughness and obstacles: ISO 8608 classes, book Table 2.1, profile synthesis.

Book Sec. 2.2 (Eq. 2.6–2.8 obstacles; Eq. 2.59–2.67 random profiles) and
ISO 8608. Spatial frequency ``n`` is in cycle/m, temporal frequency ``f`` in
Hz; at speed ``V``, ``f = n V`` and a spatial PSD ``G(n)`` (m³/cycle) becomes
the temporal PSD ``G(f/V) / V`` (m²/Hz). All PSDs here are one-sided.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from workbench.models import backend as bk

#: ISO 8608 reference spatial frequency n0 (cycle/m).
N0 = 0.1
#: ISO 8608 class geometric-mean displacement PSD G_d(n0) (m³/cycle), waviness w = 2.
ISO8608_GD0 = {c: g * 1e-6 for c, g in zip("ABCDEFGH", (16, 64, 256, 1024, 4096, 16384,
                                                         65536, 262144))}
#: Book Table 2.1: ``S(Ω) = C_sp Ω^-N_b`` (Ω in cycle/m, S in m³/cycle) as (N_b, C_sp).
TABLE_2_1 = {
    "smooth runway": (3.8, 4.3e-11),
    "rough runway": (2.1, 8.1e-6),
    "smooth highway": (2.1, 4.8e-7),
    "highway with gravel": (2.1, 4.4e-6),
}


def _gd0(road_class: str) -> float:
    try:
        return ISO8608_GD0[road_class.upper()]
    except KeyError:
        raise ValueError(f"ISO 8608 road class {road_class!r} is not one of A-H") from None


def iso8608_displacement_psd(road_class: str, n: Any) -> Any:
    """ISO 8608 displacement PSD ``G_d(n) = G_d(n0) (n/n0)^-2`` (m³/cycle).

    Parameters
    ----------
    road_class
        ``"A"`` (very good) … ``"H"`` (very poor).
    n
        Spatial frequency (cycle/m), > 0.
    """
    return _gd0(road_class) * (n / N0) ** -2


def iso8608_velocity_psd(road_class: str, speed: Any) -> Any:
    """One-sided PSD of the road *velocity* seen at ``speed`` (m²/s² per Hz).

    With waviness ``w = 2`` the displacement PSD in time is
    ``G_d(n0) n0² V / f²``, so the vertical road velocity is white noise of
    level ``4π² G_d(n0) n0² V``, independent of frequency. ``speed`` may be a
    float, a NumPy array or a CasADi expression.
    """
    return 4 * np.pi**2 * _gd0(road_class) * N0**2 * speed


def table_2_1_psd(surface: str, omega: Any) -> Any:
    """Book Eq. 2.59: ``S(Ω) = C_sp Ω^-N_b`` (m³/cycle) for a Table 2.1 surface.

    ``omega`` is the spatial frequency Ω in cycle/m.
    """
    nb, csp = TABLE_2_1[surface]
    return csp * omega ** -nb


def table_2_1_temporal_psd(surface: str, f: Any, speed: Any) -> Any:
    """Book Eq. 2.60: ``S(f) = C_sp V^(N_b - 1) f^-N_b`` (m²/Hz) at ``speed`` V (m/s)."""
    nb, csp = TABLE_2_1[surface]
    return csp * speed ** (nb - 1) * f ** -nb


def synthesize(psd: Callable[[np.ndarray], np.ndarray], n_samples: int, spacing: float,
               rng: np.random.Generator, band: tuple[float, float]) -> np.ndarray:
    """Random profile with a given one-sided PSD by the inverse DFT (Eq. 2.61–2.67).

    The DFT amplitudes are ``|X(k)| = N sqrt(S(f_k) Δf / 2)`` (Eq. 2.67) at
    ``f_k = k Δf``, ``Δf = 1 / (N spacing)``, for ``f_k`` inside ``band`` (zero
    outside, and at ``k = 0`` and the Nyquist bin); the phases are independent
    and uniform on ``[0, 2π)``; ``X(N - k) = conj X(k)`` makes the IDFT
    (Eq. 2.62) real. The result is one period of a periodic signal whose mean
    square is exactly ``Σ S(f_k) Δf`` over the band, the Riemann sum of
    ``∫ S df``.

    Parameters
    ----------
    psd
        One-sided PSD as a function of frequency (per unit of ``1/spacing``):
        m²/Hz for a time series, m³/cycle for a distance series.
    n_samples
        Number of samples ``N``.
    spacing
        Sample spacing: ``Δt`` (s) or ``Δx`` (m).
    rng
        Seeded generator for the phases.
    band
        ``(f_low, f_high)`` frequencies kept.

    Returns
    -------
    Profile samples ``x(n)``, shape ``(N,)`` (m).
    """
    df = 1.0 / (n_samples * spacing)
    k = np.arange(n_samples // 2 + 1)
    f = k * df
    inside = (f >= band[0]) & (f <= band[1]) & (k > 0) & (2 * k < n_samples)
    amplitude = np.zeros(k.shape)
    amplitude[inside] = n_samples * np.sqrt(psd(f[inside]) * df / 2.0)
    phase = rng.uniform(0.0, 2 * np.pi, k.shape)
    # irfft fills the negative frequencies with the conjugates: X(N-k) = conj X(k)
    return np.fft.irfft(amplitude * np.exp(1j * phase), n=n_samples)


def iso8608_profile(road_class: str, length: float, dx: float, rng: np.random.Generator,
                    band: tuple[float, float] = (0.01, 10.0)) -> tuple[np.ndarray, np.ndarray]:
    """ISO 8608 random profile over distance by :func:`synthesize`.

    Parameters
    ----------
    road_class
        ISO 8608 class ``"A"`` … ``"H"``.
    length, dx
        Profile length and sample spacing (m).
    rng
        Seeded generator.
    band
        Spatial frequencies kept (cycle/m). At speed ``V`` the temporal band
        is ``V * band`` (Hz).

    Returns
    -------
    (x, z)
        Distance (m) and elevation (m), shape ``(round(length/dx),)``.
    """
    n = int(round(length / dx))
    z = synthesize(lambda nu: iso8608_displacement_psd(road_class, nu), n, dx, rng, band)
    return np.arange(n) * dx, z


# -------------------------------------------------------------------- obstacles
def _on(x: Any, start: float, end: float, value: Any) -> Any:
    """``value`` on ``start <= x <= end``, zero elsewhere."""
    return bk.where(x >= start, bk.where(x <= end, value, 0.0), 0.0)


def bump(x: Any, height: float, length: float) -> Any:
    """Cosine bump ``0.5 h (1 - cos 2πx/l)`` on ``0 <= x <= l``, zero elsewhere (m)."""
    return _on(x, 0.0, length, 0.5 * height * (1 - bk.cos(2 * np.pi * x / length)))


def sinusoid(x: Any, amplitude: float, length: float) -> Any:
    """One wave of Eq. 2.6: ``a sin(2πx/l)`` on ``0 <= x <= l``, zero elsewhere (m).

    The book prints the range as ``0 < x < 2π``; that is the range of the
    argument ``2πx/l``.
    """
    return _on(x, 0.0, length, amplitude * bk.sin(2 * np.pi * x / length))


def triangle(x: Any, height: float, length: float) -> Any:
    """Triangular obstacle, Eq. 2.7 corrected: height ``h`` at ``x = l/2``, base ``l``.

    ``y = a x`` for ``0 <= x <= l/2`` and ``y = a (l - x)`` for
    ``l/2 <= x <= l`` with slope ``a = 2h/l``; zero elsewhere. The book's
    second branch ``-a x`` would jump from ``+h`` to ``-h`` at the apex.
    """
    a = 2.0 * height / length
    return _on(x, 0.0, length, bk.minimum(a * x, a * (length - x)))


def trapezoid(x: Any, a: float, b: float, c: float, d: float, height: float = 1.0) -> Any:
    """Trapezoidal obstacle, Eq. 2.8, scaled by ``height``.

    Zero for ``x <= a``, rising linearly on ``[a, b]``, ``height`` on
    ``[b, c]``, falling linearly on ``[c, d]``, zero for ``x >= d``
    (``a < b <= c < d``).
    """
    rise = (x - a) / (b - a)
    fall = (d - x) / (d - c)
    return height * bk.maximum(bk.minimum(bk.minimum(rise, fall), 1.0), 0.0)
