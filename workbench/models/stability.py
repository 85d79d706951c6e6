"""Static axle and wheel loads of a rigid vehicle, level and tilted (book Sec. 3 intro, Eq. 3.3–3.6).

Frame and names (they differ from the book's; see ``docs/cog.md``): the origin is on the
ground under the centre of the rear axle, ``x`` forward, ``y`` to the left, ``z`` up. The
centre of gravity is ``x_G`` ahead of the rear axle (the book's ``x_G``, Eq. 3.3), ``y_G``
left of the centre line (the book's lateral ``z_G`` of Eq. 3.4 is ``T/2 + y_G``, measured
from the right-hand wheels) and ``z_G`` above the ground (the book's height ``y_G`` of
Eq. 3.5–3.6). Loads are the vertical forces a weighbridge reads, in N.

The vehicle is rigid (tyres and suspension do not deflect). Lifting an axle rotates it
about the other axle's centre, and the wheels stand on horizontal supports, so each
support acts straight below its axle centre: with static loaded radii ``r_f``, ``r_r``
the height that moves the load is ``z_G - r`` (radii 0, the default, give the book's
Eq. 3.5 exactly). A sideways tilt (left side up) rotates the vehicle about a longitudinal
axis with the contact points fixed, as on a tilting platform. Four wheels on the ground
are statically indeterminate: the axle loads follow from equilibrium alone, but how the
roll moment ``m g y'`` divides between the axles needs one more assumption, the front
axle's share ``ρ`` (``VehicleGeometry.roll_share_front``). The default
``ρ = T_f²/(T_f² + T_r²)`` is a rigid body on four tyres of equal vertical stiffness
(``1/2`` for equal tracks); a tractor with a pivoting front axle has ``ρ = 0``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from workbench.models.vehicle import GRAVITY

#: The unknowns of a rigid vehicle's mass distribution, in the order estimators use them.
UNKNOWNS = ("mass", "x_G", "y_G", "z_G")
AXES = ("level", "pitch_front_up", "pitch_rear_up", "roll_left_up", "roll_right_up")
"""Attitudes: level; front axle lifted; rear axle lifted; left side lifted; right side lifted."""

WHEELS = ("front_left", "front_right", "rear_left", "rear_right")

KINDS: dict[str, tuple[float, float, float, float]] = {
    "total": (1.0, 1.0, 1.0, 1.0),
    "front_axle": (1.0, 1.0, 0.0, 0.0),
    "rear_axle": (0.0, 0.0, 1.0, 1.0),
    "left": (1.0, 0.0, 1.0, 0.0),
    "right": (0.0, 1.0, 0.0, 1.0),
    "front_left": (1.0, 0.0, 0.0, 0.0),
    "front_right": (0.0, 1.0, 0.0, 0.0),
    "rear_left": (0.0, 0.0, 1.0, 0.0),
    "rear_right": (0.0, 0.0, 0.0, 1.0),
}
"""What a weighbridge reading sums: weights of the wheels (front_left, front_right, rear_left, rear_right)."""


@dataclass(frozen=True)
class VehicleGeometry:
    """Where the wheels are.

    Parameters
    ----------
    wheelbase : float
        Axle spacing ``L`` (the book's ``C_l``), m.
    track_front, track_rear : float
        Track widths ``T_f``, ``T_r`` (the book's ``C_w``), m; ``track_rear`` defaults to ``track_front``.
    radius_front, radius_rear : float
        Static loaded wheel radii ``r_f``, ``r_r``, m: the axle centres' heights, about which
        an axle lift rotates the vehicle. 0 (default) is the book's Eq. 3.5.
    roll_share_front : float
        Front axle's share ``ρ`` of the roll moment, in [0, 1]; defaults to
        ``T_f²/(T_f² + T_r²)`` (equal tyre stiffnesses); 0 for a pivoting front axle.
    """

    wheelbase: float
    track_front: float
    track_rear: float = None  # type: ignore[assignment]
    radius_front: float = 0.0
    radius_rear: float = 0.0
    roll_share_front: float = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.track_rear is None:
            object.__setattr__(self, "track_rear", self.track_front)
        if self.roll_share_front is None:
            tf2, tr2 = self.track_front ** 2, self.track_rear ** 2
            object.__setattr__(self, "roll_share_front", tf2 / (tf2 + tr2))
        if not 0.0 <= self.roll_share_front <= 1.0:
            raise ValueError(f"VehicleGeometry: roll_share_front = {self.roll_share_front} must be in [0, 1]")
        for name in ("wheelbase", "track_front", "track_rear"):
            if not getattr(self, name) > 0:
                raise ValueError(f"VehicleGeometry: {name} = {getattr(self, name)} must be positive")
        for name in ("radius_front", "radius_rear"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"VehicleGeometry: {name} = {getattr(self, name)} must be non-negative")


@dataclass(frozen=True)
class PointMass:
    """A ballast mass ``mass`` (kg) with its centre at ``(x, y, z)`` in the vehicle frame (m)."""

    mass: float
    x: float
    y: float
    z: float


@dataclass(frozen=True)
class RigidVehicle:
    """A rigid vehicle: geometry, mass (kg), CoG (m) and optional ballast.

    Parameters
    ----------
    geometry : VehicleGeometry
    mass : float
        Mass without ballast, kg.
    x_G, y_G, z_G : float
        CoG without ballast: ahead of the rear axle, left of the centre line, above the ground, m.
    ballast : sequence of PointMass
        Added masses; they add to the mass and to the first moments.
    """

    geometry: VehicleGeometry
    mass: float
    x_G: float
    y_G: float
    z_G: float
    ballast: tuple[PointMass, ...] = field(default=())

    def composite(self) -> RigidVehicle:
        """The same vehicle with its ballast merged: total mass and combined CoG, no ballast."""
        masses = np.array([self.mass] + [b.mass for b in self.ballast])
        points = np.array([[self.x_G, self.y_G, self.z_G]] + [[b.x, b.y, b.z] for b in self.ballast])
        total = masses.sum()
        x, y, z = masses @ points / total
        return replace(self, mass=float(total), x_G=float(x), y_G=float(y), z_G=float(z), ballast=())

    def loads(self, axis: Any = "level", angle: Any = 0.0) -> Loads:
        """Wheel loads in attitude ``axis`` tilted by ``angle`` (rad); see :func:`loads`."""
        c = self.composite()
        return loads(self.geometry, c.mass, c.x_G, c.y_G, c.z_G, axis, angle)


@dataclass(frozen=True)
class Loads:
    """Vertical wheel loads, N (arrays of the broadcast input shape)."""

    front_left: Any
    front_right: Any
    rear_left: Any
    rear_right: Any

    @property
    def front(self) -> Any:
        """Front axle load ``W_f``."""
        return self.front_left + self.front_right

    @property
    def rear(self) -> Any:
        """Rear axle load ``W_r``."""
        return self.rear_left + self.rear_right

    @property
    def left(self) -> Any:
        """Left-hand wheels."""
        return self.front_left + self.rear_left

    @property
    def right(self) -> Any:
        """Right-hand wheels."""
        return self.front_right + self.rear_right

    @property
    def total(self) -> Any:
        """All four wheels (the weight ``m g``)."""
        return self.front + self.rear

    def of(self, kind: str) -> Any:
        """The load a reading of ``kind`` (a key of :data:`KINDS`) sums."""
        c = KINDS[kind]
        return (c[0] * self.front_left + c[1] * self.front_right
                + c[2] * self.rear_left + c[3] * self.rear_right)


def _is(axis: Any, name: str) -> Any:
    return np.asarray(axis) == name


def front_share_coefficients(geometry: VehicleGeometry, axis: Any, angle: Any) -> tuple[Any, Any, Any]:
    """The front axle's share of the weight as ``s_f = a0 + ax x_G + az z_G``.

    Moment balance about the centre of the axle left on the ground (Eq. 3.5), with
    ``t = tan θ``:

    - level and sideways tilts: ``s_f = x_G / L`` (Eq. 3.3);
    - front up by θ: ``s_f = (x_G - (z_G - r_r) t) / (L - (r_f - r_r) t)`` (Eq. 3.5;
      with ``r = 0`` it is ``W'_f L cos θ = m g (x_G cos θ - z_G sin θ)``);
    - rear up by θ: ``1 - s_f = (L - x_G - (z_G - r_f) t) / (L - (r_r - r_f) t)``.

    Parameters
    ----------
    geometry : VehicleGeometry
    axis : str or array of str
        Attitudes from :data:`AXES`.
    angle : float or array
        Tilt angles, rad, ``|θ| < π/2``.

    Returns
    -------
    a0, ax, az : arrays of the broadcast shape of ``axis`` and ``angle``
    """
    L, rf, rr = geometry.wheelbase, geometry.radius_front, geometry.radius_rear
    t = np.tan(angle)
    front_up, rear_up = _is(axis, "pitch_front_up"), _is(axis, "pitch_rear_up")
    tf = np.where(front_up, t, 0.0)
    tr = np.where(rear_up, t, 0.0)
    # front up: D = L - (rf - rr) t;  rear up: D = L - (rr - rf) t;  otherwise D = L
    denominator = L - (rf - rr) * tf - (rr - rf) * tr
    a0 = rr * (tf - tr) / denominator
    ax = 1.0 / denominator
    az = (tr - tf) / denominator
    return np.broadcast_arrays(a0, ax, az)


def lateral_shift_coefficient(axis: Any, angle: Any) -> Any:
    """``c`` in ``y' = y_G + c z_G``: where the vertical through the CoG meets the ground plane.

    A sideways tilt by φ moves it by ``z_G tan φ`` towards the low side: ``c = -tan φ`` with the
    left side up, ``+tan φ`` with the right side up, 0 otherwise.
    """
    t = np.tan(angle)
    return np.where(_is(axis, "roll_left_up"), -t, np.where(_is(axis, "roll_right_up"), t, 0.0))


def loads(geometry: VehicleGeometry, mass: Any, x_G: Any, y_G: Any, z_G: Any, axis: Any = "level",
          angle: Any = 0.0, ballast: Sequence[PointMass] = ()) -> Loads:
    """Static wheel loads of a rigid vehicle, level or tilted (Eq. 3.3–3.6).

    Axle loads ``W_f = m g s_f``, ``W_r = m g (1 - s_f)`` (:func:`front_share_coefficients`);
    wheels ``W_f/2 ± ρ m g y'/T_f`` and ``W_r/2 ± (1 - ρ) m g y'/T_r`` (left +), with ``y'``
    from :func:`lateral_shift_coefficient`, so the left-hand wheels carry
    ``m g (1/2 + y'/T)`` for equal tracks (Eq. 3.4). All arguments broadcast.

    Parameters
    ----------
    geometry : VehicleGeometry
    mass : float or array
        kg.
    x_G, y_G, z_G : float or array
        CoG, m (see the module docstring for the frame).
    axis : str or array of str
        Attitude, from :data:`AXES`.
    angle : float or array
        Tilt angle θ, rad; ignored for ``level``.
    ballast : sequence of PointMass
        Added masses at fixed positions.

    Returns
    -------
    Loads
    """
    if ballast:
        moments = [np.multiply(mass, x_G), np.multiply(mass, y_G), np.multiply(mass, z_G)]
        for b in ballast:
            mass = mass + b.mass
            moments = [moments[0] + b.mass * b.x, moments[1] + b.mass * b.y, moments[2] + b.mass * b.z]
        x_G, y_G, z_G = (mom / mass for mom in moments)
    a0, ax, az = front_share_coefficients(geometry, axis, angle)
    front_share = a0 + ax * x_G + az * z_G
    lateral = y_G + lateral_shift_coefficient(axis, angle) * z_G
    weight = np.multiply(mass, GRAVITY)
    front, rear = weight * front_share / 2, weight * (1.0 - front_share) / 2
    rho = geometry.roll_share_front
    df, dr = weight * lateral * rho / geometry.track_front, weight * lateral * (1 - rho) / geometry.track_rear
    return Loads(front + df, front - df, rear + dr, rear - dr)
