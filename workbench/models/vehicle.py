"""Whole-vehicle longitudinal balance: axle loads, aerodynamic drag, force balance.

Book Sec. 3 opening and 3.1.1: Eq. 3.2 (longitudinal force balance), Eq. 3.3
(CoG position from the front axle load), Eq. 3.5/3.7 (moment balances with
slope and drawbar), Eq. 3.22 (aerodynamic resistance). SI units; functions take
floats, NumPy arrays or CasADi symbols.

Geometry: ``wheelbase`` ``L`` (the book's ``C_l``), ``cog_to_front`` ``a``
(CoG to front axle, horizontal), so the CoG is ``b = L - a`` ahead of the rear
axle (the book's ``x_G``, Eq. 3.3); ``cog_height`` and ``drawbar_height`` above
the ground; ``slope`` ``α`` in rad, positive uphill.
"""

from __future__ import annotations

from typing import Any

from workbench.models import backend as B

AIR_DENSITY = 1.225
"""kg/m³, ISA sea level."""
GRAVITY = 9.80665
"""m/s²."""


def aerodynamic_resistance(speed: Any, drag_coefficient: Any, frontal_area: Any,
                           air_density: Any = AIR_DENSITY) -> Any:
    """Aerodynamic resistance ``F_a = ρ/2 C_d A_f S_w²`` (Eq. 3.22), N.

    ``speed`` ``S_w`` is the speed relative to the air (m/s), ``frontal_area``
    ``A_f`` in m². The book's Fig. 3.9 vehicle: ``A_f = 6.5 m²``, ``C_d = 1.17``.
    """
    return 0.5 * air_density * drag_coefficient * frontal_area * speed ** 2


def cog_from_front_axle_load(front_load: Any, weight: Any, wheelbase: Any) -> Any:
    """CoG distance ahead of the rear axle ``x_G = W_f C_l / (m g)`` (Eq. 3.3), m."""
    return front_load * wheelbase / weight


def axle_loads(weight: Any, cog_to_front: Any, wheelbase: Any, cog_height: Any = 0.0, slope: Any = 0.0,
               drawbar_pull: Any = 0.0, drawbar_height: Any = 0.0) -> tuple[Any, Any]:
    """Front and rear axle loads ``(W_f, W_r)`` in N from the moment balance about the rear contact.

    ``W_f L = W cos α (L - a) - W sin α h_G - F_d h_d`` and
    ``W_r = W cos α - W_f``: the static split ``W b / L`` (Eq. 3.3 solved for
    ``W_f``) with the slope term of Eq. 3.5 and the drawbar load transfer of
    Eq. 3.7 (drawbar pull ``F_d`` parallel to the ground at height ``h_d``).
    At ``W_f = 0`` it is the book's overturning threshold, Eq. 3.7.
    """
    normal = weight * B.cos(slope)
    front = (normal * (wheelbase - cog_to_front) - weight * B.sin(slope) * cog_height
             - drawbar_pull * drawbar_height) / wheelbase
    return front, normal - front


def longitudinal_acceleration(mass: Any, front_thrust: Any, rear_thrust: Any, front_resistance: Any,
                              rear_resistance: Any, aerodynamic: Any, drawbar_pull: Any,
                              slope: Any = 0.0) -> Any:
    """``a`` from ``F_f + F_R - R_r - R_f - F_a - F_d - m g sin θ = m_G a`` (Eq. 3.2), m/s².

    The slope term is the one the book's text adds to Eq. 3.2 for a climb.
    """
    return (front_thrust + rear_thrust - rear_resistance - front_resistance - aerodynamic - drawbar_pull
            - mass * GRAVITY * B.sin(slope)) / mass

