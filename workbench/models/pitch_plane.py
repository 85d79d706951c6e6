"""Four-degree-of-freedom pitch-plane (bicycle) ride model (book Sec. 3.3.2, Eq. 3.92–3.95).

A rigid body of mass ``ms`` and pitch inertia ``I_y`` (about the lateral axis
through its CoG) on two suspension stations, each a linear spring and damper
to an unsprung mass on a linear tyre spring. The CoG lies ``a`` behind the
front axle and ``b`` ahead of the rear axle (wheelbase ``L = a + b``). Gravity
is not in the model: coordinates are measured from the static equilibrium.

Axes and signs (ISO 8855, as :mod:`workbench.models.full_car`): heave ``z`` up,
**pitch θ positive nose-down**, so the body points above the axles move by
``z - a θ`` (front) and ``z + b θ`` (rear) and a seat ``x`` ahead of the CoG by
``z - x θ``. Suspension travels (extension positive, as ``y2 - y1`` of the
quarter car) ``s_f = z - a θ - w_f``, ``s_r = z + b θ - w_r``; tyre deflections
``d_f = w_f - y_bf``, ``d_r = w_r - y_br`` (tyre load ``-k_t d`` positive in
compression); actuator forces ``F_f, F_r`` between body and wheel (up on the
body, down on the wheel, as in :func:`workbench.models.quarter_car.actuated_state_space`)::

    ms z̈   = -(k_f s_f + c_f ṡ_f - F_f) - (k_r s_r + c_r ṡ_r - F_r)       (Eq. 3.92)
    I_y θ̈  =  a (k_f s_f + c_f ṡ_f - F_f) - b (k_r s_r + c_r ṡ_r - F_r)    (Eq. 3.93)
    m_f ẅ_f = k_f s_f + c_f ṡ_f - F_f - kt_f d_f                           (Eq. 3.94)
    m_r ẅ_r = k_r s_r + c_r ṡ_r - F_r - kt_r d_r                           (Eq. 3.95)

Book notation: the book labels the two stations R and L; here **R is the front
axle** (lever arm ``l1 = a``) and **L the rear axle** (``l2 = b``). ``y_s = z``,
``y_R1 = w_f``, ``y_L1 = w_r``, ``k_R2, k_L2`` and ``c_R1, c_L1`` the suspension
springs and dampers, ``k_R1, k_L1`` the tyres, ``m_R, m_L`` the unsprung masses,
``y_Rb, y_Lb`` the road. The book does not write the body points ``y_R2, y_L2``
out; the signs of Eq. 3.93 imply ``y_R2 = y_s + l1 θ_book`` and
``y_L2 = y_s - l2 θ_book``, so its pitch is positive nose-up: ``θ_book = -θ``.
With that the book prints Eq. 3.92–3.95 correctly.

The equations are written once, in :mod:`workbench.models.sprung_body`: this
module is that rigid body with the DOFs ``(heave, pitch)`` on two corners at
``x = a`` (front) and ``x = -b`` (rear), with the names and book notation above;
:mod:`workbench.models.roll_plane` and :mod:`workbench.models.full_car` are
other parametrisations of the same body. The pitch-plane model and its dynamic
index ``I_y / (m a b)`` (1 decouples the axles into two quarter cars) are those
of Gillespie, *Fundamentals of Vehicle Dynamics*, SAE 1992, Ch. 5.

Every function takes floats, NumPy arrays (a population, broadcast together;
matrices in the last two axes as :func:`workbench.models.backend.matrix`) or
CasADi expressions, except :func:`modes` (NumPy only). Numeric parameters are
checked: masses, inertia, ``a``, ``b`` and stiffnesses finite and > 0, dampings
finite and >= 0, the seat position finite (``ValueError`` naming the argument
otherwise). The rear wheel sees the front road input ``L / V`` later at speed
``V``; the two road inputs are separate here, so the caller supplies that delay
(e.g. :func:`workbench.models.road_tracks.velocity_csd` with layout ``"pitch"``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from workbench.models import sprung_body as sb
from workbench.models.checks import check_parameters

#: Argument names of the model functions, in order (the names of
#: :class:`workbench.models.full_car.FullCarParams`; units kg, kg m², m, m, N/m, N/m, N s/m, N s/m,
#: kg, kg, N/m, N/m).
PARAMETERS = ("ms", "iy", "a", "b", "ksf", "ksr", "csf", "csr", "muf", "mur", "ktf", "ktr")
#: Generalised coordinates of :func:`mass_matrix`, :func:`damping_matrix`, :func:`stiffness_matrix`
#: and :func:`modes`: body heave at the CoG (m, up), pitch (rad, nose down), wheel heave (m, up).
COORDINATES = ("heave", "pitch", "wheel_front", "wheel_rear")
#: State names of :func:`state_space` and :func:`actuated_state_space`: tyre deflections
#: ``d_f, d_r`` (m), suspension travels ``s_f, s_r`` (m, extension positive), then the velocities
#: of :data:`COORDINATES` (m/s, rad/s): the relative coordinates of the quarter car, per axle.
STATES = ("tyre_front", "tyre_rear", "travel_front", "travel_rear",
          "heave_velocity", "pitch_rate", "wheel_front_velocity", "wheel_rear_velocity")
#: Input names of :func:`state_space`: road velocity under the front and rear wheel (m/s, up).
INPUTS = ("road_velocity_front", "road_velocity_rear")
#: Input names of :func:`actuated_state_space`: :data:`INPUTS`, then the actuator forces (N).
ACTUATED_INPUTS = INPUTS + ("force_front", "force_rear")
#: Output names, in row order: body heave and pitch acceleration (m/s², rad/s²), vertical
#: acceleration of the seat point (m/s²), suspension travels (m), dynamic tyre loads (N,
#: positive in compression), damper velocities ``ṡ_f, ṡ_r`` (m/s; mean damper power ``c E[ṡ²]``).
OUTPUTS = ("heave_accel", "pitch_accel", "seat_accel", "travel_front", "travel_rear",
           "tyre_load_front", "tyre_load_rear", "damper_velocity_front", "damper_velocity_rear")


_DOFS = ("heave", "pitch")
_CORNERS = ("front", "rear")
_BODY_OUTPUTS = ("heave_accel", "pitch_accel", "seat_accel_z") + OUTPUTS[3:]  # OUTPUTS in sprung_body names


def _check_car(ms: Any, iy: Any, a: Any, b: Any, ksf: Any, ksr: Any, muf: Any, mur: Any, ktf: Any,
               ktr: Any, csf: Any = 0.0, csr: Any = 0.0, seat: Any = 0.0) -> None:
    check_parameters(dict(ms=ms, iy=iy, a=a, b=b, ksf=ksf, ksr=ksr, muf=muf, mur=mur, ktf=ktf, ktr=ktr),
                        dict(csf=csf, csr=csr), dict(seat=seat))


def _body(ms: Any, iy: Any, a: Any, b: Any, ksf: Any, ksr: Any, csf: Any, csr: Any, muf: Any, mur: Any,
          ktf: Any, ktr: Any, seat: Any) -> dict[str, Any]:
    """The :mod:`~workbench.models.sprung_body` arguments of the pitch plane (corners front, rear)."""
    return dict(ms=ms, iy=iy, x=(a, -b), y=(0.0, 0.0), ks=(ksf, ksr), cs=(csf, csr), mu=(muf, mur),
                kt=(ktf, ktr), seat=(seat, 0.0, 0.0), corners=_CORNERS, outputs=_BODY_OUTPUTS)


# ------------------------------------------------------------- public functions
def mass_matrix(ms: Any, iy: Any, muf: Any, mur: Any) -> Any:
    """``M = diag(ms, I_y, m_f, m_r)`` of Eq. 3.92–3.95 for :data:`COORDINATES`."""
    check_parameters(dict(ms=ms, iy=iy, muf=muf, mur=mur))
    return sb.mass_matrix(_DOFS, ms=ms, iy=iy, mu=(muf, mur))


def damping_matrix(a: Any, b: Any, csf: Any, csr: Any) -> Any:
    """Symmetric damping matrix ``C`` of Eq. 3.92–3.95 for :data:`COORDINATES`::

        [[c_f + c_r,        b c_r - a c_f,     -c_f,  -c_r],
         [b c_r - a c_f,    a² c_f + b² c_r,  a c_f, -b c_r],
         [-c_f,             a c_f,              c_f,     0],
         [-c_r,            -b c_r,                0,   c_r]]
    """
    check_parameters(dict(a=a, b=b), dict(csf=csf, csr=csr))
    return sb.damping_matrix(_DOFS, x=(a, -b), y=(0.0, 0.0), cs=(csf, csr))


def stiffness_matrix(a: Any, b: Any, ksf: Any, ksr: Any, ktf: Any, ktr: Any) -> Any:
    """Symmetric stiffness matrix ``K`` of Eq. 3.92–3.95 for :data:`COORDINATES`: the damping matrix
    pattern with ``c → k`` plus the tyre stiffnesses on the wheel diagonal. The road enters as
    ``(0, 0, kt_f y_bf, kt_r y_br)`` on the right-hand side of ``M q̈ + C q̇ + K q``."""
    check_parameters(dict(a=a, b=b, ksf=ksf, ksr=ksr, ktf=ktf, ktr=ktr))
    return sb.stiffness_matrix(_DOFS, x=(a, -b), y=(0.0, 0.0), ks=(ksf, ksr), kt=(ktf, ktr))


def actuated_state_space(ms: Any, iy: Any, a: Any, b: Any, ksf: Any, ksr: Any, csf: Any, csr: Any,
                         muf: Any, mur: Any, ktf: Any, ktr: Any,
                         seat: Any = 0.0) -> tuple[Any, Any, Any, Any]:
    """First-order form of Eq. 3.92–3.95 driven by road velocity and one actuator force per axle.

    Parameters
    ----------
    ms, iy
        Sprung mass (kg) and its pitch inertia about the CoG (kg m²): the book's ``m2`` and ``I``.
    a, b
        CoG to front and rear axle (m): ``l1`` and ``l2``.
    ksf, ksr, csf, csr
        Suspension stiffness (N/m) and damping (N s/m) of the front and rear axle:
        ``k_R2, k_L2, c_R1, c_L1``.
    muf, mur, ktf, ktr
        Unsprung mass (kg) and tyre stiffness (N/m) per axle: ``m_R, m_L, k_R1, k_L1``.
    seat
        Distance of the seat point ahead of the CoG (m, negative behind): its vertical
        acceleration is ``z̈ - seat θ̈``.

    Returns
    -------
    (A, B, C, D)
        ``A`` 8x8, ``B`` 8x4, ``C`` 9x8, ``D`` 9x4 (batched as ``backend.matrix``). States
        :data:`STATES` (relative coordinates, so a white road velocity gives finite variances),
        inputs :data:`ACTUATED_INPUTS` (road velocities ``ẏ_bf, ẏ_br`` in m/s, forces ``F_f, F_r``
        in N, up on the body and down on the wheel), outputs :data:`OUTPUTS`. The forces reach the
        accelerations directly: ``D[0, 2:] = (1, 1)/ms``, ``D[1, 2:] = (-a, b)/I_y``.

    Examples
    --------
    >>> A, B, C, D = actuated_state_space(1200.0, 1800.0, 1.2, 1.5, 3e4, 3e4, 2e3, 2e3,
    ...                                   40.0, 40.0, 2e5, 2e5)
    >>> round(float(D[1, 3]), 9)  # 1 N up at the rear pitches the nose down: b/I_y = 1.5/1800 rad/s²
    0.000833333
    """
    _check_car(ms, iy, a, b, ksf, ksr, muf, mur, ktf, ktr, csf, csr, seat)
    return sb.actuated_state_space(_DOFS, **_body(ms, iy, a, b, ksf, ksr, csf, csr, muf, mur, ktf, ktr, seat))


def state_space(ms: Any, iy: Any, a: Any, b: Any, ksf: Any, ksr: Any, csf: Any, csr: Any, muf: Any,
                mur: Any, ktf: Any, ktr: Any, seat: Any = 0.0) -> tuple[Any, Any, Any, Any]:
    """The passive pitch plane (``F = 0``) driven by the road velocities :data:`INPUTS`.

    Arguments, states and outputs as :func:`actuated_state_space`; ``B`` 8x2, ``D = 0`` (9x2).
    For road *displacement* input multiply the transfer functions by ``s``.
    """
    _check_car(ms, iy, a, b, ksf, ksr, muf, mur, ktf, ktr, csf, csr, seat)
    return sb.state_space(_DOFS, **_body(ms, iy, a, b, ksf, ksr, csf, csr, muf, mur, ktf, ktr, seat))


def modes(ms: Any, iy: Any, a: Any, b: Any, ksf: Any, ksr: Any, muf: Any, mur: Any, ktf: Any,
          ktr: Any) -> tuple[np.ndarray, np.ndarray]:
    """Undamped natural frequencies and mode shapes of Eq. 3.92–3.95 (NumPy only).

    Returns
    -------
    (omega, shapes)
        ``omega`` (..., 4): natural frequencies (rad/s), ascending — for a usual car body bounce
        and pitch near 1–1.5 Hz, then the two wheel-hop modes near 10 Hz. ``shapes`` (..., 4, 4):
        column ``i`` is the mode of ``omega[..., i]`` in :data:`COORDINATES` (m, rad), mass
        normalised (``Φᵀ M Φ = I``) with its largest mass-weighted component positive.
    """
    _check_car(ms, iy, a, b, ksf, ksr, muf, mur, ktf, ktr)
    return sb.modes(_DOFS, ms=ms, iy=iy, x=(a, -b), y=(0.0, 0.0), ks=(ksf, ksr), mu=(muf, mur), kt=(ktf, ktr))
