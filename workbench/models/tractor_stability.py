"""Static longitudinal stability of a tractor with drawbar pull on a slope (book Eq. 3.7–3.19).

Frame: the origin is the rear wheels' contact point with the ground, ``x`` forward along the
ground, ``z`` normal to it. The slope ``α`` (rad) is positive when the tractor climbs. The
tractor of weight ``W`` has its centre of gravity ``x_G`` ahead of the rear axle and ``z_G``
above the ground (the book's ``r + y_a``: rear wheel radius plus the CoG height above the
rear axle centre); the wheelbase is ``L`` (the book's ``l``). The drawbar pull ``P`` acts at
a hitch ``h`` above the ground (the book's ``y' = r - y``, ``y`` being the hitch's depth below
the rear axle centre) and ``x_h`` behind the rear axle, pulling backwards along the ground and
``δ`` below it (``δ = 0``: parallel to the ground, the book's case). An optional mounted
implement (a hitch-carried load such as the trailer of Ch. 6 problem 3) of weight ``W_i`` has
its CoG ``x_i`` behind the rear axle and ``z_i`` above the ground. Rolling resistance is
neglected and only the rear wheels drive, as in the book.

Every function takes floats, NumPy arrays (broadcast together) or CasADi symbols, through
:mod:`workbench.models.backend`, so IPOPT gets exact derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from workbench.models import backend as B
from workbench.models import terrain


@dataclass(frozen=True)
class Tractor:
    """Rigid two-axle tractor for the longitudinal balance.

    Parameters
    ----------
    weight
        ``W = m g`` (N).
    x_g
        CoG distance ahead of the rear axle ``x_G`` (m), Eq. 3.3.
    z_g
        CoG height above the ground ``z_G = r + y_a`` (m).
    wheelbase
        ``L`` (m).
    """

    weight: Any
    x_g: Any
    z_g: Any
    wheelbase: Any


@dataclass(frozen=True)
class Hitch:
    """Where and how the drawbar pulls, and what the hitch carries.

    Parameters
    ----------
    height
        Hitch height above the ground ``h = y'`` (m).
    behind
        Hitch distance behind the rear axle ``x_h`` (m); matters only for ``angle != 0``.
    angle
        Line of pull below the ground direction ``δ`` (rad).
    implement_weight
        Weight ``W_i`` carried by the hitch (N).
    implement_behind, implement_height
        Its CoG ``x_i`` behind the rear axle and ``z_i`` above the ground (m).
    """

    height: Any
    behind: Any = 0.0
    angle: Any = 0.0
    implement_weight: Any = 0.0
    implement_behind: Any = 0.0
    implement_height: Any = 0.0


def _restoring_moment(t: Tractor, hitch: Hitch, slope: Any) -> Any:
    """Moment of the weights about the rear contact that holds the front down (N m)."""
    c, s = B.cos(slope), B.sin(slope)
    return (t.weight * (t.x_g * c - t.z_g * s)
            - hitch.implement_weight * (hitch.implement_behind * c + hitch.implement_height * s))


def _pull_arm(hitch: Hitch) -> Any:
    """Moment arm of a unit drawbar pull about the rear contact ``h cos δ + x_h sin δ`` (m)."""
    return hitch.height * B.cos(hitch.angle) + hitch.behind * B.sin(hitch.angle)


def axle_loads(t: Tractor, hitch: Hitch, pull: Any = 0.0, slope: Any = 0.0) -> tuple[Any, Any]:
    """Front and rear axle loads normal to the ground ``(W'_f, W'_r)`` (N).

    Moments about the rear contact point (the book's Eq. 3.7 with the rear-wheel torque
    ``M = F_R r``, Eq. 3.10, moved to the contact point, where the traction ``F_R`` has no
    arm)::

        W'_f L = W (x_G cos α - z_G sin α) - P (h cos δ + x_h sin δ)
                 - W_i (x_i cos α + z_i sin α)

    and the normal force balance ``W'_f + W'_r = (W + W_i) cos α + P sin δ`` (at
    ``W'_f = 0``, no implement and ``δ = 0`` this is Eq. 3.8). Ch. 6 problem 3 uses this
    balance with ``P = 0`` and the trailer as the implement.

    Parameters
    ----------
    t
        The tractor.
    hitch
        Hitch geometry and implement.
    pull
        Drawbar pull ``P`` (N), backwards.
    slope
        ``α`` (rad), positive uphill.

    Returns
    -------
    (front, rear)
        ``W'_f``, ``W'_r`` (N); a negative front load means the tractor has reared up.
    """
    front = (_restoring_moment(t, hitch, slope) - pull * _pull_arm(hitch)) / t.wheelbase
    normal = (t.weight + hitch.implement_weight) * B.cos(slope) + pull * B.sin(hitch.angle)
    return front, normal - front


def limit_drawbar_pull(t: Tractor, hitch: Hitch, slope: Any = 0.0) -> Any:
    """Drawbar pull at which the front axle load reaches zero (N), Eq. 3.7 with ``W'_f = 0``.

    ``P_lim = [W (x_G cos α - z_G sin α) - W_i (x_i cos α + z_i sin α)] / (h cos δ + x_h sin δ)``;
    on level ground without implement ``P_lim = W x_G / h`` (Ch. 6 problem 4: ``H y' = W x'``).

    Parameters
    ----------
    t, hitch
        Tractor and hitch.
    slope
        ``α`` (rad).

    Returns
    -------
    ``P_lim`` (N); negative if the tractor rears up without any pull.
    """
    return _restoring_moment(t, hitch, slope) / _pull_arm(hitch)


def limit_hitch_height(t: Tractor, pull: Any, slope: Any = 0.0) -> Any:
    """Hitch height at which a pull ``P`` parallel to the ground lifts the front (m).

    ``h_lim = W (x_G cos α - z_G sin α) / P`` (Eq. 3.7 with ``W'_f = 0``, no implement);
    Ch. 6 problem 4 is the level case ``y' = W x' / H`` with ``H = A c + W tan φ``.

    Parameters
    ----------
    t
        The tractor.
    pull
        Drawbar pull ``P`` (N), > 0.
    slope
        ``α`` (rad).

    Returns
    -------
    ``h_lim`` (m).
    """
    return _restoring_moment(t, Hitch(height=1.0), slope) / pull


def limit_slope(t: Tractor, hitch: Hitch, pull: Any = 0.0) -> Any:
    """Uphill slope at which the front axle load reaches zero (rad).

    ``W'_f = 0`` reads ``A cos α - C sin α = P a_P`` with ``A = W x_G - W_i x_i``,
    ``C = W z_G + W_i z_i`` (``>= 0``) and ``a_P = h cos δ + x_h sin δ``. With
    ``R = sqrt(A² + C²)`` and ``cos φ = A/R`` (``φ`` in ``[0, π]`` since ``C >= 0``) it is
    ``cos(α + φ) = P a_P / R``, so ``α = arccos(P a_P / R) - arccos(A / R)``. Without pull or
    implement this is the static overturn slope ``tan α_s = x_G / z_G`` of Eq. 3.19.

    Parameters
    ----------
    t, hitch
        Tractor and hitch.
    pull
        Drawbar pull ``P`` (N).

    Returns
    -------
    ``α_lim`` (rad); NaN (NumPy) when no slope in ``[-π, π]`` balances (``P a_P > R``).
    """
    a = t.weight * t.x_g - hitch.implement_weight * hitch.implement_behind
    c = t.weight * t.z_g + hitch.implement_weight * hitch.implement_height
    r = B.sqrt(a ** 2 + c ** 2)
    return B.arccos(pull * _pull_arm(hitch) / r) - B.arccos(a / r)


def static_overturn_slope(t: Tractor) -> Any:
    """Slope ``α_s`` with ``tan α_s = x_G / (r + y_a) = x_G / z_G`` (Eq. 3.19), rad."""
    return B.arccos(t.z_g / B.sqrt(t.x_g ** 2 + t.z_g ** 2))


def traction_force(t: Tractor, hitch: Hitch, pull: Any = 0.0, slope: Any = 0.0) -> Any:
    """Rear-wheel traction the tractor needs ``F_R = (W + W_i) sin α + P cos δ`` (Eq. 3.9), N."""
    return (t.weight + hitch.implement_weight) * B.sin(slope) + pull * B.cos(hitch.angle)


def required_traction_coefficient(t: Tractor, hitch: Hitch, pull: Any = 0.0, slope: Any = 0.0) -> Any:
    """Required traction coefficient ``ψ' = F_R / W'_r`` (Eq. 3.11 with Eq. 3.9), dimensionless.

    The traction the rear wheels must transmit per unit of their normal load. Negative
    downhill without pull (the wheels must brake). Ch. 6 problem 3 (b) and (c).

    Parameters
    ----------
    t, hitch
        Tractor and hitch.
    pull
        Drawbar pull ``P`` (N).
    slope
        ``α`` (rad).

    Returns
    -------
    ``ψ'_req``.
    """
    _, rear = axle_loads(t, hitch, pull, slope)
    return traction_force(t, hitch, pull, slope) / rear


def limit_traction_coefficient(t: Tractor, hitch: Hitch, slope: Any = 0.0) -> Any:
    """Traction coefficient at which the tractor rears up, the ``ψ'`` of Eq. 3.16–3.18.

    The required coefficient at the limit pull ``P_lim`` (front load zero). For a pull
    parallel to the ground and no implement it is Eq. 3.17,
    ``ψ'_lim = tan α + (x_G - z_G tan α) / h``, equivalently Eq. 3.18 with Eq. 3.19,
    ``ψ'_lim = tan α + (tan α_s - tan α) / (h / z_G)``. The book's rule: a required
    ``ψ'`` below this does not overturn the tractor, one at or above it does.

    Parameters
    ----------
    t, hitch
        Tractor and hitch.
    slope
        ``α`` (rad).

    Returns
    -------
    ``ψ'_lim``.
    """
    return required_traction_coefficient(t, hitch, limit_drawbar_pull(t, hitch, slope), slope)


def available_traction_coefficient(rear_load: Any, contact_area: Any, cohesion: Any,
                                   friction_angle: Any) -> Any:
    """Traction coefficient the soil can give the rear wheels ``(A c + W'_r tan φ) / W'_r``.

    Mohr–Coulomb maximum thrust (Eq. 1.8, :func:`workbench.models.terrain.maximum_thrust`)
    per unit rear load; the ``H = A c + W tan φ`` of Ch. 6 problem 4.

    Parameters
    ----------
    rear_load
        ``W'_r`` (N), > 0.
    contact_area
        Total rear contact area ``A`` (m²).
    cohesion
        ``c`` (Pa).
    friction_angle
        ``φ`` (rad).

    Returns
    -------
    ``ψ'_avail``.
    """
    return terrain.maximum_thrust(contact_area, rear_load, cohesion, friction_angle) / rear_load
