"""ISO 2631-1 (1997) frequency weighting Wk (vertical, seated) as a state-space filter.

The weighting is the product of four factors in ``p = j 2π f`` (ISO 2631-1,
Annex A), with ``ω_i = 2π f_i``:

band limiting, high pass (Butterworth, ``Q1 = 1/√2``)
    ``Hh(p) = 1 / (1 + ω1/(Q1 p) + ω1²/p²)``, ``f1 = 0.4 Hz``
band limiting, low pass (Butterworth, ``Q1 = 1/√2``)
    ``Hl(p) = 1 / (1 + p/(Q1 ω2) + p²/ω2²)``, ``f2 = 100 Hz``
acceleration–velocity transition
    ``Ht(p) = (1 + p/ω3) / (1 + p/(Q4 ω4) + p²/ω4²)``, ``f3 = f4 = 12.5 Hz``, ``Q4 = 0.63``
upward step
    ``Hs(p) = (1 + p/(Q5 ω5) + p²/ω5²) / (1 + p/(Q6 ω6) + p²/ω6²) · (ω5/ω6)²``,
    ``f5 = 2.37 Hz``, ``Q5 = 0.91``, ``f6 = 3.35 Hz``, ``Q6 = 0.91``

``Wk = Hh · Hl · Ht · Hs``: about 0.48 from 0.5 to 2 Hz, about 1.04 around
5–8 Hz (the most sensitive band), rolling off above. The realisation has 8
states and no feedthrough (relative degree 3), so the weighted output of a
system without feedthrough has a finite variance under white excitation.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

F1, F2, Q1 = 0.4, 100.0, 1.0 / np.sqrt(2.0)
F3, F4, Q4 = 12.5, 12.5, 0.63
F5, Q5, F6, Q6 = 2.37, 0.91, 3.35, 0.91


def _sections() -> list[tuple[tuple[float, float, float], float, float]]:
    """Each factor as ``((b2, b1, b0), ω0, Q)`` of ``(b2 s² + b1 s + b0)/(s² + ω0 s/Q + ω0²)``."""
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * f for f in (F1, F2, F3, F4, F5, F6))
    return [
        ((1.0, 0.0, 0.0), w1, Q1),                                   # Hh
        ((0.0, 0.0, w2**2), w2, Q1),                                 # Hl
        ((0.0, w4**2 / w3, w4**2), w4, Q4),                          # Ht
        ((1.0, w5 / Q5, w5**2), w6, Q6),                             # Hs (gain (ω5/ω6)² folded in)
    ]


def _section_ss(num: tuple[float, float, float], w0: float, q: float) -> tuple[np.ndarray, ...]:
    """Scaled realisation of one second-order section.

    States ``z1 = ω0² u / D(s)`` and ``z2 = ω0 s u / D(s)`` (``D`` the
    denominator) keep all entries of order ``ω0``, whatever the section's
    frequency, which keeps the cascade well conditioned.
    """
    b2, b1, b0 = num
    a1, a0 = w0 / q, w0**2
    r1, r0 = b1 - b2 * a1, b0 - b2 * a0
    A = w0 * np.array([[0.0, 1.0], [-1.0, -1.0 / q]])
    B = np.array([[0.0], [w0]])
    C = np.array([[r0 / w0**2, r1 / w0]])
    D = np.array([[b2]])
    return A, B, C, D


def _series(first: tuple[np.ndarray, ...], second: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    A1, B1, C1, D1 = first
    A2, B2, C2, D2 = second
    A = np.block([[A1, np.zeros((A1.shape[0], A2.shape[0]))], [B2 @ C1, A2]])
    return A, np.vstack([B1, B2 @ D1]), np.hstack([D2 @ C1, C2]), D2 @ D1


@lru_cache(maxsize=1)
def _wk() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    sections = [_section_ss(*s) for s in _sections()]
    sys = sections[0]
    for s in sections[1:]:
        sys = _series(sys, s)
    for m in sys:
        m.setflags(write=False)
    return sys


def wk_state_space() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """State-space ``(A, B, C, D)`` of the ISO 2631-1 Wk weighting.

    Input: unweighted acceleration (m/s²); output: Wk-weighted acceleration
    (m/s²). 8 states (the four factors in series: Hh, Hl, Ht, Hs), ``D = 0``.
    The arrays are read-only and shared.
    """
    return _wk()


def wk_weighting(freq_hz: np.ndarray | float) -> np.ndarray:
    """Complex Wk weighting ``Hh Hl Ht Hs`` at ``p = j 2π f`` (the product formula).

    Parameters
    ----------
    freq_hz
        Frequency (Hz), scalar or array.

    Returns
    -------
    Complex array of the same shape; ``abs`` of it is the weighting factor
    of ISO 2631-1 (e.g. 0.482 at 1 Hz, 1.04 at 6.3 Hz).
    """
    f = np.asarray(freq_hz, dtype=float)
    h = np.ones(f.shape, dtype=complex)
    s = 2j * np.pi * f
    for (b2, b1, b0), w0, q in _sections():
        h = h * (b2 * s**2 + b1 * s + b0) / (s**2 + w0 / q * s + w0**2)
    return h
