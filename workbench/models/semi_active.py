"""Semi-active dampers on a linear car, one per corner: control laws, the clipping a damper imposes,
time simulation (quarter, half and full car).

A semi-active damper only dissipates: it gives ``F = -c(t) v_rel`` with a coefficient
``c(t) ∈ [c_min, c_max]`` it can change at will (Karnopp, Crosby & Harwood 1974,
"Vibration control using semi-active force generators", ASME J. Eng. Industry 96(2)).
A control law asks for a force; the damper delivers the nearest force it can
(:meth:`SemiActiveDamper.deliver`): ``c = clip(-F_demand / v_rel, c_min, c_max)``, so a
demand of the wrong sign (one that would put energy in) gets ``c_min``.

Sign conventions (those of :mod:`workbench.models.quarter_car`, book Eq. 3.85 and
Eq. 5.49–5.50): ``F`` (N) acts *up on the body and down on the wheel*; the relative
velocity is ``v_rel = ẏ2 - ẏ1`` (body minus wheel, the rate of suspension extension).
A damper therefore has ``F v_rel <= 0``, and the power it absorbs,

    P = -F v_rel = c v_rel²  >= 0,

is book Eq. 4.1 (printed there with ``c1``, the passive damper of Fig. 4.1); its time
integral is the energy of Eq. 4.2. ``damper_power`` below is the mean of ``P``.

The laws (:class:`DamperLaw` subclasses, one frozen dataclass each) see one corner
(:class:`Corner`): the body and wheel velocity at the damper and the whole state, so a
half or full car can give each corner its own law. Their parameters, the damper range and
the car may be floats or NumPy arrays broadcast together (a batch of candidates and/or
Monte-Carlo seeds); a law's :meth:`~DamperLaw.force` also takes CasADi scalars.

The car is a :class:`LinearCar`: any linear model with road-velocity inputs and one force
input per corner, without its semi-active dampers, and per corner the rows of the body
velocity at the damper and of the wheel velocity (:func:`quarter_car_model`;
:meth:`LinearCar.from_state_space` for :func:`pitch_plane.actuated_state_space` and
:func:`full_car.actuated_state_space`). The simulation (:func:`simulate_car`; the quarter
car's :func:`simulate`) integrates the linear part exactly and holds the damper forces over
each step: the car with the damping ``c_min`` at every corner (the part the damper always
gives) and the ISO 2631-1 Wk filter on chosen outputs (:func:`iso2631.wk_state_space`),
discretised by the exact zero-order hold of :func:`ride.discretise` for the road velocities
and the extra damper forces ``u_i = F_i + c_min,i v_rel,i``, all constant over a step (the
road profile is joined linearly). A rear wheel on the front's road ``L / V`` later gets the
same road delayed by whole steps (:func:`delay_steps`, :func:`delayed`). ``F`` is computed
from the state at the start of each step, so the only discretisation error is that of the
held force: first order in ``dt`` (a lag of about ``dt/2``). It vanishes when ``c_min =
c_max`` (then ``u = 0`` and the passive car is exact). Measured by step halving (book
quarter car, class C road at 20 m/s, damper 200–4000 N·s/m): at ``dt = 1 ms`` under 0.4 % for
skyhook, groundhook and hybrid, under 0.8 % for a clipped LQR; the two-state skyhook chatters
on its switching surface and needs ``dt`` of about 0.25 ms for 1 %. On the half car (skyhook
front, hybrid rear) halving 1 ms changes every RMS by at most 0.31 %. The simulation is NumPy
only (a switching law has no useful derivative).

A check any law must pass: on a white road velocity of one-sided PSD ``S_v`` the mean
damper power is ``kt S_v / 4`` whatever the damper does (the energy balance of the
stationary car: the road's velocity does work ``kt q / 2`` on the tyre spring, ``q = S_v /
2``); for a passive damper this is the result of Zuo & Zhang (2013), "Energy harvesting,
ride comfort, and road handling of regenerative vehicle suspensions", ASME J. Vib. Acoust.
135(1), that the dissipated power does not depend on the damping or the suspension spring.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from workbench.models import backend as bk
from workbench.models import iso2631, quarter_car, ride, road

#: State names of the simulation, in order: the four of :func:`quarter_car.state_space`
#: (tyre deflection ``y1 - y_b``, suspension deflection ``y2 - y1`` in m; wheel and body
#: velocity in m/s), then the eight states of the ISO 2631-1 Wk filter.
STATES = ("tyre_deflection", "travel", "wheel_velocity", "body_velocity") + tuple(f"wk{i}" for i in range(8))
#: Inputs of the linear part: road velocity (m/s), damper force beyond ``c_min`` (N).
INPUTS = ("road_velocity", "extra_force")
#: Series of :class:`SemiActiveSimulation`: body acceleration and its Wk-weighted value
#: (m/s²), suspension deflection (m), dynamic tyre load (N, positive in compression),
#: damper force on the body (N), damper coefficient (N·s/m), absorbed power (W), relative
#: velocity ``v_rel`` (m/s).
SERIES = ("accel", "accel_wk", "travel", "tyre_load", "force", "coefficient", "power", "relative_velocity")
#: Statistics of :class:`RandomRide`: the RMS of body acceleration, Wk-weighted acceleration
#: (m/s²), suspension deflection (m), dynamic tyre load and damper force (N), and the mean
#: absorbed damper power (W).
RMS_KEYS = ("accel_rms", "accel_wk_rms", "travel_rms", "tyre_load_rms", "force_rms", "damper_power")
_SQUARED = ("accel", "accel_wk", "travel", "tyre_load", "force")

#: ``v_rel = ẏ2 - ẏ1`` as a row over the four car states (a full-state gain ``c`` times it is a damper).
RELATIVE_VELOCITY = np.array([0.0, 0.0, -1.0, 1.0])
RELATIVE_VELOCITY.setflags(write=False)
_N_CAR = 4


def _parameter(value: Any, name: str, lower: float = 0.0, upper: float = np.inf,
               allow_inf: bool = False) -> Any:
    """A float or float array within ``[lower, upper]``; ``ValueError`` naming ``name`` otherwise."""
    arr = np.asarray(value, dtype=float)
    finite = np.isfinite(arr) | (allow_inf & (arr == np.inf))
    if not (np.all(finite) and np.all(arr >= lower) and np.all(arr <= upper)):
        span = f"[{lower:g}, {upper:g}]" if np.isfinite(upper) else f">= {lower:g}"
        raise ValueError(f"{name} must be finite and {span}, got {value!r}")
    return float(arr) if arr.ndim == 0 else arr


def _positive(value: Any, name: str) -> Any:
    arr = np.asarray(value, dtype=float)
    if not (np.all(np.isfinite(arr)) and np.all(arr > 0)):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return float(arr) if arr.ndim == 0 else arr


# ------------------------------------------------------------------------- corner and damper
@dataclass(frozen=True)
class Corner:
    """What a damper law sees at one suspension corner.

    Attributes
    ----------
    body_velocity
        Absolute vertical velocity of the body at the damper, ``ẏ2`` (m/s).
    wheel_velocity
        Absolute vertical velocity of the wheel, ``ẏ1`` (m/s).
    state
        The model's whole state, last axis (NumPy) or a CasADi column: for the quarter
        car :data:`STATES`; state-feedback laws read its leading entries.
    """

    body_velocity: Any
    wheel_velocity: Any
    state: Any = None

    @property
    def relative_velocity(self) -> Any:
        """``v_rel = ẏ2 - ẏ1`` (m/s), positive when the suspension extends."""
        return self.body_velocity - self.wheel_velocity


@dataclass(frozen=True)
class SemiActiveDamper:
    """The force range of a semi-active damper: ``F = -c v_rel``, ``c_min <= c <= c_max`` (N·s/m).

    ``c_max = inf`` is allowed (any dissipative force). Floats or arrays (a batch).
    """

    c_min: Any = 0.0
    c_max: Any = np.inf

    def __post_init__(self) -> None:
        c_min = _parameter(self.c_min, "SemiActiveDamper.c_min")
        c_max = _parameter(self.c_max, "SemiActiveDamper.c_max", allow_inf=True)
        if not np.all(np.asarray(c_min) <= np.asarray(c_max)):
            raise ValueError(f"SemiActiveDamper.c_max must be >= c_min, got c_min={self.c_min!r}, "
                             f"c_max={self.c_max!r}")
        object.__setattr__(self, "c_min", c_min)
        object.__setattr__(self, "c_max", c_max)

    def deliver(self, demand: Any, relative_velocity: Any) -> tuple[Any, Any]:
        """The force the damper gives for a demanded force, and its coefficient.

        ``c = clip(-demand / v_rel, c_min, c_max)`` and ``F = -c v_rel``: the nearest
        deliverable force to the demand (for ``v_rel != 0`` the deliverable set is the
        segment between ``-c_min v_rel`` and ``-c_max v_rel``). A demand that would feed
        energy in (``demand · v_rel > 0``) gets ``c_min``; at ``v_rel = 0`` the force is zero
        and ``c = c_min``.

        Parameters
        ----------
        demand
            Demanded force on the body (N).
        relative_velocity
            ``v_rel = ẏ2 - ẏ1`` (m/s).

        Returns
        -------
        (force, coefficient)
            ``F`` (N, on the body) and ``c`` (N·s/m).

        Examples
        --------
        >>> d = SemiActiveDamper(500.0, 3000.0)
        >>> [float(a) for a in d.deliver(-1000.0, 0.5)]  # asks for 2000 N·s/m: given
        [-1000.0, 2000.0]
        >>> [float(a) for a in d.deliver(1000.0, 0.5)]   # would feed energy in: c_min
        [-250.0, 500.0]
        """
        v = relative_velocity
        moving = v != 0
        wanted = bk.where(moving, -demand / bk.where(moving, v, 1.0), 0.0)
        c = bk.minimum(bk.maximum(wanted, self.c_min), self.c_max)
        return -c * v, c


# -------------------------------------------------------------------------------- the laws
class DamperLaw(ABC):
    """A semi-active control law: a demanded force from one :class:`Corner`, then the damper's clipping."""

    @abstractmethod
    def demand(self, corner: Corner, damper: SemiActiveDamper) -> Any:
        """The force the law asks for (N, up on the body), before the damper clips it."""

    def force(self, corner: Corner, damper: SemiActiveDamper) -> tuple[Any, Any]:
        """Delivered force on the body (N) and coefficient (N·s/m), by :meth:`SemiActiveDamper.deliver`."""
        return damper.deliver(self.demand(corner, damper), corner.relative_velocity)


def _kept(force: Any, relative_velocity: Any) -> Any:
    """``force`` where a damper could give it (``force · v_rel < 0``), else 0."""
    return bk.where(force * relative_velocity < 0, force, 0.0)


@dataclass(frozen=True)
class Passive(DamperLaw):
    """A fixed damper: ``F = -c v_rel`` (clipped to the damper's range)."""

    c: Any

    def __post_init__(self) -> None:
        object.__setattr__(self, "c", _parameter(self.c, "Passive.c"))

    def demand(self, corner: Corner, damper: SemiActiveDamper) -> Any:
        return -self.c * corner.relative_velocity


@dataclass(frozen=True)
class Skyhook(DamperLaw):
    """Continuous skyhook (Karnopp, Crosby & Harwood 1974): demand ``F = -c_sky ẏ2``.

    The damper to an inertial "sky" on the body; a semi-active damper follows it when
    ``ẏ2 v_rel > 0`` (clipped to ``c_max``) and gives ``c_min`` otherwise.
    """

    c_sky: Any

    def __post_init__(self) -> None:
        object.__setattr__(self, "c_sky", _parameter(self.c_sky, "Skyhook.c_sky"))

    def demand(self, corner: Corner, damper: SemiActiveDamper) -> Any:
        return -self.c_sky * corner.body_velocity


@dataclass(frozen=True)
class OnOffSkyhook(DamperLaw):
    """Two-state skyhook: ``c = c_max`` when ``ẏ2 v_rel > 0``, else ``c_min``.

    The on–off form of Karnopp et al. (1974)'s condition (the "two-state skyhook" of
    Savaresi et al. 2010, *Semi-Active Suspension Control Design for Vehicles*).
    """

    def demand(self, corner: Corner, damper: SemiActiveDamper) -> Any:
        if not np.all(np.isfinite(damper.c_max)):
            raise ValueError("OnOffSkyhook needs a finite damper c_max (its 'on' setting)")
        v = corner.relative_velocity
        return bk.where(corner.body_velocity * v > 0, -damper.c_max * v, 0.0)

    def force(self, corner: Corner, damper: SemiActiveDamper) -> tuple[Any, Any]:
        """``c`` exactly ``c_max`` or ``c_min`` (the clipping of :meth:`demand`, without its rounding)."""
        self.demand(corner, damper)  # the finite-c_max check
        v = corner.relative_velocity
        c = bk.where(corner.body_velocity * v > 0, damper.c_max + 0.0 * v, damper.c_min + 0.0 * v)
        return -c * v, c


@dataclass(frozen=True)
class Groundhook(DamperLaw):
    """Groundhook (the ground-hook term of Valášek, Novák, Šika & Vaculín 1997, "Extended
    ground-hook — new concept of semi-active control of truck's suspension", Vehicle System
    Dynamics 27): a damper from the wheel to the ground, ``-c_ground ẏ1`` on the wheel, i.e.
    demand ``F = +c_ground ẏ1`` on the body (``F`` acts down on the wheel)."""

    c_ground: Any

    def __post_init__(self) -> None:
        object.__setattr__(self, "c_ground", _parameter(self.c_ground, "Groundhook.c_ground"))

    def demand(self, corner: Corner, damper: SemiActiveDamper) -> Any:
        return self.c_ground * corner.wheel_velocity


@dataclass(frozen=True)
class Hybrid(DamperLaw):
    """Hybrid skyhook–groundhook (Ahmadian & Pare 2000, "A quarter-car experimental analysis of
    alternative semiactive control methods", J. Intell. Mater. Syst. Struct. 11(8)).

    ``F = gain (α σ_sky + (1 - α) σ_ground)``: ``σ_sky = -ẏ2`` where the skyhook force is
    dissipative (``ẏ2 v_rel > 0``), ``σ_ground = ẏ1`` where the groundhook force is
    (``ẏ1 v_rel < 0``), each zero elsewhere; ``α = 1`` is :class:`Skyhook`, ``α = 0``
    :class:`Groundhook` (with ``c = gain``).
    """

    gain: Any
    alpha: Any

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", _parameter(self.gain, "Hybrid.gain"))
        object.__setattr__(self, "alpha", _parameter(self.alpha, "Hybrid.alpha", upper=1.0))

    def demand(self, corner: Corner, damper: SemiActiveDamper) -> Any:
        v = corner.relative_velocity
        sky = _kept(-self.gain * corner.body_velocity, v)
        ground = _kept(self.gain * corner.wheel_velocity, v)
        return self.alpha * sky + (1.0 - self.alpha) * ground


@dataclass(frozen=True)
class ClippedOptimal(DamperLaw):
    """Clipped optimal control (Butsuen 1989, *The design of semi-active suspensions for
    automotive vehicles*, MIT thesis; Tseng & Hedrick 1994, "Semi-active control laws —
    optimal and sub-optimal", Vehicle System Dynamics 23): demand the active full-state
    force ``F = -K x`` and let the damper clip it.

    Parameters
    ----------
    gain
        ``K``, shape ``(n,)`` or a batch ``(..., n)``, acting on the first ``n`` entries of
        :attr:`Corner.state`. For the quarter car ``n = 4`` (the states of
        :func:`quarter_car.state_space`) or ``12`` (with the Wk filter states, as
        ``workbench.control.stationary.with_output_filter`` appends them). ``F`` is the
        *whole* damper force: design on :func:`quarter_car.actuated_state_space` with
        ``cs = 0`` (e.g. ``workbench.control.lqg.lqr_design(plant, weights).gain[0]``).
    """

    gain: Any

    def __post_init__(self) -> None:
        K = np.asarray(self.gain, dtype=float)
        if K.ndim < 1 or K.shape[-1] < 1 or not np.all(np.isfinite(K)):
            raise ValueError(f"ClippedOptimal.gain must be a finite array of shape (..., n), got {K.shape}")
        object.__setattr__(self, "gain", K)

    def demand(self, corner: Corner, damper: SemiActiveDamper) -> Any:
        n = self.gain.shape[-1]
        if bk.is_symbolic(corner.state):
            if self.gain.ndim != 1:
                raise ValueError("ClippedOptimal.gain must be 1-D with a CasADi state")
            x = corner.state[:n]
            return -sum(float(k) * x[i] for i, k in enumerate(self.gain))
        x = np.asarray(corner.state)
        if x.shape[-1] < n:
            raise ValueError(f"ClippedOptimal.gain has {n} entries but the state only {x.shape[-1]}")
        return -np.sum(self.gain * x[..., :n], axis=-1)


#: Names of the laws a design names (:func:`corner_laws`), in the order the docs list them.
LAW_NAMES = ("passive", "skyhook", "on_off_skyhook", "groundhook", "hybrid", "clipped_optimal")
_GAIN_LAWS = {"passive": Passive, "skyhook": Skyhook, "groundhook": Groundhook}


def corner_laws(law: str, k: int, gains: Sequence[float] = (), alpha: float | None = None,
                state_gain: Sequence[Sequence[float]] = ()) -> tuple[DamperLaw, ...]:
    """The laws of ``k`` corners named by ``law`` (:data:`LAW_NAMES`) and its parameters.

    ``gains`` (one per corner, N·s/m) is ``c`` of :class:`Passive`, ``c_sky`` of :class:`Skyhook`,
    ``c_ground`` of :class:`Groundhook` and the gain of :class:`Hybrid` (with ``alpha``);
    ``state_gain`` (one row per corner) the ``K`` of :class:`ClippedOptimal`; :class:`OnOffSkyhook`
    takes none. ``ValueError`` (one line) for an unknown law or missing or surplus parameters.
    """
    if law not in LAW_NAMES:
        raise ValueError(f"unknown semi-active law {law!r}; allowed: {', '.join(LAW_NAMES)}")
    needs = {"gains": law in (*_GAIN_LAWS, "hybrid"), "alpha": law == "hybrid",
             "state_gain": law == "clipped_optimal"}
    given = {"gains": len(gains) > 0, "alpha": alpha is not None, "state_gain": len(state_gain) > 0}
    wrong = [name for name in needs if needs[name] != given[name]]
    if wrong or (needs["gains"] and len(gains) != k) or (needs["state_gain"] and len(state_gain) != k):
        takes = ", ".join(n for n in needs if needs[n]) or "no parameters"
        raise ValueError(f"the {law} law takes {takes} (one per corner, {k})")
    if law in _GAIN_LAWS:
        return tuple(_GAIN_LAWS[law](g) for g in gains)
    if law == "hybrid":
        return tuple(Hybrid(g, alpha) for g in gains)
    if law == "clipped_optimal":
        return tuple(ClippedOptimal(row) for row in state_gain)
    return (OnOffSkyhook(),) * k


# ----------------------------------------------------------------------------- the linear car
@dataclass(frozen=True, eq=False)
class LinearCar:
    """A linear car with semi-active corners, ``ẋ = A x + B (w, u)``, ``y = C x + D (w, u)``.

    Attributes
    ----------
    A, B, C, D
        ``(..., n, n)``, ``(..., n, n_road + k)``, ``(..., p, n)``, ``(..., p, n_road + k)``: the car
        *without* its semi-active dampers (their corners undamped; any other damping stays in ``A``),
        driven by ``n_road`` road velocities (m/s) and one force ``u_i`` per corner (N, up on the body
        and down on the wheel, as :func:`quarter_car.actuated_state_space`). Leading axes: a batch of
        cars (broadcast together).
    outputs
        Names of the ``p`` output rows (SI).
    corners
        The ``k`` corner names; ``""`` for a single unnamed corner (the quarter car).
    body_velocity, wheel_velocity
        ``(..., k, n)``: rows over the state giving each corner's vertical body velocity at the damper
        and wheel velocity (m/s), the two velocities a law sees (:class:`Corner`).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    outputs: tuple[str, ...]
    corners: tuple[str, ...]
    body_velocity: np.ndarray
    wheel_velocity: np.ndarray

    def __post_init__(self) -> None:
        for name in ("A", "B", "C", "D", "body_velocity", "wheel_velocity"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.ndim < 2 or not np.all(np.isfinite(value)):
                raise ValueError(f"LinearCar.{name} must be a finite matrix (batch axes first), got shape "
                                 f"{value.shape}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "outputs", tuple(self.outputs))
        object.__setattr__(self, "corners", tuple(self.corners))
        n, k, p = self.A.shape[-1], len(self.corners), len(self.outputs)
        m = self.B.shape[-1]
        expected = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m), "body_velocity": (k, n),
                    "wheel_velocity": (k, n)}
        for name, shape in expected.items():
            if getattr(self, name).shape[-2:] != shape:
                raise ValueError(f"LinearCar.{name} must be {shape[0]}x{shape[1]} (n = {n} states, {p} "
                                 f"outputs, {k} corners), got {getattr(self, name).shape[-2:]}")
        if k < 1 or m <= k or len(set(self.corners)) != k or len(set(self.outputs)) != p:
            raise ValueError(f"LinearCar needs distinct corner and output names and at least one road input "
                             f"besides the {k} corner forces (B has {m} columns)")
        np.broadcast_shapes(*(getattr(self, name).shape[:-2] for name in expected))  # one batch

    @property
    def n_states(self) -> int:
        return int(self.A.shape[-1])

    @property
    def n_road(self) -> int:
        """Number of road-velocity inputs (the first columns of ``B``, ``D``)."""
        return int(self.B.shape[-1]) - len(self.corners)

    @property
    def shape(self) -> tuple[int, ...]:
        """The batch shape of the cars."""
        return np.broadcast_shapes(*(np.shape(m)[:-2] for m in (self.A, self.B, self.C, self.D,
                                                                  self.body_velocity, self.wheel_velocity)))

    @property
    def relative_velocity(self) -> np.ndarray:
        """``(..., k, n)``: ``v_rel = ẏ_body - ẏ_wheel`` at each corner, the damper's rate of extension."""
        return self.body_velocity - self.wheel_velocity

    @classmethod
    def from_state_space(cls, A: Any, B: Any, C: Any, D: Any, *, states: Sequence[str],
                         outputs: Sequence[str], corners: Sequence[str], wheel_states: Sequence[str],
                         damper_outputs: Sequence[str]) -> LinearCar:
        """A car of :mod:`workbench.models.sprung_body` (:func:`pitch_plane.actuated_state_space`,
        :func:`full_car.actuated_state_space`, built with zero damping at the semi-active corners).

        The wheel velocity of corner ``i`` is the state ``wheel_states[i]``; the body velocity at its
        damper is that plus the damper velocity ``ṡ_i``, the output ``damper_outputs[i]`` (a row of
        ``C`` with no feedthrough).

        Examples
        --------
        >>> from workbench.models import pitch_plane
        >>> car = LinearCar.from_state_space(
        ...     *pitch_plane.actuated_state_space(690.0, 1222.0, 1.3, 1.5, 18e3, 22e3, 0.0, 0.0, 40.0, 45.0,
        ...                                       2e5, 2e5), states=pitch_plane.STATES,
        ...     outputs=pitch_plane.OUTPUTS, corners=("front", "rear"),
        ...     wheel_states=("wheel_front_velocity", "wheel_rear_velocity"),
        ...     damper_outputs=("damper_velocity_front", "damper_velocity_rear"))
        >>> car.n_road, car.n_states
        (2, 8)
        """
        A, B, C, D = (np.asarray(m, dtype=float) for m in (A, B, C, D))
        states, outputs = tuple(states), tuple(outputs)
        for name, names, allowed in (("wheel_states", wheel_states, states),
                                     ("damper_outputs", damper_outputs, outputs)):
            unknown = [s for s in names if s not in allowed]
            if unknown or len(names) != len(corners):
                raise ValueError(f"{name} must name one of {', '.join(allowed)} per corner, got "
                                 f"{tuple(names)}")
        rows = [outputs.index(o) for o in damper_outputs]
        if np.any(D[..., rows, :] != 0):
            raise ValueError(f"damper_outputs {tuple(damper_outputs)} must be state rows (no feedthrough)")
        wheel = np.eye(A.shape[-1])[[states.index(s) for s in wheel_states]]
        return cls(A, B, C, D, outputs, tuple(corners), wheel + C[..., rows, :],
                   np.broadcast_to(wheel, C[..., rows, :].shape))


#: Outputs of :func:`quarter_car_model`: body acceleration (m/s²), suspension deflection (m), dynamic
#: tyre load (N): those of :func:`quarter_car.actuated_state_space`.
QUARTER_CAR_OUTPUTS = quarter_car.OUTPUTS


def quarter_car_model(ms: Any, mu: Any, ks: Any, kt: Any) -> LinearCar:
    """The quarter car of :func:`quarter_car.actuated_state_space` without its damper, one unnamed
    corner: body velocity ``ẏ2`` (state 3), wheel velocity ``ẏ1`` (state 2). Floats or arrays."""
    ms, mu, ks, kt = _car(ms, mu, ks, kt)
    A, B, C, D = (np.asarray(m, dtype=float) for m in quarter_car.actuated_state_space(ms, mu, ks, 0.0, kt))
    eye = np.eye(_N_CAR)
    return LinearCar(A, B, C, D, QUARTER_CAR_OUTPUTS, ("",), eye[None, 3], eye[None, 2])


def _named(base: str, corner: str) -> str:
    """The series or statistic ``base`` of one corner: ``base_corner`` (``base`` for an unnamed corner)."""
    return f"{base}_{corner}" if corner else base


# ----------------------------------------------------------------------------- simulation
@dataclass(frozen=True)
class _Linear:
    """The exact ZOH discretisation of the linear part of one batch of cars and its output rows."""

    phi: np.ndarray       # (..., m, m): car states (damping c_min at every corner), then each filter's
    gamma: np.ndarray     # (..., m, n_road + k): road velocities, then the forces beyond c_min
    out: np.ndarray       # (..., p, n): the outputs from the car states with damping c_min
    feed: np.ndarray      # (..., p, n_road + k): their feedthrough
    relative: np.ndarray  # (..., k, n)
    body: np.ndarray      # (..., k, n)
    wheel: np.ndarray     # (..., k, n)
    c_min: np.ndarray     # (..., k)
    weighted: tuple[tuple[str, str], ...]  # (output, ISO 2631-1 weighting) of each filter, in state order
    filter_rows: tuple[tuple[slice, np.ndarray], ...]  # each filter's states and output row
    rest: np.ndarray      # (..., n, n_road): the state at rest on a road of unit elevations (modes A·x = 0)
    n: int
    n_road: int
    shape: tuple[int, ...]


def _rows(x: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``rows @ x`` over the last axis of ``x`` (``(..., n)``) for rows ``(..., r, n)``, broadcast."""
    if rows.ndim == 2:
        return x @ rows.T
    return np.matmul(rows, x[..., None])[..., 0]


def _weighted(wk_outputs: Sequence[str], weighted_outputs: Sequence[tuple[str, str]]
              ) -> tuple[tuple[str, str], ...]:
    """The filters asked for: ``(output, "Wk")`` for each of ``wk_outputs``, then ``weighted_outputs``."""
    pairs = (*((o, "Wk") for o in wk_outputs), *(tuple(pair) for pair in weighted_outputs))
    bad = [pair for pair in pairs if len(pair) != 2 or pair[1] not in iso2631.WEIGHTINGS]
    if bad:
        raise ValueError(f"weighted_outputs must be (output, weighting) pairs, the weighting one of "
                         f"{', '.join(iso2631.WEIGHTINGS)}; got {bad}")
    return tuple((str(o), str(w)) for o, w in pairs)


def weighted_name(output: str, weighting: str) -> str:
    """The series (and ``<name>_rms`` statistic) of ``output`` weighted by ``weighting``: ``<output>_wk``,
    ``<output>_wd``, ..."""
    return f"{output}_{weighting.lower()}"


def _linear(car: LinearCar, c_min: np.ndarray, weighted: tuple[tuple[str, str], ...], dt: float) -> _Linear:
    """``(Φ, Γ)`` of the car with damping ``c_min`` (``(..., k)``) and the ISO 2631-1 filters in cascade."""
    unknown = [o for o, _ in weighted if o not in car.outputs]
    if unknown:
        raise ValueError(f"wk_outputs / weighted_outputs {unknown} are not outputs of the car; allowed: "
                         f"{', '.join(car.outputs)}")
    n, r, k = car.n_states, car.n_road, len(car.corners)
    shape = np.broadcast_shapes(car.shape, c_min.shape[:-1])
    filters = [tuple(np.asarray(a, dtype=float) for a in iso2631.weighting_state_space(w))
               for _, w in weighted]
    starts = np.cumsum([n, *(f[0].shape[0] for f in filters)])
    m = int(starts[-1])
    relative = car.relative_velocity
    # the damping c_min at every corner: u_i = -c_i v_rel_i in the force columns
    damped = -(c_min[..., :, None] * relative)  # (..., k, n)
    A = car.A + np.matmul(car.B[..., :, r:], damped)
    out = car.C + np.matmul(car.D[..., :, r:], damped)
    phi = np.empty(shape + (m, m))
    gamma = np.empty(shape + (m, r + k))
    A, B, out_b, D = (np.broadcast_to(a, shape + a.shape[-2:]) for a in (A, car.B, out, car.D))
    rows = [car.outputs.index(o) for o, _ in weighted]
    slices = [slice(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:], strict=True)]
    rest = np.empty(shape + (n, r))
    for idx in np.ndindex(shape):
        rest[idx] = ride.static_projector(A[idx]) @ B[idx][:, :r]
        Aa, Ba = np.zeros((m, m)), np.zeros((m, r + k))
        Aa[:n, :n], Ba[:n] = A[idx], B[idx]
        for (Af, Bf, _, _), row, s in zip(filters, rows, slices, strict=True):
            Aa[s, :n], Aa[s, s], Ba[s] = Bf @ out_b[idx][row:row + 1], Af, Bf @ D[idx][row:row + 1]
        phi[idx], gamma[idx] = ride.discretise(Aa, Ba, dt)
    if not shape:  # one car: plain matrices (the fast path of _rows and the time loop)
        phi, gamma, rest = phi.reshape(m, m), gamma.reshape(m, r + k), rest.reshape(n, r)
    return _Linear(phi, gamma, out, car.D, relative, car.body_velocity, car.wheel_velocity, c_min, weighted,
                   tuple((s, f[2][0]) for s, f in zip(slices, filters, strict=True)), rest, n, r, shape)


def _check_step(lin: _Linear, c_max: np.ndarray, dt: float) -> None:
    """Refuse a step at which the held force of the stiffest damper setting (every corner at ``c_max``)
    is unstable."""
    extra = c_max - lin.c_min
    if not np.all(np.isfinite(extra)):
        return  # c_max = inf: no frozen setting to check (the law's demand bounds the force)
    n, r = lin.n, lin.n_road
    phi = lin.phi[..., :n, :n]
    g = lin.gamma[..., :n, r:]  # (..., n, k)
    loop = phi - np.matmul(g, extra[..., :, None] * lin.relative)
    radius = np.abs(np.linalg.eigvals(loop)).max()
    # 1 + rounding: a car's own undamped rigid mode (the warp of a full car, A's zero eigenvalue) stays at 1
    if not radius < 1.0 + 1e-9:
        raise ValueError(f"dt = {dt:g} s is too large for c_max - c_min = {extra.max():g} N·s/m: the held "
                         f"damper force is unstable (spectral radius {radius:.3f}); reduce dt")


def check_step(car: LinearCar, damper: SemiActiveDamper | Sequence[SemiActiveDamper], dt: float) -> None:
    """Refuse (``ValueError``, one line) a step ``dt`` at which the held force of the stiffest setting,
    every corner at ``c_max``, is unstable: the check :func:`simulate_car` makes before it runs."""
    _, dampers = _check_law(Passive(0.0), damper, len(car.corners))
    dt = _time_step(dt)
    _check_step(_linear(car, _stacked(dampers, "c_min"), (), dt), _stacked(dampers, "c_max"), dt)


def road_seeds(seed: int, n: int) -> tuple[int, ...]:
    """``n`` road seeds derived from a run's ``seed`` (``numpy.random.SeedSequence(seed)``): the same
    ``seed`` gives the same roads, and the first ``m < n`` of them are those of ``road_seeds(seed, m)``."""
    if not (isinstance(seed, int | np.integer) and seed >= 0 and isinstance(n, int | np.integer) and n >= 1):
        raise ValueError(f"road_seeds needs a seed >= 0 and n >= 1, got {seed!r}, {n!r}")
    return tuple(int(s) for s in np.random.SeedSequence(int(seed)).generate_state(int(n)))


def _per_corner(value: Any, k: int, kind: type, what: str) -> tuple[Any, ...]:
    """One ``kind`` per corner: a single one for every corner, or a sequence of ``k``."""
    items = (value,) * k if isinstance(value, kind) else tuple(value) if isinstance(value, Sequence) else ()
    if len(items) != k or not all(isinstance(v, kind) for v in items):
        examples = " (Skyhook, Groundhook, ...)" if kind is DamperLaw else ""
        raise ValueError(f"{what} must be a {kind.__name__}{examples} or one per corner ({k}), got "
                         f"{type(value).__name__}")
    return items


def _check_law(law: Any, damper: Any,
               k: int = 1) -> tuple[tuple[DamperLaw, ...], tuple[SemiActiveDamper, ...]]:
    return _per_corner(law, k, DamperLaw, "law"), _per_corner(damper, k, SemiActiveDamper, "damper")


def _stacked(dampers: Sequence[SemiActiveDamper], key: str) -> np.ndarray:
    values = np.broadcast_arrays(*(np.asarray(getattr(d, key), dtype=float) for d in dampers))
    return np.stack(values, axis=-1)


def _steps(lin: _Linear, laws: Sequence[DamperLaw], dampers: Sequence[SemiActiveDamper],
           velocity: np.ndarray, start: np.ndarray | None = None) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Time loop: yields chunks ``(X, c)`` of states at the start of each step ``(L, *batch, m)`` and
    damper coefficients ``(L, *batch, k)``, about 32 MB each. ``velocity`` is ``(N, *batch_road,
    n_road)``, time first."""
    m, r = lin.phi.shape[-1], lin.n_road
    base = np.broadcast_shapes(lin.shape, velocity.shape[1:-1], lin.c_min.shape[:-1])
    zero = np.zeros(base + (m,))
    body, wheel = _rows(zero[..., :lin.n], lin.body), _rows(zero[..., :lin.n], lin.wheel)
    probes = [law.force(Corner(body[..., i], wheel[..., i], zero), d)[0]
              for i, (law, d) in enumerate(zip(laws, dampers, strict=True))]
    shape = np.broadcast_shapes(base, *(np.shape(p) for p in probes))
    x = np.zeros(shape + (m,))
    if start is not None:  # the car's states at the start (the filters' at rest)
        x[..., :lin.n] = start
    batched = lin.phi.ndim > 2
    phi_t = None if batched else lin.phi.T.copy()
    g_road, g_force = lin.gamma[..., :r], lin.gamma[..., r:]
    g_road_t, g_force_t = (None, None) if batched else (g_road.T.copy(), g_force.T.copy())
    n = velocity.shape[0]
    chunk = max(1, min(2048, 4_000_000 // x.size))
    for start in range(0, n, chunk):
        L = min(chunk, n - start)
        X = np.empty((L,) + x.shape)
        coefficient = np.empty((L,) + shape + (len(laws),))
        for j in range(L):
            xc = x[..., :lin.n]
            body, wheel = _rows(xc, lin.body), _rows(xc, lin.wheel)
            X[j] = x
            u = np.empty(shape + (len(laws),))
            for i, (law, d) in enumerate(zip(laws, dampers, strict=True)):
                F, c = law.force(Corner(body[..., i], wheel[..., i], x), d)
                coefficient[j, ..., i] = c
                u[..., i] = F + lin.c_min[..., i] * (body[..., i] - wheel[..., i])
            w = velocity[start + j]
            if batched:
                x = (np.matmul(lin.phi, x[..., None]) + np.matmul(g_road, w[..., None])
                     + np.matmul(g_force, u[..., None]))[..., 0]
            else:
                x = x @ phi_t + w @ g_road_t + u @ g_force_t
        yield X, coefficient


def _series(lin: _Linear, car: LinearCar, X: np.ndarray, coefficient: np.ndarray,
            velocity: np.ndarray) -> dict[str, np.ndarray]:
    """The series of a chunk (time first): every output, its weighted values for :attr:`_Linear.weighted`
    (:func:`weighted_name`), and per corner the damper force, coefficient, absorbed power and relative
    velocity (``force_<corner>``, ...)."""
    xc = X[..., :lin.n]
    v = _rows(xc, lin.relative)
    force = -coefficient * v
    extra = force + lin.c_min * v
    r = lin.n_road
    # time first: the road's batch axes are the last batch axes of X
    velocity = velocity.reshape(velocity.shape[:1] + (1,) * (X.ndim - velocity.ndim) + velocity.shape[1:])
    y = _rows(xc, lin.out) + _rows(extra, lin.feed[..., :, r:]) + _rows(velocity, lin.feed[..., :, :r])
    out = {name: y[..., i] for i, name in enumerate(car.outputs)}
    for (name, weighting), (s, row) in zip(lin.weighted, lin.filter_rows, strict=True):
        out[weighted_name(name, weighting)] = X[..., s] @ row
    for i, corner in enumerate(car.corners):
        out |= {_named("force", corner): force[..., i], _named("coefficient", corner): coefficient[..., i],
                _named("power", corner): coefficient[..., i] * v[..., i] ** 2,
                _named("relative_velocity", corner): v[..., i]}
    return out


@dataclass(frozen=True)
class CarSimulation:
    """Time series of :func:`simulate_car` at ``t = k dt``, ``k = 0 … N-1`` (batch axes lead, time last).

    Attributes
    ----------
    t
        Time (s), ``(N,)``.
    series
        Name → ``(..., N)``: every output of the car (SI), ``<output>_wk`` (ISO 2631-1 Wk weighted, of
        the ``wk_outputs``; ``<output>_wd`` ... of ``weighted_outputs``, :func:`weighted_name`), and per
        corner ``force_<corner>`` (damper force on the body, N),
        ``coefficient_<corner>`` (N·s/m), ``power_<corner>`` (absorbed power ``c v_rel²``, W, Eq. 4.1)
        and ``relative_velocity_<corner>`` (m/s); an unnamed corner drops the suffix.
    """

    t: np.ndarray
    series: dict[str, np.ndarray]


def _road_velocity(car: LinearCar, road_velocity: Any) -> np.ndarray:
    w = np.asarray(road_velocity, dtype=float)
    if w.ndim < 2 or w.shape[-1] != car.n_road or w.shape[-2] < 1 or not np.all(np.isfinite(w)):
        raise ValueError(f"road_velocity must be a finite array of shape (..., N, {car.n_road}), N >= 1, "
                         f"got {w.shape}")
    return w


def simulate_car(car: LinearCar, law: DamperLaw | Sequence[DamperLaw],
                 damper: SemiActiveDamper | Sequence[SemiActiveDamper], road_velocity: Any, dt: float, *,
                 wk_outputs: Sequence[str] = (),
                 weighted_outputs: Sequence[tuple[str, str]] = ()) -> CarSimulation:
    """A linear car with a semi-active damper at each corner, driven by road velocities held over each step.

    The linear part is the car with the damping ``c_min`` at every corner and the ISO 2631-1 Wk filter
    on each of ``wk_outputs``, discretised exactly (zero-order hold); the force beyond ``c_min``,
    ``u_i = F_i + c_min,i v_rel,i``, is held over each step, ``F_i`` from the state at its start
    (module docstring: first order in ``dt``, exact when ``c_min = c_max``).

    Parameters
    ----------
    car
        The car without its semi-active dampers (:class:`LinearCar`).
    law, damper
        One for every corner, or a sequence of one per corner (:attr:`LinearCar.corners` order).
    road_velocity
        ``(..., N, n_road)`` road velocities (m/s), constant over step ``k``; leading axes a batch (e.g.
        seeds). Starts from rest.
    dt
        Step (s).
    wk_outputs
        Outputs to weight by ISO 2631-1 Wk (series ``<output>_wk``).
    weighted_outputs
        ``(output, weighting)`` pairs, the weighting a key of :data:`iso2631.WEIGHTINGS` (series
        :func:`weighted_name`, e.g. ``<output>_wd``): the filter of :func:`iso2631.weighting_state_space`
        in cascade, discretised with the car.

    Returns
    -------
    CarSimulation
        Every batch axis of the car, the dampers, the laws' parameters and the road, broadcast, then time.

    Raises
    ------
    ValueError
        A law or damper that is not one (or one per corner), a non-finite road of the wrong shape, a bad
        ``dt`` or one at which the held force of the ``c_max`` setting is unstable, an unknown Wk output.
    """
    laws, dampers = _check_law(law, damper, len(car.corners))
    dt = _time_step(dt)
    w = _road_velocity(car, road_velocity)
    lin = _linear(car, _stacked(dampers, "c_min"), _weighted(wk_outputs, weighted_outputs), dt)
    _check_step(lin, _stacked(dampers, "c_max"), dt)
    time_first = np.moveaxis(w, -2, 0)
    chunks, done = [], 0
    for X, c in _steps(lin, laws, dampers, time_first):
        chunks.append(_series(lin, car, X, c, time_first[done:done + len(c)]))
        done += len(c)
    series = {key: np.moveaxis(np.concatenate([ch[key] for ch in chunks]), 0, -1) for key in chunks[0]}
    return CarSimulation(np.arange(w.shape[-2]) * dt, series)


@dataclass(frozen=True)
class SemiActiveSimulation:
    """Time series of :func:`simulate` at ``t = k dt``, ``k = 0 … N-1`` (batch axes lead, time last)."""

    t: np.ndarray            #: time (s), ``(N,)``
    road: np.ndarray         #: road elevation (m)
    accel: np.ndarray        #: body acceleration ``ÿ2`` (m/s²)
    accel_wk: np.ndarray     #: ISO 2631-1 Wk-weighted body acceleration (m/s²)
    travel: np.ndarray       #: suspension deflection ``y2 - y1`` (m)
    tyre_load: np.ndarray    #: dynamic tyre load ``k1 (y_b - y1)`` (N)
    force: np.ndarray        #: damper force on the body (N)
    coefficient: np.ndarray  #: damper coefficient ``c`` (N·s/m)
    power: np.ndarray        #: absorbed power ``-F v_rel = c v_rel²`` (W), Eq. 4.1
    relative_velocity: np.ndarray  #: ``v_rel = ẏ2 - ẏ1`` (m/s)


def _car(ms: Any, mu: Any, ks: Any, kt: Any) -> tuple[Any, Any, Any, Any]:
    return (_positive(ms, "ms"), _positive(mu, "mu"), _positive(ks, "ks"), _positive(kt, "kt"))


def _time_step(dt: float) -> float:
    if not (isinstance(dt, int | float) and np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite number > 0 (s), got {dt!r}")
    return float(dt)


def simulate(ms: Any, mu: Any, ks: Any, kt: Any, law: DamperLaw, damper: SemiActiveDamper,
             road_velocity: np.ndarray, dt: float) -> SemiActiveSimulation:
    """Quarter car with a semi-active damper driven by road velocity held over each step.

    :func:`simulate_car` on :func:`quarter_car_model` with the Wk filter on body acceleration.

    Parameters
    ----------
    ms, mu, ks, kt
        Sprung and unsprung mass (kg), suspension and tyre stiffness (N/m): ``m2, m1, k2,
        k1`` of Eq. 3.85. Floats or arrays (a batch of cars).
    law, damper
        The control law and the damper range. ``damper.c_min`` is the damping of the linear
        part; the force beyond it is held over each step.
    road_velocity
        ``(..., N)`` road velocity ``ẏ_b`` (m/s), constant over step ``k`` (a profile joined
        linearly); leading axes are a batch (e.g. seeds). Starts from rest.
    dt
        Step (s). The held force makes the error first order in ``dt``.

    Returns
    -------
    SemiActiveSimulation
        Every batch axis of the car, the damper, the law's parameters and the road,
        broadcast, then time.

    Raises
    ------
    ValueError
        Non-positive car parameters, a non-finite road, a bad ``dt`` or one at which the
        held force of the ``c_max`` setting is unstable.
    """
    car = quarter_car_model(ms, mu, ks, kt)
    dt = _time_step(dt)
    w = np.asarray(road_velocity, dtype=float)
    if w.ndim < 1 or w.shape[-1] < 1 or not np.all(np.isfinite(w)):
        raise ValueError(f"road_velocity must be a finite array of shape (..., N), N >= 1, got {w.shape}")
    s = simulate_car(car, law, damper, w[..., None], dt, wk_outputs=("accel",)).series
    n = w.shape[-1]
    elevation = np.concatenate([np.zeros(w.shape[:-1] + (1,)), np.cumsum(w[..., :-1] * dt, axis=-1)], axis=-1)
    return SemiActiveSimulation(np.arange(n) * dt, elevation, **{key: s[key] for key in SERIES})


def bump_response(ms: Any, mu: Any, ks: Any, kt: Any, law: DamperLaw, damper: SemiActiveDamper, *,
                  speed: float, height: float, length: float, dt: float = 1e-3, duration: float = 3.0,
                  lead: float = 0.2) -> SemiActiveSimulation:
    """Time series over a cosine bump (:func:`road.bump`) reached ``lead`` seconds after the start.

    Parameters
    ----------
    speed
        Forward speed ``V`` (m/s).
    height, length
        Bump height (m, negative for a pothole) and length along the road (m).
    dt, duration, lead
        Step, record length and the time before the bump (s).

    Returns
    -------
    SemiActiveSimulation
        ``N = round(duration / dt)`` samples; ``road`` is the bump profile at ``t = k dt``.
    """
    speed = _positive(speed, "speed")
    if not (isinstance(height, int | float) and np.isfinite(height)):
        raise ValueError(f"height must be a finite number (m; negative for a pothole), got {height!r}")
    length = _positive(length, "length")
    dt = _time_step(dt)
    duration, lead = _positive(duration, "duration"), _parameter(lead, "lead")
    n = int(round(duration / dt))
    z = road.bump(speed * (np.arange(n + 1) * dt - lead), height, length)
    return simulate(ms, mu, ks, kt, law, damper, np.diff(z) / dt, dt)


def delay_steps(delays: Sequence[float], dt: float) -> tuple[int, ...]:
    """Each delay (s, >= 0) as a whole number of steps ``dt``; ``ValueError`` (one line) if one is not."""
    out = []
    for tau in delays:
        lag = round(float(tau) / dt) if np.isfinite(tau) and tau >= 0 else -1
        if lag < 0 or abs(lag * dt - tau) > 1e-9 * max(tau, dt):
            raise ValueError(f"a road delay of {tau!r} s is not a whole number of steps dt = {dt:g} s; "
                             "choose dt dividing every delay (the rear wheel's L / V)")
        out.append(int(lag))
    return tuple(out)


def check_tracks(tracks: Sequence[int], n_road: int, track_width: float | None) -> tuple[int, ...]:
    """The track of each of ``n_road`` road inputs, 0 (left) or 1 (right); a right track needs a
    ``track_width`` (m, finite, > 0). ``ValueError`` (one line) otherwise."""
    tracks = tuple(tracks)
    if len(tracks) != n_road or not all(isinstance(t, int | np.integer) and t in (0, 1) for t in tracks):
        raise ValueError(f"tracks must give track 0 (left) or 1 (right) for each of the {n_road} road "
                         f"inputs, got {tracks!r}")
    if 1 in tracks and not (track_width is not None and np.isfinite(track_width) and track_width > 0):
        raise ValueError(f"two road tracks need a track_width (m, finite, > 0), got {track_width!r}")
    return tuple(int(t) for t in tracks)


def delayed(velocity: np.ndarray, lags: Sequence[int], periodic: bool) -> np.ndarray:
    """``(..., N)`` road velocity of the first wheel → ``(..., N, len(lags))``: input ``j`` is the same
    road ``lags[j]`` steps later, wrapped round a periodic road or zero before the start."""
    n = velocity.shape[-1]
    k = np.arange(n)
    cols = []
    for lag in lags:
        if periodic:
            cols.append(velocity[..., (k - lag) % n])
        else:
            before = np.zeros(velocity.shape[:-1] + (min(lag, n),))
            cols.append(np.concatenate([before, velocity[..., :n - lag]], axis=-1))
    return np.stack(cols, axis=-1)


# ------------------------------------------------------------------------------ random road
@dataclass(frozen=True)
class RandomRide:
    """Monte-Carlo statistics of :func:`random_ride` over seeds (the last axis of :attr:`rms`).

    Attributes
    ----------
    rms : dict
        :data:`RMS_KEYS` → ``(..., n_seeds)``: per seed, over one road period after ``settle``.
    mean, standard_error : dict
        :data:`RMS_KEYS` → ``(...)``: mean over the seeds and its standard error
        ``s / sqrt(n_seeds)`` (``s`` the sample standard deviation; NaN for one seed).
    seeds : tuple of int
        ``np.random.default_rng(seed)`` of each road (:func:`road.iso8608_profile`).
    road_class, speed, duration, dt, settle, band
        How the roads were made and the run: ISO 8608 class, m/s, road period (s), step
        (s), time run before the period that is measured (s), spatial band (cycle/m).
    """

    rms: dict[str, np.ndarray]
    mean: dict[str, np.ndarray]
    standard_error: dict[str, np.ndarray]
    seeds: tuple[int, ...]
    road_class: str
    speed: float
    duration: float
    dt: float
    settle: float
    band: tuple[float, float]


def iso8608_road_velocity(road_class: str, speed: float, seeds: Sequence[int], *, duration: float,
                          dt: float, band: tuple[float, float] = (0.01, 10.0)) -> np.ndarray:
    """Road velocity ``(n_seeds, N)`` (m/s) of periodic ISO 8608 profiles, ``N = round(duration/dt)``.

    Seed ``s`` makes the profile ``road.iso8608_profile(road_class, speed * duration,
    speed * dt, np.random.default_rng(s), band)``; the velocity of step ``k`` is
    ``(z[k+1] - z[k]) / dt`` with ``z[N] = z[0]`` (one period of a periodic road). With the
    same seed and duration, halving ``dt`` samples the same road (the DFT phases are
    drawn in frequency order), so step-halving compares like with like.
    """
    speed = _positive(speed, "speed")
    duration, dt = _positive(duration, "duration"), _time_step(dt)
    seeds = _seeds(seeds)
    if not (len(band) == 2 and 0 <= band[0] < band[1] and np.all(np.isfinite(band))):
        raise ValueError(f"band must be (low, high) spatial frequencies with 0 <= low < high, got {band!r}")
    out = []
    for s in seeds:
        _, z = road.iso8608_profile(road_class, speed * duration, speed * dt, np.random.default_rng(s), band)
        out.append(np.diff(np.append(z, z[0])) / dt)
    return np.array(out)


def two_track_road_velocity(road_class: str, speed: float, seeds: Sequence[int], *, duration: float,
                            dt: float, track_width: float, band: tuple[float, float] = (0.01, 10.0),
                            coherence: str = "isotropic") -> np.ndarray:
    """Road velocity ``(n_seeds, N, 2)`` (m/s; left, right track) of periodic two-track ISO 8608 profiles.

    Seed ``s`` makes the tracks ``road_tracks.synthesize_tracks(iso8608_road(road_class), track_width,
    speed * duration, speed * dt, np.random.default_rng(s), band, coherence)``: each track the class's
    PSD, the left/right coherency ``ρ(n)`` of ``coherence`` (:func:`road_tracks.coherency`; isotropic:
    Kamash & Robson 1978) a track width ``B`` apart. As :func:`iso8608_road_velocity`, the velocity of
    step ``k`` is ``(z[k+1] - z[k]) / dt`` with ``z[N] = z[0]``.
    """
    from workbench.models import road_tracks

    speed = _positive(speed, "speed")
    duration, dt = _positive(duration, "duration"), _time_step(dt)
    spectrum = road_tracks.iso8608_road(road_class)
    out = []
    for s in _seeds(seeds):
        t = road_tracks.synthesize_tracks(spectrum, track_width, speed * duration, speed * dt,
                                          np.random.default_rng(s), band, coherence)
        z = np.stack([t.left, t.right], axis=-1)
        out.append(np.diff(np.concatenate([z, z[:1]]), axis=0) / dt)
    return np.array(out)


def _seeds(seeds: Sequence[int]) -> tuple[int, ...]:
    seeds = tuple(seeds)
    if not seeds or not all(isinstance(s, int | np.integer) and s >= 0 for s in seeds):
        raise ValueError(f"seeds must be a non-empty sequence of non-negative integers, got {seeds!r}")
    return tuple(int(s) for s in seeds)


def random_ride_car(car: LinearCar, law: DamperLaw | Sequence[DamperLaw],
                    damper: SemiActiveDamper | Sequence[SemiActiveDamper], *, road_class: str, speed: float,
                    seeds: Sequence[int], delays: Sequence[float] | None = None,
                    tracks: Sequence[int] | None = None, track_width: float | None = None,
                    coherence: str = "isotropic", duration: float = 30.0, dt: float = 1e-3,
                    settle: float = 5.0, band: tuple[float, float] = (0.01, 10.0),
                    wk_outputs: Sequence[str] = (),
                    weighted_outputs: Sequence[tuple[str, str]] = ()) -> RandomRide:
    """RMS responses and mean damper powers of a linear car on ISO 8608 roads, with Monte-Carlo errors.

    Each seed's road (:func:`iso8608_road_velocity`; with two tracks :func:`two_track_road_velocity`)
    is periodic with period ``duration``; road input ``j`` of the car sees its track ``tracks[j]``
    ``delays[j]`` seconds later (a wheel ``x`` metres behind the first at
    ``x / V``; each delay a whole number of steps, so the rear road is exactly the front one). The
    car runs ``settle`` seconds of it (the end of the period, wrapped) and then one whole period, over
    which the statistics are taken — so the start transient is gone and every frequency line of the
    road counts exactly once. A car with modes no spring or damper restores (``A x = 0``: the full car's
    road warp) starts on them at the road's static state, ``Π B_road r(0)`` (``Π`` the projector onto
    ``A``'s null space, ``r(0)`` the elevations under the wheels at the start), so they carry the road's
    stationary warp and no offset from a start at rest; a car with none (``Π = 0``) starts at rest.

    Parameters
    ----------
    car, law, damper
        As :func:`simulate_car`.
    delays
        Per road input (s, >= 0); default all zero.
    tracks
        Per road input, its track: 0 (left) or 1 (right); default all 0 (one track). With a 1, the two
        tracks are synthesised together ``track_width`` apart (m) with the left/right ``coherence``
        (:data:`road_tracks.COHERENCE_MODELS`).
    wk_outputs
        Outputs whose ISO 2631-1 Wk-weighted RMS is wanted (``<output>_wk_rms``).
    weighted_outputs
        ``(output, weighting)`` pairs (:func:`simulate_car`): statistics ``<weighted_name>_rms``.

    Returns
    -------
    RandomRide
        Keys ``<output>_rms`` for every output of the car and ``<output>_wk_rms``, and per corner
        ``force_<corner>_rms`` (N) and ``damper_power_<corner>`` (W; an unnamed corner drops the suffix).

    Notes
    -----
    Batching: the seeds are the last batch axis; parameters (car, dampers, laws) broadcast against it,
    so candidates go on a leading axis as columns, e.g. ``Skyhook(c_sky=c[:, None])`` with ``c`` of
    shape ``(P,)`` gives statistics of shape ``(P, n_seeds)``. The synthesis of :func:`road.synthesize`
    fixes the amplitude of every frequency line and randomises only its phase, so for a *linear* car on
    one track the mean square over one period does not depend on the seed (the standard error of the
    passive car is rounding error); the spread across seeds of a semi-active car comes from its
    nonlinearity. On two tracks the right one's part independent of the left has random amplitudes too
    (:func:`road_tracks.synthesize_tracks`), so even a linear car's mean square varies by seed. The
    mean square differs from the white-velocity value by what lies outside ``speed * band`` (Hz).
    """
    laws, dampers = _check_law(law, damper, len(car.corners))
    dt = _time_step(dt)
    settle = _parameter(settle, "settle")
    seeds = _seeds(seeds)
    lags = delay_steps((0.0,) * car.n_road if delays is None else tuple(delays), dt)
    if len(lags) != car.n_road:
        raise ValueError(f"delays must give one delay per road input ({car.n_road}), got {len(lags)}")
    tracks = check_tracks((0,) * car.n_road if tracks is None else tracks, car.n_road, track_width)
    if 1 in tracks:
        w = two_track_road_velocity(road_class, speed, seeds, duration=duration, dt=dt,
                                    track_width=track_width, band=band, coherence=coherence)
    else:
        w = iso8608_road_velocity(road_class, speed, seeds, duration=duration, dt=dt, band=band)[..., None]
    n = w.shape[1]
    lead = int(round(settle / dt))
    # each input its track, delayed; the period's last `lead` steps, then the whole period
    columns = [delayed(w[..., t], (lag,), periodic=True)[..., 0] for t, lag in zip(tracks, lags, strict=True)]
    roads = np.stack(columns, axis=-1)[:, np.arange(-lead, n) % n]
    lin = _linear(car, _stacked(dampers, "c_min"), _weighted(wk_outputs, weighted_outputs), dt)
    _check_step(lin, _stacked(dampers, "c_max"), dt)
    # the elevation under each input at the start (the profiles have no mean), for the modes that never settle
    z = dt * np.concatenate([np.zeros_like(w[:, :1]), np.cumsum(w[:, :-1], axis=1)], axis=1)
    z -= z.mean(axis=1, keepdims=True)
    start = np.stack([z[:, (-lead - lag) % n, t] for t, lag in zip(tracks, lags, strict=True)], axis=-1)
    squared = (*car.outputs, *(weighted_name(*f) for f in lin.weighted),
               *(_named("force", c) for c in car.corners))
    powers = tuple(_named("power", c) for c in car.corners)
    sums: dict[str, Any] = dict.fromkeys((*squared, *powers), 0.0)
    done = 0
    time_first = np.moveaxis(roads, 1, 0)
    for X, c in _steps(lin, laws, dampers, time_first, _rows(start, lin.rest)):
        keep = slice(max(lead - done, 0), None)
        series = _series(lin, car, X[keep], c[keep], time_first[done:done + len(c)][keep])
        done += len(c)
        for key in sums:
            sums[key] = sums[key] + np.sum(series[key] if key in powers else series[key] ** 2, axis=0)
    rms = {f"{key}_rms": np.sqrt(sums[key] / n) for key in squared}
    rms |= {_named("damper_power", c): sums[p] / n for c, p in zip(car.corners, powers, strict=True)}
    count = len(seeds)
    with np.errstate(invalid="ignore", divide="ignore"):
        se = {k: np.std(v, axis=-1, ddof=1) / np.sqrt(count) if count > 1 else np.full(v.shape[:-1], np.nan)
              for k, v in rms.items()}
    return RandomRide(rms, {k: np.mean(v, axis=-1) for k, v in rms.items()}, se, seeds, str(road_class),
                      float(speed), float(duration), dt, float(settle), (float(band[0]), float(band[1])))


def random_ride(ms: Any, mu: Any, ks: Any, kt: Any, law: DamperLaw, damper: SemiActiveDamper, *,
                road_class: str, speed: float, seeds: Sequence[int], duration: float = 30.0,
                dt: float = 1e-3, settle: float = 5.0,
                band: tuple[float, float] = (0.01, 10.0)) -> RandomRide:
    """RMS ride responses and mean damper power of the quarter car on ISO 8608 roads, with Monte-Carlo
    errors: :func:`random_ride_car` on :func:`quarter_car_model` with the Wk filter on body acceleration.

    Returns
    -------
    RandomRide
        Per-seed values, mean and standard error of :data:`RMS_KEYS` (m/s², m/s², m, N, N, W).
    """
    car = quarter_car_model(ms, mu, ks, kt)
    return random_ride_car(car, law, damper, road_class=road_class, speed=speed, seeds=seeds,
                           duration=duration, dt=dt, settle=settle, band=band, wk_outputs=("accel",))
