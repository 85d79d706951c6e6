"""Soil mechanics for off-road vehicles (book Sec. 1.3 and 3.1–3.2), SI units.

Every function is written with :mod:`workbench.models.backend`, so it takes
floats, NumPy arrays (broadcast together) or CasADi symbols. Stresses in Pa,
loads in N, lengths in m, angles in rad.
"""

from __future__ import annotations

import math
from typing import Any

from workbench.models import backend as bk


# ----------------------------------------------------------- elastic medium
def point_load_stress(load: Any, radial: Any, depth: Any, nu: float = 3.0) -> tuple[Any, Any]:
    """Stresses under a point load on a semi-infinite medium (Eq. 1.1, 1.2, 1.6).

    ``sigma_z = nu W / (2 pi R^2) cos^nu(theta)`` and
    ``sigma_R = nu W / (2 pi R^2) cos^(nu - 2)(theta)`` with ``R = sqrt(z^2 + r^2)``
    and ``cos(theta) = z / R``. ``nu = 3`` is Boussinesq (Eq. 1.1–1.2); Fröhlich's
    concentration factor ``nu`` = 4 (hard, dry soil), 5 (farm soil), 6 (wet soil)
    gives Eq. 1.6.

    Parameters
    ----------
    load
        Point load ``W`` (N).
    radial
        Horizontal distance ``r`` from the load line (m).
    depth
        Depth ``z`` (m, > 0).
    nu
        Concentration factor (–).

    Returns
    -------
    sigma_z, sigma_R
        Vertical stress and radial (along ``R``) stress, Pa.

    Notes
    -----
    The book prints the last form of Eq. 1.6's radial stress as
    ``nu W / (2 pi R^2) cos^nu(theta)``; the right one is
    ``nu W / (2 pi z^2) cos^nu(theta)`` (equal to the first form, since
    ``R = z / cos(theta)``), see docs/terramechanics.md.
    """
    r2 = depth**2 + radial**2
    cos_t = depth / bk.sqrt(r2)
    scale = nu * load / (2.0 * math.pi * r2)
    return scale * cos_t**nu, scale * cos_t ** (nu - 2.0)


def circular_load_stress(pressure: Any, load_radius: Any, depth: Any, nu: float = 3.0) -> Any:
    """Vertical stress on the axis of a uniform circular load (Eq. 1.3–1.4, 1.6).

    Integrating the point-load stress ``nu dW / (2 pi z^2) cos^(nu+2)`` with
    ``dW = p0 r dr dtheta`` over the disc of radius ``r0`` (Eq. 1.4 for
    ``nu = 3``) gives ``sigma_z = p0 (1 - (1 + (r0/z)^2)^(-nu/2))``.

    Parameters
    ----------
    pressure
        Uniform contact pressure ``p0`` (Pa).
    load_radius
        Disc radius ``r0`` (m).
    depth
        Depth ``z`` below the centre (m, > 0).
    nu
        Concentration factor: 3 Boussinesq, 4–6 Fröhlich.
    """
    return pressure * (1.0 - (1.0 + (load_radius / depth) ** 2) ** (-0.5 * nu))


# ------------------------------------------------------------ plastic limit
def shear_strength(normal_stress: Any, cohesion: Any, friction_angle: Any) -> Any:
    """Mohr–Coulomb shear strength ``tau = c + sigma tan(phi)`` (Eq. 1.7, 3.53), Pa."""
    return cohesion + normal_stress * bk.tan(friction_angle)


def maximum_thrust(area: Any, load: Any, cohesion: Any, friction_angle: Any) -> Any:
    """Maximum thrust of a uniform contact ``F = c A + W tan(phi)`` (Eq. 1.8), N.

    ``area`` is the contact area ``A`` (m²) and ``load`` the normal load ``W`` (N)
    it carries (pressure ``W / A`` assumed uniform).
    """
    return cohesion * area + load * bk.tan(friction_angle)


# --------------------------------------------------------- pressure–sinkage
def bekker_pressure(sinkage: Any, width: Any, k_c: Any, k_phi: Any, n: Any) -> Any:
    """Bekker pressure–sinkage ``p = (k_c / b + k_phi) z^n`` (Eq. 3.24, 3.58), Pa.

    ``width`` is the smaller dimension ``b`` of the contact (m), ``k_c`` in
    N/m^(n+1), ``k_phi`` in N/m^(n+2).
    """
    return (k_c / width + k_phi) * sinkage**n


def bekker_reece_pressure(sinkage: Any, width: Any, cohesion: Any, unit_weight: Any,
                          k_c_prime: Any, k_phi_prime: Any, n: Any) -> Any:
    """Bekker–Reece pressure–sinkage ``(c k'_c + b gamma_s k'_phi)(z / b)^n`` (Eq. 3.59), Pa.

    ``k'_c`` and ``k'_phi`` are dimensionless, ``unit_weight`` ``gamma_s`` in N/m³.
    """
    return (cohesion * k_c_prime + width * unit_weight * k_phi_prime) * (sinkage / width) ** n


def bekker_sinkage(load: Any, width: Any, diameter: Any, modulus: Any, n: Any) -> Any:
    """Static sinkage of a rigid wheel by Bekker's closed form (Sec. 3.1.2), m.

    ``z0 = (3 W / ((3 - n) b k sqrt(D)))^(2 / (2n + 1))`` with
    ``k = k_c / b + k_phi``: the small-sinkage approximation of a wheel of
    diameter ``D`` and width ``b`` carrying ``W`` on a Bekker soil. The
    rolling resistance of Eq. 3.23 is the compaction work of Eq. 3.25 at this
    sinkage (:func:`compaction_resistance`).
    """
    return (3.0 * load / ((3.0 - n) * width * modulus * bk.sqrt(diameter))) ** (2.0 / (2.0 * n + 1.0))


def compaction_resistance(sinkage: Any, width: Any, modulus: Any, n: Any) -> Any:
    """Compaction resistance ``R = b ∫0^z k z^n dz = b k z^(n+1) / (n + 1)`` (Eq. 3.25), N."""
    return width * modulus * sinkage ** (n + 1.0) / (n + 1.0)


def bekker_rolling_resistance(load: Any, width: Any, diameter: Any, k_c: Any, k_phi: Any,
                              n: Any) -> Any:
    """Bekker's rolling resistance of a rigid wheel (Eq. 3.23, corrected), N.

    ``R = (3W)^((2n+2)/(2n+1)) / ((3-n)^((2n+2)/(2n+1)) (n+1) (k_c + b k_phi)^(1/(2n+1))
    D^((n+1)/(2n+1)))``. The book prints ``3 W^((2n+2)/(2n+1))``; the power
    covers ``3W``, as Eq. 3.25 at the sinkage of :func:`bekker_sinkage` shows.
    """
    e = (2.0 * n + 2.0) / (2.0 * n + 1.0)
    return (3.0 * load) ** e / ((3.0 - n) ** e * (n + 1.0) * (k_c + width * k_phi) ** (1.0 / (2.0 * n + 1.0))
                                * diameter ** ((n + 1.0) / (2.0 * n + 1.0)))


# ---------------------------------------------------------- shear–displacement
def janosi_hanamoto(shear_displacement: Any, normal_stress: Any, cohesion: Any,
                    friction_angle: Any, shear_modulus: Any) -> Any:
    """Janosi–Hanamoto shear stress ``tau = (c + sigma tan(phi))(1 - exp(-j/K))`` (Eq. 3.20, 3.52–3.53), Pa.

    ``shear_displacement`` ``j`` and ``shear_modulus`` ``K`` in m.
    """
    return shear_strength(normal_stress, cohesion, friction_angle) * (
        1.0 - bk.exp(-shear_displacement / shear_modulus))


def gross_traction(area: Any, load: Any, cohesion: Any, friction_angle: Any,
                   shear_displacement: Any, shear_modulus: Any, slope: Any = 0.0) -> Any:
    """Gross traction of a uniform contact ``H = (A c + W cos(theta) tan(phi))(1 - exp(-j/K))`` (Eq. 3.21), N.

    ``slope`` ``theta`` (rad) tilts the load; at full shear displacement
    (``j >> K``) on level ground it is the maximum thrust of Eq. 1.8.
    """
    return (cohesion * area + load * bk.cos(slope) * bk.tan(friction_angle)) * (
        1.0 - bk.exp(-shear_displacement / shear_modulus))
