"""Four-degree-of-freedom roll-plane (half car) ride model (book Sec. 3.3.3, Eq. 3.96–3.99).

A rigid body of mass ``ms`` and roll inertia ``I_x`` (about the longitudinal
axis through its CoG) on a left and a right suspension station, each a linear
spring and damper to an unsprung mass on a linear tyre spring, plus an
anti-roll bar. The CoG lies ``l_left`` from the left and ``l_right`` from the
right wheel (track ``w = l_left + l_right``). Gravity is not in the model:
coordinates are measured from the static equilibrium.

Axes and signs (ISO 8855, as :mod:`workbench.models.full_car`): heave ``z`` up,
**roll φ positive when the left side rises**, so the body points above the
wheels move by ``z + l_left φ`` (left) and ``z - l_right φ`` (right) and a seat
``y`` to the left of the CoG by ``z + y φ``. Suspension travels (extension
positive) ``s_L = z + l_left φ - w_L``, ``s_R = z - l_right φ - w_R``; tyre
deflections ``d = w - y_b`` (tyre load ``-k_t d``, positive in compression); the
bar twists by the body roll relative to the wheels, ``ρ = (s_L - s_R) / w =
φ - (w_L - w_R) / w``; actuator forces ``F_L, F_R`` between body and wheel (up on
the body, down on the wheel)::

    ms z̈    = -(k_L s_L + c_L ṡ_L - F_L) - (k_R s_R + c_R ṡ_R - F_R)                   (Eq. 3.96)
    I_x φ̈   = -l_left (k_L s_L + c_L ṡ_L - F_L) + l_right (k_R s_R + c_R ṡ_R - F_R) - k_E ρ (3.97)
    m_L ẅ_L = k_L s_L + c_L ṡ_L - F_L - kt_L d_L + k_E ρ / w                           (Eq. 3.99)
    m_R ẅ_R = k_R s_R + c_R ṡ_R - F_R - kt_R d_R - k_E ρ / w                           (Eq. 3.98)

Book notation: ``y = z``, ``φ_book = -φ`` (the book's roll lifts the right
side: its body points are ``y + l1 φ_book`` right and ``y - l2 φ_book`` left),
``l1 = l_right``, ``l2 = l_left``, ``y_R1 = w_R``, ``y_L1 = w_L``, ``k_R2, k_L2``
and ``c_R1, c_L1`` the suspension springs and dampers, ``k_R1, k_L1`` the tyres,
``m_R, m_L`` the unsprung masses, ``k_E`` the anti-roll stiffness, ``I_y`` its
name for the roll inertia. Corrections to the printed equations:

- Eq. 3.96 prints the left spring term as ``k_L2 (y - y_L1 + l2 φ)``; it is
  ``k_L2 (y - y_L1 - l2 φ)``, as its own damper term and Eq. 3.99 have it.
- Eq. 3.97 prints the same ``+ l2 φ`` in ``- l2 k_L2 (y - y_L1 + l2 φ)``; it is
  ``- l2 k_L2 (y - y_L1 - l2 φ)`` for the same reason. As printed, the
  stiffness matrix is not symmetric (``K[y, φ] = l1 k_R2 + l2 k_L2`` against
  ``K[φ, y] = l1 k_R2 - l2 k_L2``) and the springs' roll stiffness is
  ``l1² k_R2 - l2² k_L2``, zero for a symmetric car, instead of
  ``l1² k_R2 + l2² k_L2``. The printed damping terms are right.
- The book writes the anti-roll term as ``k_E φ`` in Eq. 3.97 alone, a roll
  spring from the body to the ground. An anti-roll bar twists with the body
  roll *relative to the wheels*, ``ρ``, and pushes back on the wheels
  (``± k_E ρ / w`` in Eq. 3.98–3.99: the forces of a spring ``k_E / w²`` on
  ``s_L - s_R``), as in :mod:`workbench.models.full_car`. The two agree when
  the wheels do not move (stiff tyres on a level road); the ground spring
  would resist a road cross-slope and has no finite response to independent
  white road velocities left and right (the cross-level is a random walk), so
  it is not realised here.

The equations are written once, in :mod:`workbench.models.sprung_body`: this
module is that rigid body with the DOFs ``(heave, roll)`` on two corners at
``y = l_left`` and ``y = -l_right`` and the bar as the coupling rate
``k_E / w²`` on ``s_L - s_R`` (:func:`~workbench.models.sprung_body.coupling_rate`),
like :mod:`workbench.models.pitch_plane` and :mod:`workbench.models.full_car`.
The roll stiffness with the wheels held,
``K_φ = k_L l_left² + k_R l_right² + k_E``, is that of Gillespie,
*Fundamentals of Vehicle Dynamics*, SAE 1992, Ch. 8.

Every function takes floats, NumPy arrays (broadcast together) or CasADi
expressions, except :func:`modes` (NumPy only). Numeric parameters are
checked: masses, inertia, lever arms and stiffnesses finite and > 0, dampings
and ``k_antiroll`` finite and >= 0, the seat offset finite (``ValueError``
naming the argument).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from workbench.models import sprung_body as sb
from workbench.models.checks import check_parameters

#: Argument names of the model functions, in order (units: kg, kg m², m, m, N/m, N/m, N s/m, N s/m,
#: kg, kg, N/m, N/m, N m/rad).
PARAMETERS = ("ms", "ix", "l_left", "l_right", "ks_left", "ks_right", "cs_left", "cs_right",
              "mu_left", "mu_right", "kt_left", "kt_right", "k_antiroll")
#: Generalised coordinates of :func:`mass_matrix`, :func:`damping_matrix`, :func:`stiffness_matrix`
#: and :func:`modes`: body heave at the CoG (m, up), roll (rad, left side up), wheel heave (m, up).
COORDINATES = ("heave", "roll", "wheel_left", "wheel_right")
#: State names of :func:`state_space` and :func:`actuated_state_space`: tyre deflections
#: ``d_L, d_R`` (m), suspension travels ``s_L, s_R`` (m, extension positive), then the velocities
#: of :data:`COORDINATES` (m/s, rad/s).
STATES = ("tyre_left", "tyre_right", "travel_left", "travel_right",
          "heave_velocity", "roll_rate", "wheel_left_velocity", "wheel_right_velocity")
#: Input names of :func:`state_space`: road velocity under the left and right wheel (m/s, up).
INPUTS = ("road_velocity_left", "road_velocity_right")
#: Input names of :func:`actuated_state_space`: :data:`INPUTS`, then the actuator forces (N).
ACTUATED_INPUTS = INPUTS + ("force_left", "force_right")
#: Output names, in row order: body heave and roll acceleration (m/s², rad/s²), vertical
#: acceleration of the seat point (m/s²), suspension travels (m), dynamic tyre loads (N,
#: positive in compression), damper velocities ``ṡ_L, ṡ_R`` (m/s; mean damper power ``c E[ṡ²]``).
OUTPUTS = ("heave_accel", "roll_accel", "seat_accel", "travel_left", "travel_right",
           "tyre_load_left", "tyre_load_right", "damper_velocity_left", "damper_velocity_right")


_DOFS = ("heave", "roll")
_CORNERS = ("left", "right")
_BODY_OUTPUTS = ("heave_accel", "roll_accel", "seat_accel_z") + OUTPUTS[3:]  # OUTPUTS in sprung_body names


def _bars(l_left: Any, l_right: Any, k_antiroll: Any) -> tuple[tuple[int, int, Any]]:
    """The anti-roll bar between the left and right corner: coupling rate ``k_E / w²`` (N/m)."""
    return ((0, 1, sb.coupling_rate(k_antiroll, l_left + l_right)),)


def _check_car(ms: Any, ix: Any, l_left: Any, l_right: Any, ks_left: Any, ks_right: Any, mu_left: Any,
               mu_right: Any, kt_left: Any, kt_right: Any, k_antiroll: Any, cs_left: Any = 0.0,
               cs_right: Any = 0.0, seat: Any = 0.0) -> None:
    check_parameters(dict(ms=ms, ix=ix, l_left=l_left, l_right=l_right, ks_left=ks_left,
                             ks_right=ks_right, mu_left=mu_left, mu_right=mu_right, kt_left=kt_left,
                             kt_right=kt_right),
                        dict(cs_left=cs_left, cs_right=cs_right, k_antiroll=k_antiroll), dict(seat=seat))


def _body(ms: Any, ix: Any, l_left: Any, l_right: Any, ks_left: Any, ks_right: Any, cs_left: Any,
          cs_right: Any, mu_left: Any, mu_right: Any, kt_left: Any, kt_right: Any, k_antiroll: Any,
          seat: Any) -> dict[str, Any]:
    """The :mod:`~workbench.models.sprung_body` arguments of the roll plane (corners left, right)."""
    return dict(ms=ms, ix=ix, x=(0.0, 0.0), y=(l_left, -l_right), ks=(ks_left, ks_right),
                cs=(cs_left, cs_right), mu=(mu_left, mu_right), kt=(kt_left, kt_right),
                bars=_bars(l_left, l_right, k_antiroll), seat=(0.0, seat, 0.0), corners=_CORNERS,
                outputs=_BODY_OUTPUTS)


def mass_matrix(ms: Any, ix: Any, mu_left: Any, mu_right: Any) -> Any:
    """``M = diag(ms, I_x, m_L, m_R)`` of Eq. 3.96–3.99 for :data:`COORDINATES`."""
    check_parameters(dict(ms=ms, ix=ix, mu_left=mu_left, mu_right=mu_right))
    return sb.mass_matrix(_DOFS, ms=ms, ix=ix, mu=(mu_left, mu_right))


def damping_matrix(l_left: Any, l_right: Any, cs_left: Any, cs_right: Any) -> Any:
    """Symmetric damping matrix of Eq. 3.96–3.99 for :data:`COORDINATES` (printed correctly)::

        [[c_L + c_R,                  l_left c_L - l_right c_R,     -c_L,          -c_R],
         [l_left c_L - l_right c_R,   l_left² c_L + l_right² c_R,   -l_left c_L,   l_right c_R],
         [-c_L,                       -l_left c_L,                   c_L,           0],
         [-c_R,                        l_right c_R,                  0,             c_R]]
    """
    check_parameters(dict(l_left=l_left, l_right=l_right), dict(cs_left=cs_left, cs_right=cs_right))
    return sb.damping_matrix(_DOFS, x=(0.0, 0.0), y=(l_left, -l_right), cs=(cs_left, cs_right))


def stiffness_matrix(l_left: Any, l_right: Any, ks_left: Any, ks_right: Any, kt_left: Any,
                     kt_right: Any, k_antiroll: Any) -> Any:
    """Symmetric stiffness matrix of Eq. 3.96–3.99 (corrected) for :data:`COORDINATES`: the damping
    pattern with ``c → k``, the tyres on the wheel diagonal and the bar ``k_E g gᵀ / w²`` with
    ``g = (0, w, -1, 1)`` (so ``K[φ, φ] = l_left² k_L + l_right² k_R + k_E``). The road enters as
    ``(0, 0, kt_L y_bL, kt_R y_bR)`` on the right-hand side of ``M q̈ + C q̇ + K q``."""
    check_parameters(dict(l_left=l_left, l_right=l_right, ks_left=ks_left, ks_right=ks_right,
                             kt_left=kt_left, kt_right=kt_right), dict(k_antiroll=k_antiroll))
    return sb.stiffness_matrix(_DOFS, x=(0.0, 0.0), y=(l_left, -l_right), ks=(ks_left, ks_right),
                               kt=(kt_left, kt_right), bars=_bars(l_left, l_right, k_antiroll))


def actuated_state_space(ms: Any, ix: Any, l_left: Any, l_right: Any, ks_left: Any, ks_right: Any,
                         cs_left: Any, cs_right: Any, mu_left: Any, mu_right: Any, kt_left: Any,
                         kt_right: Any, k_antiroll: Any, seat: Any = 0.0) -> tuple[Any, Any, Any, Any]:
    """First-order form of Eq. 3.96–3.99 (corrected) driven by road velocity and one force per side.

    Parameters
    ----------
    ms, ix
        Sprung mass (kg) and its roll inertia about the CoG (kg m²): the book's ``m2`` and ``I_y``.
    l_left, l_right
        Lateral distance of the CoG from the left and right wheel (m): ``l2``, ``l1``.
    ks_left, ks_right, cs_left, cs_right
        Suspension stiffness (N/m) and damping (N s/m) per side: ``k_L2, k_R2, c_L1, c_R1``.
    mu_left, mu_right, kt_left, kt_right
        Unsprung mass (kg) and tyre stiffness (N/m) per side: ``m_L, m_R, k_L1, k_R1``.
    k_antiroll
        Anti-roll bar stiffness ``k_E`` (N m/rad of body roll relative to the wheels), >= 0.
    seat
        Lateral offset of the seat point from the CoG (m, positive to the left): its vertical
        acceleration is ``z̈ + seat φ̈``.

    Returns
    -------
    (A, B, C, D)
        ``A`` 8x8, ``B`` 8x4, ``C`` 9x8, ``D`` 9x4 (batched as ``backend.matrix``). States
        :data:`STATES`, inputs :data:`ACTUATED_INPUTS` (road velocities ``ẏ_bL, ẏ_bR`` in m/s,
        forces ``F_L, F_R`` in N, up on the body and down on the wheel), outputs :data:`OUTPUTS`.

    Examples
    --------
    >>> A, B, C, D = actuated_state_space(600.0, 250.0, 0.75, 0.75, 2e4, 2e4, 1.5e3, 1.5e3,
    ...                                   40.0, 40.0, 2e5, 2e5, 1e4)
    >>> round(float(A[5, 2]), 6)  # roll acceleration per metre of s_L: -(l_left k_L + k_E / w) / I_x
    -86.666667
    """
    _check_car(ms, ix, l_left, l_right, ks_left, ks_right, mu_left, mu_right, kt_left, kt_right, k_antiroll,
               cs_left, cs_right, seat)
    return sb.actuated_state_space(_DOFS, **_body(ms, ix, l_left, l_right, ks_left, ks_right, cs_left,
                                                  cs_right, mu_left, mu_right, kt_left, kt_right,
                                                  k_antiroll, seat))


def state_space(ms: Any, ix: Any, l_left: Any, l_right: Any, ks_left: Any, ks_right: Any, cs_left: Any,
                cs_right: Any, mu_left: Any, mu_right: Any, kt_left: Any, kt_right: Any, k_antiroll: Any,
                seat: Any = 0.0) -> tuple[Any, Any, Any, Any]:
    """The passive roll plane (``F = 0``) driven by the road velocities :data:`INPUTS`.

    Arguments, states and outputs as :func:`actuated_state_space`; ``B`` 8x2, ``D = 0`` (9x2).
    """
    _check_car(ms, ix, l_left, l_right, ks_left, ks_right, mu_left, mu_right, kt_left, kt_right, k_antiroll,
               cs_left, cs_right, seat)
    return sb.state_space(_DOFS, **_body(ms, ix, l_left, l_right, ks_left, ks_right, cs_left, cs_right,
                                         mu_left, mu_right, kt_left, kt_right, k_antiroll, seat))


def modes(ms: Any, ix: Any, l_left: Any, l_right: Any, ks_left: Any, ks_right: Any, mu_left: Any,
          mu_right: Any, kt_left: Any, kt_right: Any, k_antiroll: Any) -> tuple[np.ndarray, np.ndarray]:
    """Undamped natural frequencies (rad/s, ascending, (..., 4)) and mass-normalised mode shapes
    (columns of (..., 4, 4) in :data:`COORDINATES`, largest mass-weighted component positive) of
    Eq. 3.96–3.99 (NumPy only). A symmetric car has a heave and a roll mode of the body and an
    in-phase and an antiphase hop of the wheels."""
    _check_car(ms, ix, l_left, l_right, ks_left, ks_right, mu_left, mu_right, kt_left, kt_right, k_antiroll)
    return sb.modes(_DOFS, ms=ms, ix=ix, x=(0.0, 0.0), y=(l_left, -l_right), ks=(ks_left, ks_right),
                    mu=(mu_left, mu_right), kt=(kt_left, kt_right), bars=_bars(l_left, l_right, k_antiroll))
