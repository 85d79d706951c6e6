"""The book's quarter car and its damper-velocity response derived by hand (shared by the energy tests)."""

from __future__ import annotations

import numpy as np

#: The book's own quarter car (Sec. 5.4 listing: ms, mu, cs, ks, kus), in SI as ms, mu, ks, cs, kt.
BOOK_CAR = dict(ms=400.0, mu=50.0, ks=15000.0, cs=1000.0, kt=200000.0)


def characteristic_polynomial(ms, mu, ks, cs, kt, s):
    """Characteristic polynomial of the quarter car (road velocity → any output)."""
    return (ms * mu * s**4 + (ms + mu) * cs * s**3 + ((ms + mu) * ks + kt * ms) * s**2
            + kt * cs * s + kt * ks)


def damper_velocity_gain2(ms, mu, ks, cs, kt, omega):
    """|H(jω)|² from road velocity to ẏ2 - ẏ1: H(s) = -kt ms s² / Δ(s) (derived by hand from Eq. 3.85)."""
    s = 1j * omega
    return np.abs(-kt * ms * s**2 / characteristic_polynomial(ms, mu, ks, cs, kt, s)) ** 2
