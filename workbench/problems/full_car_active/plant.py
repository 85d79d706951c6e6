"""Plants of the active full car: the 7-DOF car with one actuator per corner (book Sec. 3.3.4).

The car is :func:`workbench.models.full_car.actuated_state_space` (Eq. 3.100–3.106, rear roll signs
corrected, anti-roll bars; an actuator force ``F_i`` per corner, up on the body and down on the wheel,
:data:`full_car.CORNERS` order FL, FR, RL, RR); nothing here retypes its equations. Around it:

- the **road warp**. ``A`` of the car has one eigenvalue at exactly 0: the road warp (front minus rear
  road roll) that a rigid body on four springs cannot follow. Its left null vector ``l`` lives on the
  travels and tyre deflections (``lᵀ B_F = 0``: the forces cannot move it) and its right null vector
  ``p`` is the static deflection shape of a warped road; neither depends on the masses or inertias. With
  ``lᵀ p = 1`` the coordinates ``ξ = lᵀ x`` and ``x_r = x − p ξ`` (the state without its warp share,
  one tyre deflection dropped: :data:`REDUCED_STATES`) split the car exactly into
  ``ẋ_r = A_r x_r + B_r u`` (14 states, Hurwitz for a damped car; ``ξ`` does not enter) and
  ``ξ = lᵀ B_road r``, the road's warp displacement, which reaches the outputs through ``C p``
  (:func:`reduced_car`). The design plants use this form: a controller cannot stabilise the warp
  integrator, so a plant with it has no H∞, H2 or μ design.
- the **road** (:func:`road_model`): the front left and right road velocities as the in-phase and
  anti-phase parts ``v_m = (ṙ_L + ṙ_R) / 2`` and ``v_h = (ṙ_L − ṙ_R) / 2`` of two unit white noises,
  ``v_m = √(q/2) (s + √2 ω_c)/(s + ω_c) w_m`` and ``v_h = √(q/2) s/(s + ω_c) w_h``, with ``q`` the
  two-sided intensity of one track's velocity. The track PSDs are then exactly ``q`` and the left/right
  coherency is ``ρ̂(ω) = ω_c² / (ω² + ω_c²)``: a first-order shaping of the isotropic coherency
  ``ρ = x K₁(x)`` (:func:`workbench.models.road_tracks.coherency`) that matches it at its half value
  (``ω_c = 2π V n_½``, ``ρ(n_½) = 1/2``; :func:`coherence_cutoff`). The anti-phase part is a high-pass,
  so the half difference of the elevations ``r_h = √(q/2) w_h / (s + ω_c)`` is a stable state and so
  is the warp ``ξ``. The rear wheels see the front ones' road ``τ = L / V`` later (the rear wheels run in
  the front wheels' tracks): the two white inputs pass through ``[n/n]`` Padé approximants
  (:func:`workbench.models.spectral.pade_delay`, order :data:`PADE_ORDER`) into copies of the two
  filters. At ``L = 2.814 m``, ``V = 20 m/s`` the order-6 approximant is within 2.9e-5 of ``e^{-jωτ}``
  up to 5 Hz and 6.4e-2 at 10 Hz (order 4: 1.4e-2, 0.93; order 8: 1.5e-8, 7.9e-4).
- the **performance** outputs ``e`` (:data:`PERFORMANCE`): heave, pitch and roll acceleration through
  shaping weights, the four travels over the travel limit, the four dynamic tyre loads over the static
  corner loads and the four forces through ``W_u / F_max``;
- the **measurements** ``y`` (:data:`MEASUREMENT_NAMES`, a spec chooses a subset in its order), each
  with white sensor noise of its own size.

The **uncertain plant** pulls the sprung mass, the pitch and the roll inertia out as real scalar blocks
``m_s (1 + s_m δ_m)``, ``I_y (1 + s_y δ_y)``, ``I_x (1 + s_x δ_x)``, ``|δ| ≤ 1``: the body's equations
are ``m_s z̈ = F``, ``I_y θ̈ = M_y``, ``I_x φ̈ = M_x`` (the body's mass matrix is diagonal at the CoG),
so the perturbation is the extra heave force ``−m_s s_m δ_m z̈`` and the pitch and roll moments
``−I_y s_y δ_y θ̈``, ``−I_x s_x δ_x φ̈`` on the body. The LFT core (:func:`car_lft`) has
``z_Δ = (z̈, θ̈, φ̈)`` as Δ outputs and ``w_Δ`` the extra force and moments, and ``D11 = −diag(s)``;
closing ``w_Δ = δ z_Δ`` gives ``m_s (1 + s_m δ_m) z̈ = F`` exactly. ``l`` and ``p`` do not depend on
the inertias, so the reduced form holds for every ``δ``.

The controller is ``u = K y`` (positive feedback, :func:`workbench.control.hinf.lower_lft`).
Signs: ISO 8855, heave up, pitch nose-down and roll left-side-up positive (:mod:`workbench.models.full_car`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import control
import numpy as np

from workbench.control.stationary import LinearPlant
from workbench.control.uncertainty import UncertainBlock, UncertainPlant, UncertaintyStructure
from workbench.control.weights import named_block, weight_of
from workbench.models import full_car, road_tracks
from workbench.models.spectral import PADE_MAX_ORDER, pade_delay

__all__ = ["CONTROLS", "EXOGENOUS", "INERTIA_BLOCKS", "MEASUREMENT_NAMES", "PADE_ORDER", "PERFORMANCE",
           "REDUCED_STATES", "ROAD_OUTPUTS", "FullCarWeights", "RoadModel", "WarpSplit", "car_lft",
           "coherence_cutoff", "generalised_plant", "perturbed", "physical_plant", "reduced_car",
           "road_model", "road_plant", "stochastic_plant", "uncertain_plant", "warp_split"]

CORNERS = full_car.CORNERS
#: The controls ``u``: the actuator forces (N) at the four corners.
CONTROLS = tuple(f"force_{c}" for c in CORNERS)
_TRAVELS = tuple(f"travel_{c}" for c in CORNERS)
_TYRES = tuple(f"tyre_load_{c}" for c in CORNERS)
_EFFORTS = tuple(f"effort_{c}" for c in CORNERS)
#: Performance outputs (physical units): m/s², rad/s², rad/s², m (×4), N (×4), N (×4).
PERFORMANCE = ("heave_accel", "pitch_accel", "roll_accel", *_TRAVELS, *_TYRES, *_EFFORTS)
#: Signals a controller may measure (m, m/s, rad/s, m/s², rad/s²).
MEASUREMENT_NAMES = (*_TRAVELS, "heave_velocity", "pitch_rate", "roll_rate", "heave_accel", "pitch_accel",
                     "roll_accel")
#: Exogenous inputs besides the sensor noises: the in-phase and anti-phase front road velocities (unit
#: white noises; module docstring).
EXOGENOUS = ("road_in_phase", "road_anti_phase")
#: The real uncertainty blocks: relative perturbations of the sprung mass, pitch and roll inertia.
INERTIA_BLOCKS = ("sprung_mass", "pitch_inertia", "roll_inertia")
#: Padé order of the wheelbase delay in the LTI plants (module docstring).
PADE_ORDER = 6
#: The tyre deflection the reduced form drops (its value follows from the others and ``ξ``).
_DROPPED = "tyre_deflection_RR"
#: States of :func:`reduced_car`: :data:`full_car.STATES` without :data:`_DROPPED`, each less its share
#: ``p_i ξ`` of the warp shape.
REDUCED_STATES = tuple(f"{s}_unwarped" if not s.startswith(("heave", "pitch", "roll", "wheel")) else s
                       for s in full_car.STATES if s != _DROPPED)
_ROAD = full_car.INPUTS
_DELTA_IN = ("extra_heave_force", "extra_pitch_moment", "extra_roll_moment")  # w_Δ (per unit −m s N ...)
_DELTA_OUT = ("mass_heave_accel", "inertia_pitch_accel", "inertia_roll_accel")  # z_Δ: z̈, θ̈, φ̈
_RATES = ("heave_velocity", "pitch_rate", "roll_rate")
#: Outputs of :func:`car_lft` after the Δ outputs: the car's, then its body rates.
CAR_OUTPUTS = (*full_car.OUTPUTS, *_RATES)


def _check_spreads(spreads: Sequence[float]) -> tuple[float, float, float]:
    if len(spreads) != len(INERTIA_BLOCKS):
        raise ValueError(f"spreads must be {len(INERTIA_BLOCKS)} numbers ({', '.join(INERTIA_BLOCKS)})")
    for name, value in zip(INERTIA_BLOCKS, spreads, strict=True):
        if not (np.isfinite(value) and 0 <= value < 1):
            raise ValueError(f"spread of {name} = {value!r} must be finite and in [0, 1) (the mass stays "
                             "positive)")
    return tuple(float(v) for v in spreads)


def car_lft(car: full_car.FullCarParams, spreads: Sequence[float] = (0.2, 0.2, 0.2)) -> control.StateSpace:
    """The car with its sprung mass, pitch and roll inertia pulled out: the LFT core (module docstring).

    Returns
    -------
    control.StateSpace
        Inputs ``(extra_heave_force, extra_pitch_moment, extra_roll_moment, *full_car.ACTUATED_INPUTS)``,
        outputs ``(mass_heave_accel, inertia_pitch_accel, inertia_roll_accel, *CAR_OUTPUTS)``, states
        :data:`full_car.STATES`. ``F_u(core, diag(δ))`` is the car at ``m_s (1 + s_m δ_m)``,
        ``I_y (1 + s_y δ_y)``, ``I_x (1 + s_x δ_x)``.
    """
    spreads = _check_spreads(spreads)
    A, B, C, D = (np.asarray(m, dtype=float) for m in full_car.actuated_state_space(car))
    s, o = full_car.STATES.index, full_car.OUTPUTS.index
    L = car.a + car.b
    # a unit heave force at the CoG, pitch moment and roll moment on the body alone: actuator combinations
    # whose other two body resultants vanish, their wheel rows (the reactions) dropped
    combos = np.array([[car.b / (2 * L), car.b / (2 * L), car.a / (2 * L), car.a / (2 * L)],
                       [-1 / (2 * L), -1 / (2 * L), 1 / (2 * L), 1 / (2 * L)],
                       [1 / (4 * car.tf), -1 / (4 * car.tf), 1 / (4 * car.tr), -1 / (4 * car.tr)]]).T
    forces = slice(len(full_car.INPUTS), len(full_car.ACTUATED_INPUTS))
    Bb, Db = B[:, forces] @ combos, D[:, forces] @ combos
    Bb[[s(f"wheel_velocity_{c}") for c in CORNERS]] = 0.0
    scale = -np.array([spreads[0] * car.ms, spreads[1] * car.iy, spreads[2] * car.ix])
    Bw, Dw = Bb * scale, Db * scale
    rows = [o("heave_accel"), o("pitch_accel"), o("roll_accel")]
    Cs = np.eye(len(full_car.STATES))[[s(r) for r in _RATES]]
    n_in = len(full_car.ACTUATED_INPUTS)
    Cfull = np.vstack([C[rows], C, Cs])
    Dfull = np.vstack([np.hstack([Dw[rows], D[rows]]), np.hstack([Dw, D]), np.zeros((3, 3 + n_in))])
    return control.ss(A, np.hstack([Bw, B]), Cfull, Dfull, inputs=[*_DELTA_IN, *full_car.ACTUATED_INPUTS],
                      outputs=[*_DELTA_OUT, *CAR_OUTPUTS], states=list(full_car.STATES))


@dataclass(frozen=True)
class WarpSplit:
    """The warp coordinates of the car (module docstring): ``ξ = l·x``, ``x = Q x_r + p ξ``,
    ``x_r = R x``; ``warp_input`` is ``lᵀ B_road`` (per wheel: ``ξ = warp_input · r``)."""

    left: np.ndarray
    right: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    warp_input: np.ndarray


def warp_split(car: full_car.FullCarParams) -> WarpSplit:
    """``l``, ``p`` (``A p = 0``, ``lᵀ A = 0``, ``lᵀ p = 1``) and the reduced coordinates of ``car``."""
    A, B, _, _ = (np.asarray(m, dtype=float) for m in full_car.actuated_state_space(car))
    u, sv, vt = np.linalg.svd(A)
    left, right = u[:, -1], vt[-1]
    if sv[-1] > 1e-9 * sv[0] or sv[-2] < 1e-6 * sv[0]:
        raise ValueError("the full car's A must have exactly one zero eigenvalue (the road warp)")
    right = right / (left @ right)
    n, k = A.shape[0], full_car.STATES.index(_DROPPED)
    keep = [i for i in range(n) if i != k]
    Q = np.eye(n)[:, keep]
    Q[k] = -left[keep] / left[k]  # lᵀ Q = 0: x_k follows from the other states and ξ
    R = np.eye(n)[keep] @ (np.eye(n) - np.outer(right, left))
    return WarpSplit(left, right, Q, R, left @ B[:, :len(full_car.INPUTS)])


def reduced_car(core: control.StateSpace, split: WarpSplit) -> control.StateSpace:
    """A system with the states :data:`full_car.STATES` (:func:`car_lft`, or the car alone) in the reduced
    coordinates: states :data:`REDUCED_STATES`, the same inputs plus ``road_warp`` (``ξ``, m-weighted
    warp displacement, entering the outputs only, through ``C p``) before them."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (core.A, core.B, core.C, core.D))
    return control.ss(split.R @ A @ split.Q, np.hstack([np.zeros((len(REDUCED_STATES), 1)), split.R @ B]),
                      C @ split.Q, np.hstack([C @ split.right[:, None], D]),
                      inputs=["road_warp", *core.input_labels], outputs=list(core.output_labels),
                      states=list(REDUCED_STATES))


def coherence_cutoff(road: road_tracks.RoadSpectrum, track_width: float, speed: float) -> float:
    """``ω_c = 2π V n_½`` (rad/s) with ``ρ(n_½) = 1/2`` of the isotropic coherency (module docstring)."""
    from scipy.optimize import brentq

    n_half = brentq(lambda n: road_tracks.coherency(road, n, track_width)[()] - 0.5, 1e-6 / track_width,
                    10.0 / track_width, xtol=1e-14)
    return 2 * np.pi * speed * n_half


@dataclass(frozen=True)
class RoadModel:
    """The design plants' road (module docstring): ``q`` (m²/s³, two-sided intensity of one track's
    velocity), ``ω_c`` (rad/s), the delay ``τ`` (s) and its Padé order."""

    intensity: float
    cutoff: float
    delay: float
    pade_order: int = PADE_ORDER

    def __post_init__(self) -> None:
        for name in ("intensity", "cutoff", "delay"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"road {name} = {value!r} must be finite and > 0")
        order = self.pade_order
        if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= PADE_MAX_ORDER:
            raise ValueError(f"pade_order must be an integer 1..{PADE_MAX_ORDER}, got {order!r}")

    def coherency(self, omega: np.ndarray) -> np.ndarray:
        """``ρ̂(ω) = ω_c² / (ω² + ω_c²)``, the design plants' left/right coherency."""
        return self.cutoff**2 / (np.asarray(omega, dtype=float) ** 2 + self.cutoff**2)


#: Outputs of :func:`road_model`: the four road velocities (m/s) and the warp ``ξ``.
ROAD_OUTPUTS = (*_ROAD, "road_warp")


def road_model(road: RoadModel, split: WarpSplit) -> control.StateSpace:
    """The white inputs :data:`EXOGENOUS` → the four road velocities and the warp ``ξ`` (module docstring).

    States: the front in-phase filter, the front half-difference elevation ``r_h``, the two Padé
    delays, then the rear copies of the two filters.
    """
    g, wc = np.sqrt(road.intensity / 2), road.cutoff

    def filters(w_mean: str, w_half: str, axle: str) -> control.StateSpace:
        # v_m = g (s + √2 ω_c)/(s + ω_c) w_m;  r_h = g w_h / (s + ω_c), v_h = ṙ_h
        return control.ss(np.diag([-wc, -wc]), np.diag([1.0, g]), [[g * (np.sqrt(2) - 1) * wc, 0.0],
                                                                    [0.0, -wc], [0.0, 1.0]],
                          [[g, 0.0], [0.0, g], [0.0, 0.0]], inputs=[w_mean, w_half],
                          outputs=[f"v_mean_{axle}", f"v_half_{axle}", f"r_half_{axle}"],
                          states=[f"in_phase_{axle}", f"half_difference_{axle}"])

    n = road.pade_order
    parts = [filters(*EXOGENOUS, "front"), filters("in_phase_delayed", "anti_phase_delayed", "rear")]
    for w, out in zip(EXOGENOUS, ("in_phase_delayed", "anti_phase_delayed"), strict=True):
        Ap, Bp, Cp, Dp = pade_delay(road.delay, n)
        parts.append(control.ss(Ap, Bp, Cp, Dp, inputs=[w], outputs=[out],
                                states=[f"pade_{w}_{k}" for k in range(n)]))
    b = split.warp_input  # ξ = Σ b_i r_i; the in-phase part cancels, b_FL + b_FR = b_RL + b_RR = 0
    parts += [control.summing_junction(["v_mean_front", "v_half_front"], _ROAD[0]),
              control.summing_junction(["v_mean_front", "-v_half_front"], _ROAD[1]),
              control.summing_junction(["v_mean_rear", "v_half_rear"], _ROAD[2]),
              control.summing_junction(["v_mean_rear", "-v_half_rear"], _ROAD[3]),
              control.ss([], [], [], [[b[0] - b[1], b[2] - b[3]]], inputs=["r_half_front", "r_half_rear"],
                         outputs=["road_warp"])]
    sys = control.interconnect(parts, inplist=list(EXOGENOUS), outlist=list(ROAD_OUTPUTS), check_unused=False)
    return control.ss(sys.A, sys.B, sys.C, sys.D, inputs=list(EXOGENOUS), outputs=list(ROAD_OUTPUTS))


@dataclass(frozen=True)
class FullCarWeights:
    """The design weights (python-control transfer functions, proper and stable) and noise sizes.

    Attributes
    ----------
    heave, pitch, roll
        ``W_h`` per m/s² of heave, ``W_θ`` and ``W_φ`` per rad/s² of pitch and roll acceleration.
    travel_limit
        ``s_max`` (m): the travels' weight is ``1 / s_max``.
    tyre_loads
        ``(F_f0, F_r0)`` (N): the static front and rear corner loads; the dynamic tyre loads' weights
        are ``1 / F_0``.
    effort
        ``W_u`` per N of actuator force (the shape over the force limit ``F_max``).
    noise
        Size of the white sensor noise on each measurement (SI units of the measurement; H∞: gain of
        the unit noise input, H2/LQG: standard deviation of unit-intensity noise).
    """

    heave: control.TransferFunction
    pitch: control.TransferFunction
    roll: control.TransferFunction
    travel_limit: float
    tyre_loads: tuple[float, float]
    effort: control.TransferFunction
    noise: Mapping[str, float]

    @classmethod
    def from_texts(cls, heave: str, pitch: str, roll: str, effort_shape: str, travel_limit: float,
                   tyre_loads: tuple[float, float], max_force: float,
                   noise: Mapping[str, float]) -> FullCarWeights:
        """The weights a spec states: ``W_u = effort_shape / F_max``.

        Raises ``ValueError`` (one line) for a weight that is not a proper, stable rational function of
        ``s``, an unknown measurement, or a limit or noise that is not finite and > 0.
        """
        for name, value in (("travel_limit", travel_limit), ("tyre_load_front", tyre_loads[0]),
                            ("tyre_load_rear", tyre_loads[1]), ("max_force", max_force), *noise.items()):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0")
        unknown = [n for n in noise if n not in MEASUREMENT_NAMES]
        if unknown or not noise:
            raise ValueError(f"unknown measurement {', '.join(unknown) or '(none given)'}; allowed: "
                             f"{', '.join(MEASUREMENT_NAMES)}")
        return cls(heave=weight_of(heave, "heave_weight"), pitch=weight_of(pitch, "pitch_weight"),
                   roll=weight_of(roll, "roll_weight"), travel_limit=float(travel_limit),
                   tyre_loads=(float(tyre_loads[0]), float(tyre_loads[1])),
                   effort=weight_of(effort_shape, "effort_weight") / float(max_force),
                   noise={k: float(v) for k, v in noise.items()})

    @property
    def measurements(self) -> tuple[str, ...]:
        return tuple(self.noise)

    def performance(self) -> tuple[float | control.TransferFunction, ...]:
        """The weight of each output of :data:`PERFORMANCE`, in order."""
        front, rear = self.tyre_loads
        return (self.heave, self.pitch, self.roll, *(1 / self.travel_limit,) * 4, 1 / front, 1 / front,
                1 / rear, 1 / rear, *(self.effort,) * 4)


def _noise_inputs(weights: FullCarWeights) -> tuple[str, ...]:
    return tuple(f"noise_{m}" for m in weights.measurements)


def _measured(weights: FullCarWeights) -> tuple[str, ...]:
    return tuple(f"measured_{m}" for m in weights.measurements)


def physical_plant(car: full_car.FullCarParams, road: RoadModel, weights: FullCarWeights,
                   spreads: Sequence[float] = (0.2, 0.2, 0.2)) -> control.StateSpace:
    """The loop's open plant in physical units with the Δ channels, the road model and the Padé delays.

    Inputs ``(w_Δ..., road_in_phase, road_anti_phase, noise_<m>..., force_<c>...)``; outputs
    ``(z_Δ..., *PERFORMANCE, seat_accel_z, seat_accel_x, seat_accel_y, measured_<m>...)``: the unweighted
    performance signals (``effort_*`` the forces, ``tyre_load_*`` the dynamic tyre loads), the seat
    accelerations and the noisy measurements. States: the reduced car's, then the road model's.
    """
    split = warp_split(car)
    parts = [reduced_car(car_lft(car, spreads), split), road_model(road, split),
             *(named_block(1.0, u, e) for u, e in zip(CONTROLS, _EFFORTS, strict=True))]
    for m, n, y in zip(weights.measurements, _noise_inputs(weights), _measured(weights), strict=True):
        parts += [named_block(weights.noise[m], n, f"n_{m}"), control.summing_junction([m, f"n_{m}"], y)]
    inputs = [*_DELTA_IN, *EXOGENOUS, *_noise_inputs(weights), *CONTROLS]
    outputs = [*_DELTA_OUT, *PERFORMANCE, *_SEAT, *_measured(weights)]
    sys = control.interconnect(parts, inplist=inputs, outlist=outputs, check_unused=False)
    return control.ss(sys.A, sys.B, sys.C, sys.D, inputs=inputs, outputs=outputs)


_SEAT = ("seat_accel_z", "seat_accel_x", "seat_accel_y")


def uncertain_plant(car: full_car.FullCarParams, road: RoadModel, weights: FullCarWeights,
                    spreads: Sequence[float] = (0.2, 0.2, 0.2)) -> UncertainPlant:
    """The weighted generalised plant with the three inertia blocks pulled out (module docstring).

    Inputs ``(w_Δ, d, u)`` = ``(extra_heave_force, extra_pitch_moment, extra_roll_moment, road_in_phase,
    road_anti_phase, noise_<m>..., pad_k..., force_<c>...)``, outputs ``(z_Δ, e, y)`` =
    ``(mass_heave_accel, inertia_pitch_accel, inertia_roll_accel, weighted_<PERFORMANCE>...,
    <measurements>...)``. The performance block is square (``len(PERFORMANCE)``): ``d`` is padded with
    zero inputs ``pad_k``.
    """
    phys = physical_plant(car, road, weights, spreads)
    raw = [f"raw_{p}" for p in PERFORMANCE]
    meas = list(weights.measurements)
    n_pad = len(PERFORMANCE) - len(EXOGENOUS) - len(meas)
    if n_pad < 0:
        raise ValueError(f"at most {len(PERFORMANCE) - len(EXOGENOUS)} measurements (the performance block "
                         f"is {len(PERFORMANCE)} square), got {len(meas)}")
    phys = control.ss(phys.A, phys.B, phys.C, phys.D, inputs=phys.input_labels,
                      outputs=[*_DELTA_OUT, *raw, *_SEAT, *meas])
    weighted = [f"weighted_{p}" for p in PERFORMANCE]
    parts = [phys, *(named_block(w, r, e)
                     for w, r, e in zip(weights.performance(), raw, weighted, strict=True))]
    inputs = list(phys.input_labels)
    outputs = [*_DELTA_OUT, *weighted, *meas]
    sys = control.interconnect(parts, inplist=inputs, outlist=outputs, check_unused=False)
    nd = len(_DELTA_IN) + len(EXOGENOUS) + len(meas)
    B = np.hstack([sys.B[:, :nd], np.zeros((sys.nstates, n_pad)), sys.B[:, nd:]])
    D = np.hstack([sys.D[:, :nd], np.zeros((sys.noutputs, n_pad)), sys.D[:, nd:]])
    pads = [f"pad_{k}" for k in range(n_pad)]
    plant = control.ss(sys.A, B, sys.C, D, inputs=[*inputs[:nd], *pads, *CONTROLS], outputs=outputs)
    structure = UncertaintyStructure(tuple(UncertainBlock(name, 1, "real") for name in INERTIA_BLOCKS),
                                     n_perf=len(PERFORMANCE))
    return UncertainPlant(plant, structure, nmeas=len(meas), ncon=len(CONTROLS))


def generalised_plant(car: full_car.FullCarParams, road: RoadModel,
                      weights: FullCarWeights) -> control.StateSpace:
    """The nominal weighted plant ``P`` for H∞: :func:`uncertain_plant` without its Δ channels and pads.

    Inputs ``(road_in_phase, road_anti_phase, noise_<m>..., force_<c>...)``, outputs
    ``(weighted_<PERFORMANCE>..., <measurements>...)``.
    """
    full = uncertain_plant(car, road, weights, (0.0, 0.0, 0.0)).plant
    cols = [k for k, n in enumerate(full.input_labels) if n not in _DELTA_IN and not n.startswith("pad_")]
    n = len(INERTIA_BLOCKS)
    return control.ss(full.A, full.B[:, cols], full.C[n:], full.D[n:][:, cols],
                      inputs=[full.input_labels[k] for k in cols], outputs=full.output_labels[n:])


#: Outputs of :func:`stochastic_plant` and :func:`road_plant` (physical units; ``tyre_load_*`` dynamic, N).
STOCHASTIC_OUTPUTS = (*PERFORMANCE, *_SEAT)


def stochastic_plant(car: full_car.FullCarParams, road: RoadModel, weights: FullCarWeights) -> LinearPlant:
    """The loop driven by the two white road inputs (unit intensity), for LQG.

    Performance outputs :data:`STOCHASTIC_OUTPUTS`, the spec's measurements with white sensor noise of
    intensity ``diag(n²)`` (read by a Kalman filter only).
    """
    phys = physical_plant(car, road, weights, (0.0, 0.0, 0.0))
    cols = {name: k for k, name in enumerate(phys.input_labels)}
    rows = {name: k for k, name in enumerate(phys.output_labels)}
    z = [rows[n] for n in STOCHASTIC_OUTPUTS]
    y = [rows[n] for n in _measured(weights)]
    w, u = [cols[n] for n in EXOGENOUS], [cols[n] for n in CONTROLS]
    A, B, C, D = (np.asarray(m, dtype=float) for m in (phys.A, phys.B, phys.C, phys.D))
    return LinearPlant(A=A, Bw=B[:, w], Bu=B[:, u], Cz=C[z], Dzu=D[np.ix_(z, u)], Cy=C[y],
                       Dyu=D[np.ix_(y, u)], outputs=STOCHASTIC_OUTPUTS, measurements=weights.measurements,
                       controls=CONTROLS,
                       sensor_noise=np.diag([weights.noise[m] ** 2 for m in weights.measurements]))


def perturbed(car: full_car.FullCarParams, deltas: Sequence[float],
              spreads: Sequence[float] = (0.2, 0.2, 0.2)) -> full_car.FullCarParams:
    """The car at ``m_s (1 + s_m δ_m)``, ``I_y (1 + s_y δ_y)``, ``I_x (1 + s_x δ_x)``."""
    (dm, dy, dx), (sm, sy, sx) = deltas, _check_spreads(spreads)
    return replace(car, ms=car.ms * (1 + sm * dm), iy=car.iy * (1 + sy * dy), ix=car.ix * (1 + sx * dx))


def road_plant(car: full_car.FullCarParams, measurements: Sequence[str],
               reduced: bool = False) -> LinearPlant:
    """The car alone driven by the four road velocities (no road model, no delay, no noise).

    With ``reduced = False`` (the exact statistics on the fixed grid and the time simulations): states
    :data:`full_car.STATES` (the warp integrator included), inputs ``w`` = :data:`full_car.INPUTS` (m/s).
    With ``reduced = True``: states :data:`REDUCED_STATES`, inputs ``(road_warp, *full_car.INPUTS)``
    (:func:`reduced_car`; its closed loop's poles are the loop's, the warp integrator left out).
    Controls :data:`CONTROLS`, outputs :data:`STOCHASTIC_OUTPUTS`, measurements ``measurements``.
    """
    unknown = [m for m in measurements if m not in MEASUREMENT_NAMES]
    if unknown or not measurements:
        raise ValueError(f"unknown measurement {', '.join(unknown) or '(none given)'}; allowed: "
                         f"{', '.join(MEASUREMENT_NAMES)}")
    core = car_lft(car, (0.0, 0.0, 0.0))
    if reduced:
        core = reduced_car(core, warp_split(car))
    rows = {name: k for k, name in enumerate(core.output_labels)}
    cols = {name: k for k, name in enumerate(core.input_labels)}
    A, B, C, D = (np.asarray(m, dtype=float) for m in (core.A, core.B, core.C, core.D))
    w = [cols[n] for n in (("road_warp",) if reduced else ()) + _ROAD]
    u = [cols[n] for n in CONTROLS]
    Cz = np.vstack([C[rows[n]] if n not in _EFFORTS else np.zeros(A.shape[0]) for n in STOCHASTIC_OUTPUTS])
    Dzu = np.vstack([D[rows[n], u] if n not in _EFFORTS else np.eye(4)[_EFFORTS.index(n)]
                     for n in STOCHASTIC_OUTPUTS])
    y = [rows[m] for m in measurements]
    return LinearPlant(A=A, Bw=B[:, w], Bu=B[:, u], Cz=Cz, Dzu=Dzu, Cy=C[y], Dyu=D[np.ix_(y, u)],
                       outputs=STOCHASTIC_OUTPUTS, measurements=tuple(measurements), controls=CONTROLS)
