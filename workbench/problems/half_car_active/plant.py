"""Plants of the active half car: the pitch-plane car with one actuator per axle (book Sec. 3.3.2).

The car is :func:`workbench.models.pitch_plane.actuated_state_space` (Eq. 3.92–3.95 with an actuator
force ``F_f``, ``F_r`` per axle, up on the body and down on the wheel); nothing here retypes its
equations. Around it:

- the **road**: the front wheel's road velocity is white noise, ``ẏ_f = √q w_road`` with ``q`` the
  two-sided intensity (half the one-sided ISO 8608 velocity PSD at the spec's speed, so a unit-intensity
  ``w_road`` is the road class); the rear wheel sees the same road ``τ = L / V`` later. The LTI plants
  replace ``e^{-sτ}`` by its ``[n/n]`` Padé approximant (:func:`workbench.models.spectral.pade_delay`,
  order :data:`PADE_ORDER` by default: at ``L = 2.8 m``, ``V = 20 m/s`` its error
  ``|R(jω) − e^{-jωτ}|`` is below 1e-3 up to 10 Hz, the band the weights act in;
  ``tests/problems/half_car_active/test_plant.py`` measures it);
- the **performance** outputs ``e = (W_h z̈, W_θ θ̈, s_f / s_max, s_r / s_max, F_tf / F_f0,
  F_tr / F_r0, W_u F_f / F_max, W_u F_r / F_max)``: heave and pitch acceleration through shaping
  weights, travels over the travel limit, dynamic tyre loads over the static axle loads and the
  actuator forces over the force limit (:data:`PERFORMANCE`);
- the **measurements** ``y`` (:data:`MEASUREMENT_NAMES`, a spec chooses a subset in its order), each
  with white sensor noise of its own size.

The **uncertain plant** pulls the sprung mass and the pitch inertia out as real scalar blocks,
``m_s (1 + s_m δ_m)`` and ``I_y (1 + s_I δ_I)``, ``|δ| ≤ 1``. The body's equations are
``m_s z̈ = F`` and ``I_y θ̈ = M`` (the body's mass matrix is diagonal at the CoG), so the perturbation is
the extra heave force ``−m_s s_m δ_m z̈`` and pitch moment ``−I_y s_I δ_I θ̈`` on the body: the LFT core
(:func:`car_lft`) has ``z_Δ = (z̈, θ̈)`` as Δ outputs and ``w_Δ`` as the extra force and moment
(``−m_s s_m`` and ``−I_y s_I`` per unit), and ``z_Δ`` depends on ``w_Δ`` directly (``D11 =
diag(−s_m, −s_I)``). Closing ``w_Δ = δ z_Δ`` gives ``m_s (1 + s_m δ_m) z̈ = F`` exactly.

The controller is ``u = K y`` (positive feedback, :func:`workbench.control.hinf.lower_lft`).
Signs: ISO 8855, heave up, pitch nose-down positive (:mod:`workbench.models.pitch_plane`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import astuple, dataclass, replace

import control
import numpy as np

from workbench.control.stationary import LinearPlant
from workbench.control.uncertainty import UncertainBlock, UncertainPlant, UncertaintyStructure
from workbench.control.weights import named_block, weight_of
from workbench.models import pitch_plane
from workbench.models.spectral import PADE_MAX_ORDER, pade_delay
from workbench.models.vehicle import GRAVITY

__all__ = ["CONTROLS", "EXOGENOUS", "INERTIA_BLOCKS", "MEASUREMENT_NAMES", "PADE_ORDER", "PERFORMANCE",
           "HalfCar", "HalfCarWeights", "car_lft", "delay_model", "generalised_plant", "physical_plant",
           "stochastic_plant", "uncertain_plant"]

#: The controls ``u``: the actuator forces (N) at the front and rear axle.
CONTROLS = ("force_front", "force_rear")
#: Performance outputs (physical units): m/s², rad/s², m, m, N, N, N, N.
PERFORMANCE = ("heave_accel", "pitch_accel", "travel_front", "travel_rear", "tyre_load_front",
               "tyre_load_rear", "effort_front", "effort_rear")
#: Signals a controller may measure (units m, m, m/s, rad/s, m/s², rad/s²).
MEASUREMENT_NAMES = ("travel_front", "travel_rear", "heave_velocity", "pitch_rate", "heave_accel",
                     "pitch_accel")
#: Exogenous input besides the sensor noises: the front road velocity (unit-intensity white noise).
EXOGENOUS = ("road",)
#: The real uncertainty blocks: relative perturbations of the sprung mass and of the pitch inertia.
INERTIA_BLOCKS = ("sprung_mass", "pitch_inertia")
#: Padé order of the wheelbase delay in the LTI plants (module docstring).
PADE_ORDER = 8
_DELTA_IN = ("extra_heave_force", "extra_pitch_moment")  # w_Δ (per unit: −m_s s_m N, −I_y s_I N m)
_DELTA_OUT = ("mass_heave_accel", "inertia_pitch_accel")  # z_Δ: z̈ (m/s²), θ̈ (rad/s²)
_STATE_SIGNALS = {"heave_velocity": "heave_velocity", "pitch_rate": "pitch_rate"}


@dataclass(frozen=True)
class HalfCar:
    """The pitch-plane car (the arguments of :func:`pitch_plane.actuated_state_space`, SI) and a seat point.

    Raises ``ValueError`` (one line) for a non-physical value (the model's own checks).
    """

    ms: float
    iy: float
    a: float
    b: float
    ksf: float
    ksr: float
    csf: float
    csr: float
    muf: float
    mur: float
    ktf: float
    ktr: float
    seat: float = 0.0

    def __post_init__(self) -> None:
        pitch_plane.actuated_state_space(*astuple(self))  # validates every argument (one line)

    @property
    def wheelbase(self) -> float:
        return self.a + self.b

    def static_loads(self) -> tuple[float, float]:
        """Static tyre loads (N) front and rear: the sprung weight shared by the lever rule plus the wheel."""
        L = self.wheelbase
        return (GRAVITY * (self.ms * self.b / L + self.muf), GRAVITY * (self.ms * self.a / L + self.mur))


@dataclass(frozen=True)
class HalfCarWeights:
    """The design weights (python-control transfer functions, proper and stable) and noise sizes.

    Attributes
    ----------
    heave, pitch
        ``W_h`` per m/s² of heave acceleration and ``W_θ`` per rad/s² of pitch acceleration.
    travel_limit
        ``s_max`` (m): the travels' weight is ``1 / s_max``.
    tyre_loads
        ``(F_f0, F_r0)`` (N): the dynamic tyre loads' weights are ``1 / F_0`` (the nominal car's static
        loads, :meth:`HalfCar.static_loads`).
    effort
        ``W_u`` per N of actuator force (the shape over the force limit ``F_max``).
    road_intensity
        ``q`` (m²/s³): two-sided intensity of the front road velocity.
    noise
        Size of the white sensor noise on each measurement (SI units of the measurement; H∞: gain of the
        unit noise input, H2/LQG: standard deviation of unit-intensity noise).
    """

    heave: control.TransferFunction
    pitch: control.TransferFunction
    travel_limit: float
    tyre_loads: tuple[float, float]
    effort: control.TransferFunction
    road_intensity: float
    noise: Mapping[str, float]

    @classmethod
    def from_texts(cls, heave: str, pitch: str, effort_shape: str, travel_limit: float,
                   tyre_loads: tuple[float, float], max_force: float, road_intensity: float,
                   noise: Mapping[str, float]) -> HalfCarWeights:
        """The weights a spec states: ``W_u = effort_shape / F_max``.

        Raises ``ValueError`` (one line) for a weight that is not a proper, stable rational function of
        ``s``, an unknown measurement, or a limit, intensity or noise that is not finite and > 0.
        """
        for name, value in (("travel_limit", travel_limit), ("tyre_load_front", tyre_loads[0]),
                            ("tyre_load_rear", tyre_loads[1]), ("max_force", max_force),
                            ("road_intensity", road_intensity), *noise.items()):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0")
        unknown = [n for n in noise if n not in MEASUREMENT_NAMES]
        if unknown or not noise:
            raise ValueError(f"unknown measurement {', '.join(unknown) or '(none given)'}; allowed: "
                             f"{', '.join(MEASUREMENT_NAMES)}")
        return cls(heave=weight_of(heave, "heave_weight"), pitch=weight_of(pitch, "pitch_weight"),
                   travel_limit=float(travel_limit), tyre_loads=(float(tyre_loads[0]), float(tyre_loads[1])),
                   effort=weight_of(effort_shape, "effort_weight") / float(max_force),
                   road_intensity=float(road_intensity), noise={k: float(v) for k, v in noise.items()})

    @property
    def measurements(self) -> tuple[str, ...]:
        return tuple(self.noise)


def delay_model(car: HalfCar, speed: float, order: int = PADE_ORDER) -> control.StateSpace:
    """The ``[order/order]`` Padé approximant of the wheelbase delay ``e^{-s L/V}``,
    ``road_velocity_front → road_velocity_rear``."""
    if not (np.isfinite(speed) and speed > 0):
        raise ValueError(f"speed = {speed!r} m/s must be finite and > 0")
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= PADE_MAX_ORDER:
        raise ValueError(f"pade_order must be an integer 1..{PADE_MAX_ORDER}, got {order!r}")
    A, B, C, D = pade_delay(car.wheelbase / speed, order)
    return control.ss(A, B, C, D, inputs=["road_velocity_front"], outputs=["road_velocity_rear"],
                      states=[f"pade_{k}" for k in range(order)])


def car_lft(car: HalfCar, spread_mass: float = 0.2, spread_inertia: float = 0.2) -> control.StateSpace:
    """The car with its sprung mass and pitch inertia pulled out: the LFT core (module docstring).

    Returns
    -------
    control.StateSpace
        Inputs ``(extra_heave_force, extra_pitch_moment, *pitch_plane.ACTUATED_INPUTS)``, outputs
        ``(mass_heave_accel, inertia_pitch_accel, *pitch_plane.OUTPUTS, heave_velocity, pitch_rate)``,
        states :data:`pitch_plane.STATES`. ``F_u(core, diag(δ_m, δ_I))`` is the car at
        ``m_s (1 + s_m δ_m)``, ``I_y (1 + s_I δ_I)``.
    """
    for name, value in (("spread_mass", spread_mass), ("spread_inertia", spread_inertia)):
        if not (np.isfinite(value) and 0 <= value < 1):
            raise ValueError(f"{name} = {value!r} must be finite and in [0, 1) (the mass stays positive)")
    A, B, C, D = (np.asarray(m, dtype=float) for m in pitch_plane.actuated_state_space(*astuple(car)))
    s, o = pitch_plane.STATES.index, pitch_plane.OUTPUTS.index
    # a unit force at the CoG and a unit pitch moment on the body alone: the actuator columns combined so
    # the pitch moment (front) or the net force (pitch) cancels, their wheel rows (the reaction) dropped
    ff, fr = 2, 3
    L = car.wheelbase
    heave_b, heave_d = (car.b * B[:, ff] + car.a * B[:, fr]) / L, (car.b * D[:, ff] + car.a * D[:, fr]) / L
    pitch_b, pitch_d = (B[:, fr] - B[:, ff]) / L, (D[:, fr] - D[:, ff]) / L  # +1 N m nose-down
    wheels = [s("wheel_front_velocity"), s("wheel_rear_velocity")]
    heave_b[wheels] = 0.0
    pitch_b[wheels] = 0.0
    Bw = np.column_stack([-spread_mass * car.ms * heave_b, -spread_inertia * car.iy * pitch_b])
    Dw = np.column_stack([-spread_mass * car.ms * heave_d, -spread_inertia * car.iy * pitch_d])
    rows = [o("heave_accel"), o("pitch_accel")]
    Cs = np.eye(len(pitch_plane.STATES))[[s("heave_velocity"), s("pitch_rate")]]
    Cfull = np.vstack([C[rows], C, Cs])
    Dfull = np.vstack([np.hstack([Dw[rows], D[rows]]), np.hstack([Dw, D]), np.zeros((2, 6))])
    return control.ss(A, np.hstack([Bw, B]), Cfull, Dfull,
                      inputs=[*_DELTA_IN, *pitch_plane.ACTUATED_INPUTS],
                      outputs=[*_DELTA_OUT, *pitch_plane.OUTPUTS, *_STATE_SIGNALS],
                      states=list(pitch_plane.STATES))


def _noise_inputs(weights: HalfCarWeights) -> tuple[str, ...]:
    return tuple(f"noise_{m}" for m in weights.measurements)


def _measured(weights: HalfCarWeights) -> tuple[str, ...]:
    return tuple(f"measured_{m}" for m in weights.measurements)


def physical_plant(car: HalfCar, speed: float, weights: HalfCarWeights, spread_mass: float = 0.2,
                   spread_inertia: float = 0.2, pade_order: int = PADE_ORDER) -> control.StateSpace:
    """The loop's open plant in physical units with the Δ channels and the Padé delay.

    Inputs ``(extra_heave_force, extra_pitch_moment, road, noise_<m>..., force_front, force_rear)``;
    outputs ``(mass_heave_accel, inertia_pitch_accel, *PERFORMANCE, seat_accel, measured_<m>...)``:
    the unweighted performance signals (``effort_*`` the actuator forces, ``tyre_load_*`` the dynamic
    tyre loads), the seat acceleration and the noisy measurements. States: the car's, then the delay's.
    """
    road = named_block(float(np.sqrt(weights.road_intensity)), "road", "road_velocity_front")
    parts = [car_lft(car, spread_mass, spread_inertia), delay_model(car, speed, pade_order), road,
             named_block(1.0, "force_front", "effort_front"), named_block(1.0, "force_rear", "effort_rear")]
    for m, n, y in zip(weights.measurements, _noise_inputs(weights), _measured(weights), strict=True):
        parts += [named_block(weights.noise[m], n, f"n_{m}"), control.summing_junction([m, f"n_{m}"], y)]
    inputs = [*_DELTA_IN, *EXOGENOUS, *_noise_inputs(weights), *CONTROLS]
    outputs = [*_DELTA_OUT, *PERFORMANCE, "seat_accel", *_measured(weights)]
    sys = control.interconnect(parts, inplist=inputs, outlist=outputs, check_unused=False)
    return control.ss(sys.A, sys.B, sys.C, sys.D, inputs=inputs, outputs=outputs)


def _performance_weights(weights: HalfCarWeights) -> tuple[float | control.TransferFunction, ...]:
    front, rear = weights.tyre_loads
    return (weights.heave, weights.pitch, 1 / weights.travel_limit, 1 / weights.travel_limit, 1 / front,
            1 / rear, weights.effort, weights.effort)


def uncertain_plant(car: HalfCar, speed: float, weights: HalfCarWeights, spread_mass: float = 0.2,
                    spread_inertia: float = 0.2, pade_order: int = PADE_ORDER) -> UncertainPlant:
    """The weighted generalised plant with the two inertia blocks pulled out (module docstring).

    Inputs ``(w_Δ, d, u)`` = ``(extra_heave_force, extra_pitch_moment, road, noise_<m>..., pad_k...,
    force_front, force_rear)``, outputs ``(z_Δ, e, y)`` = ``(mass_heave_accel, inertia_pitch_accel,
    weighted_<PERFORMANCE>..., <measurements>...)``. The performance block is square
    (``len(PERFORMANCE)``): ``d`` is padded with zero inputs ``pad_k``.
    """
    phys = physical_plant(car, speed, weights, spread_mass, spread_inertia, pade_order)
    raw = [f"raw_{p}" for p in PERFORMANCE]
    meas = list(weights.measurements)
    n_pad = len(PERFORMANCE) - len(EXOGENOUS) - len(meas)
    phys = control.ss(phys.A, phys.B, phys.C, phys.D, inputs=phys.input_labels,
                      outputs=[*_DELTA_OUT, *raw, "seat_accel", *meas])
    weighted = [f"weighted_{p}" for p in PERFORMANCE]
    parts = [phys, *(named_block(w, r, e) for w, r, e in
                     zip(_performance_weights(weights), raw, weighted, strict=True))]
    inputs = list(phys.input_labels)
    outputs = [*_DELTA_OUT, *weighted, *meas]
    sys = control.interconnect(parts, inplist=inputs, outlist=outputs, check_unused=False)
    nd = 2 + len(EXOGENOUS) + len(meas)
    B = np.hstack([sys.B[:, :nd], np.zeros((sys.nstates, n_pad)), sys.B[:, nd:]])
    D = np.hstack([sys.D[:, :nd], np.zeros((sys.noutputs, n_pad)), sys.D[:, nd:]])
    pads = [f"pad_{k}" for k in range(n_pad)]
    plant = control.ss(sys.A, B, sys.C, D, inputs=[*inputs[:nd], *pads, *CONTROLS], outputs=outputs)
    structure = UncertaintyStructure(tuple(UncertainBlock(name, 1, "real") for name in INERTIA_BLOCKS),
                                     n_perf=len(PERFORMANCE))
    return UncertainPlant(plant, structure, nmeas=len(meas), ncon=len(CONTROLS))


def generalised_plant(car: HalfCar, speed: float, weights: HalfCarWeights,
                      pade_order: int = PADE_ORDER) -> control.StateSpace:
    """The nominal weighted plant ``P`` for H∞: :func:`uncertain_plant` without its Δ channels and pads.

    Inputs ``(road, noise_<m>..., force_front, force_rear)``, outputs ``(weighted_<PERFORMANCE>...,
    <measurements>...)``.
    """
    full = uncertain_plant(car, speed, weights, pade_order=pade_order).plant
    cols = [k for k, n in enumerate(full.input_labels) if n not in _DELTA_IN and not n.startswith("pad_")]
    n = len(INERTIA_BLOCKS)
    return control.ss(full.A, full.B[:, cols], full.C[n:], full.D[n:][:, cols],
                      inputs=[full.input_labels[k] for k in cols], outputs=full.output_labels[n:])


#: Outputs of :func:`stochastic_plant` (physical units; ``tyre_load_*`` dynamic, N).
STOCHASTIC_OUTPUTS = (*PERFORMANCE, "seat_accel")


def stochastic_plant(car: HalfCar, speed: float, weights: HalfCarWeights,
                     pade_order: int = PADE_ORDER) -> LinearPlant:
    """The loop driven by the white road (unit intensity through ``√q``), for LQG: the rear road through the
    Padé delay (the family's RMS outputs close the controller on :func:`road_plant` with the exact delay).

    Performance outputs :data:`STOCHASTIC_OUTPUTS`, the spec's measurements with white sensor noise of
    intensity ``diag(n²)`` (read by a Kalman filter only).
    """
    phys = physical_plant(car, speed, weights, pade_order=pade_order)
    cols = {name: k for k, name in enumerate(phys.input_labels)}
    rows = {name: k for k, name in enumerate(phys.output_labels)}
    z = [rows[n] for n in STOCHASTIC_OUTPUTS]
    y = [rows[n] for n in _measured(weights)]
    w, u = [cols["road"]], [cols[n] for n in CONTROLS]
    A, B, C, D = (np.asarray(m, dtype=float) for m in (phys.A, phys.B, phys.C, phys.D))
    return LinearPlant(A=A, Bw=B[:, w], Bu=B[:, u], Cz=C[z], Dzu=D[np.ix_(z, u)], Cy=C[y],
                       Dyu=D[np.ix_(y, u)], outputs=STOCHASTIC_OUTPUTS, measurements=weights.measurements,
                       controls=CONTROLS,
                       sensor_noise=np.diag([weights.noise[m] ** 2 for m in weights.measurements]))


def perturbed(car: HalfCar, delta_mass: float, delta_inertia: float, spread_mass: float = 0.2,
              spread_inertia: float = 0.2) -> HalfCar:
    """The car at ``m_s (1 + s_m δ_m)``, ``I_y (1 + s_I δ_I)``."""
    return replace(car, ms=car.ms * (1 + spread_mass * delta_mass),
                   iy=car.iy * (1 + spread_inertia * delta_inertia))


#: Outputs of :func:`road_plant` (physical units): the performance signals and the seat acceleration.
ROAD_OUTPUTS = STOCHASTIC_OUTPUTS


def road_plant(car: HalfCar, measurements: Sequence[str]) -> LinearPlant:
    """The car alone with both road velocities as inputs (no delay, no noise): for time simulation with
    the exact wheelbase delay (the rear input the front one ``L / V`` later).

    Inputs ``w = (road_velocity_front, road_velocity_rear)`` (m/s), controls :data:`CONTROLS`, outputs
    :data:`ROAD_OUTPUTS`, measurements ``measurements`` (noise-free).
    """
    unknown = [m for m in measurements if m not in MEASUREMENT_NAMES]
    if unknown or not measurements:
        raise ValueError(f"unknown measurement {', '.join(unknown) or '(none given)'}; allowed: "
                         f"{', '.join(MEASUREMENT_NAMES)}")
    core = car_lft(car, 0.0, 0.0)
    rows = {name: k for k, name in enumerate(core.output_labels)}
    n = len(INERTIA_BLOCKS)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (core.A, core.B, core.C, core.D))
    road, u = [n, n + 1], [n + 2, n + 3]
    out_rows = [rows[name] for name in ROAD_OUTPUTS if not name.startswith("effort_")]
    Cz = np.vstack([C[out_rows[:6]], np.zeros((2, A.shape[0])), C[out_rows[6:]]])
    Dzu = np.vstack([D[np.ix_(out_rows[:6], u)], np.eye(2), D[np.ix_(out_rows[6:], u)]])
    y = [rows[m] for m in measurements]
    return LinearPlant(A=A, Bw=B[:, road], Bu=B[:, u], Cz=Cz, Dzu=Dzu, Cy=C[y], Dyu=D[np.ix_(y, u)],
                       outputs=ROAD_OUTPUTS, measurements=tuple(measurements), controls=CONTROLS)
