"""Plants of the yaw-moment control problem, built from the linear bicycle (book Sec. 3.4.1).

The vehicle is :mod:`workbench.models.bicycle` (Eq. 3.107–3.111 with the
direct yaw moment ``M_z`` of Eq. 3.108 as the control); nothing here retypes
its equations. Around it:

- the **driver steer** ``δ = W_δ d`` (``d`` the exogenous steer input, ``W_δ``
  a strictly proper low-pass: the band a driver steers in);
- the **reference** yaw rate of a neutral-steer vehicle,
  ``r_ref = V δ / L`` (:func:`workbench.models.bicycle.reference_yaw_rate` with
  ``K = 0``), optionally through a first-order reference model
  ``1 / (τ s + 1)`` in the performance channel;
- the **performance** outputs ``e = (W_e (r_ref − r), W_β β, W_u M_z)``: the
  tracking error, the sideslip ``W_β = shape / β_max`` and the yaw moment
  ``W_u = shape / M_max`` (a weight of 1 at the limit);
- the **measurements** ``y = (V δ / L − r + n_r v_r, β + n_β v_β)``
  (:data:`MEASUREMENTS`: the yaw-rate error against the *unfiltered*
  neutral-steer reference and the sideslip, with white sensor noise of size
  ``n_r`` (rad/s) and ``n_β`` (rad)).

The **uncertain plant** pulls the front and rear axle cornering stiffnesses
out as real scalar blocks, ``C_f (1 + s_f δ_f)`` and ``C_r (1 + s_r δ_r)``
with ``|δ| ≤ 1`` (``s`` the relative spread, 0.3 by default). The bicycle is
linear in each stiffness: the axle force is ``F_y = C α``, so the
perturbation is the extra force ``s C α δ`` acting at the axle. The LFT core
(:func:`bicycle_lft`) has the slip angles ``z = (α_f, α_r)`` as Δ outputs and
the extra axle forces ``w = s C δ z`` as Δ inputs, entering where a side
force at ``l_f`` ahead of / ``l_r`` behind the CoG enters the bicycle (its
``lateral_force`` column at ``wind_arm = l_f`` and ``-l_r``). Closing it with
a constant ``δ`` gives the bicycle at the perturbed stiffness exactly (no
approximation; ``tests/problems/yaw_moment_control/test_plant.py`` checks it).

Speed enters the bicycle nonlinearly (``1/V``, ``1/V²``), so it is not a
Δ block: designs are made at a nominal speed and judged over a grid of speeds
(:func:`uncertain_plant` at each).

Sign convention: ISO 8855 (left positive, :mod:`workbench.models.bicycle`),
``M_z`` positive counter-clockwise. The controller is ``u = K y`` (positive
feedback on ``y``, :func:`workbench.control.hinf.lower_lft`): the measured
error is ``r_ref − r``, so a positive gain on it is negative feedback on ``r``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import control
import numpy as np

from workbench.control.stationary import LinearPlant
from workbench.control.uncertainty import UncertainBlock, UncertainPlant, UncertaintyStructure
from workbench.control.weights import check_weight, named_block, parse_transfer_function
from workbench.models import bicycle
from workbench.problems.yaw_moment_control.judge import MEASUREMENTS

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["CONTROLS", "EXOGENOUS", "MEASUREMENTS", "PERFORMANCE", "STIFFNESS_BLOCKS", "YawWeights",
           "bicycle_lft", "generalised_plant", "physical_plant", "stiffness_vertices", "stochastic_plant",
           "uncertain_plant"]

#: Exogenous inputs ``d`` of the generalised plant: the driver's steer input and two sensor noises.
EXOGENOUS = ("driver_steer", "yaw_rate_noise", "sideslip_noise")
#: The control ``u``: the direct yaw moment ``M_z`` (N m) of Eq. 3.108.
CONTROLS = ("yaw_moment",)
#: Performance outputs (physical, unweighted): ``r_ref − r`` (rad/s), ``β`` (rad), ``M_z`` (N m).
PERFORMANCE = ("tracking_error", "sideslip", "yaw_moment")
#: The real uncertainty blocks: relative perturbations of the front and rear axle cornering stiffness.
STIFFNESS_BLOCKS = ("front_stiffness", "rear_stiffness")
_DELTA_IN = ("front_force", "rear_force")  # w: the extra axle forces s C α δ (N)
_DELTA_OUT = ("front_slip_angle", "rear_slip_angle")  # z: α_f, α_r (rad)


@dataclass(frozen=True)
class YawWeights:
    """The design weights, as python-control transfer functions (SISO, proper, stable).

    Attributes
    ----------
    steer
        ``W_δ``: road-wheel steer (rad) per unit driver-steer input; strictly proper.
    tracking
        ``W_e``: per rad/s of yaw-rate tracking error.
    sideslip
        ``W_β``: per rad of sideslip (the shape over the sideslip limit).
    effort
        ``W_u``: per N m of yaw moment (the shape over the brake-moment limit).
    yaw_rate_noise, sideslip_noise
        ``n_r`` (rad/s) and ``n_β`` (rad): sizes of the sensor noise on the two measurements
        (H∞: gains of the unit noise inputs; H2/LQG: standard deviations of white noise of unit
        intensity, i.e. intensities ``n²``).
    reference_lag
        ``τ`` (s) of the reference model ``1/(τ s + 1)`` in the tracking channel; 0: none.
    """

    steer: control.TransferFunction
    tracking: control.TransferFunction
    sideslip: control.TransferFunction
    effort: control.TransferFunction
    yaw_rate_noise: float
    sideslip_noise: float
    reference_lag: float = 0.0

    @classmethod
    def from_texts(cls, steer: str, tracking: str, sideslip_shape: str, effort_shape: str,
                   sideslip_limit: float, max_yaw_moment: float, yaw_rate_noise: float,
                   sideslip_noise: float, reference_lag: float = 0.0) -> YawWeights:
        """The weights a spec states: ``W_β = sideslip_shape / β_max``, ``W_u = effort_shape / M_max``.

        Raises ``ValueError`` (one line) for a weight that is not a proper, stable rational function of
        ``s``, a steer weight that is not strictly proper, or a limit, noise or lag out of range.
        """
        for name, value in (("sideslip_limit", sideslip_limit), ("max_yaw_moment", max_yaw_moment),
                            ("yaw_rate_noise", yaw_rate_noise), ("sideslip_noise", sideslip_noise)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0")
        if not (np.isfinite(reference_lag) and reference_lag >= 0):
            raise ValueError(f"reference_lag = {reference_lag!r} s must be finite and >= 0")
        tfs = {name: parse_transfer_function(text) for name, text in
               (("steer_weight", steer), ("tracking_weight", tracking), ("sideslip_weight", sideslip_shape),
                ("effort_weight", effort_shape))}
        for name, tf in tfs.items():
            check_weight(tf, name)
        strictly_proper(tfs["steer_weight"], "steer_weight")
        return cls(steer=tfs["steer_weight"], tracking=tfs["tracking_weight"],
                   sideslip=tfs["sideslip_weight"] / float(sideslip_limit),
                   effort=tfs["effort_weight"] / float(max_yaw_moment), yaw_rate_noise=float(yaw_rate_noise),
                   sideslip_noise=float(sideslip_noise), reference_lag=float(reference_lag))


def strictly_proper(tf: control.TransferFunction, name: str) -> None:
    """Raise ``ValueError`` unless ``tf`` is strictly proper (a white input then has a finite RMS)."""
    num = np.trim_zeros(np.atleast_1d(np.asarray(tf.num[0][0], dtype=float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(tf.den[0][0], dtype=float)), "f")
    if num.size >= den.size:
        raise ValueError(f"{name} must be strictly proper (numerator degree below the denominator's: a "
                         f"white driver steer through it has a finite RMS); got degrees {num.size - 1} "
                         f"and {den.size - 1}")


def bicycle_lft(params: bicycle.BicycleParams, speed: float, spread: float = 0.3) -> control.StateSpace:
    """The bicycle with its two cornering stiffnesses pulled out: the LFT core (module docstring).

    Parameters
    ----------
    params
        The nominal single track (axle stiffnesses ``cf``, ``cr``).
    speed
        ``V`` (m/s).
    spread
        ``s``: the stiffnesses are ``C (1 + s δ)``, ``|δ| ≤ 1``.

    Returns
    -------
    control.StateSpace
        Inputs ``(front_force, rear_force, steer, yaw_moment)``, outputs
        ``(front_slip_angle, rear_slip_angle, sideslip, yaw_rate)``, states ``(β, r)``.
        ``F_u(core, diag(δ_f, δ_r))`` is :func:`workbench.models.bicycle.state_space` at
        ``C_f (1 + s δ_f)``, ``C_r (1 + s δ_r)`` (inputs steer, yaw moment; outputs β, r).
    """
    i, o = bicycle.INPUTS.index, bicycle.OUTPUTS.index
    A, B, C, D = (np.asarray(m, dtype=float) for m in bicycle.state_space(*params.astuple(), speed))
    force = i("lateral_force")
    front = np.asarray(bicycle.state_space(*params.astuple(), speed, params.lf)[1], dtype=float)[:, force]
    rear = np.asarray(bicycle.state_space(*params.astuple(), speed, -params.lr)[1], dtype=float)[:, force]
    u = [i("steer"), i("yaw_moment")]
    rows = [o("front_slip_angle"), o("rear_slip_angle"), o("sideslip"), o("yaw_rate")]
    Bw = np.column_stack([spread * params.cf * front, spread * params.cr * rear])
    Dw = np.zeros((len(rows), 2))  # a force moves the slip angles and states only through the dynamics
    return control.ss(A, np.hstack([Bw, B[:, u]]), C[rows], np.hstack([Dw, D[np.ix_(rows, u)]]),
                      inputs=[*_DELTA_IN, "steer", "yaw_moment"],
                      outputs=[*_DELTA_OUT, "sideslip", "yaw_rate"], states=list(bicycle.STATES))


def _reference(params: bicycle.BicycleParams, speed: float, lag: float) -> control.TransferFunction:
    """``r_ref / δ``: the neutral-steer gain ``V / L``, through ``1/(τ s + 1)`` when ``τ > 0``."""
    gain = float(bicycle.reference_yaw_rate(1.0, speed, bicycle.wheelbase(params.lf, params.lr)))
    return control.tf([gain], [lag, 1.0]) if lag > 0 else control.tf([gain], [1.0])


def physical_plant(params: bicycle.BicycleParams, speed: float, weights: YawWeights,
                   spread: float = 0.3) -> control.StateSpace:
    """The loop's open plant in physical units, uncertainty channels included.

    Inputs ``(front_force, rear_force, driver_steer, yaw_rate_noise, sideslip_noise, yaw_moment)``;
    outputs ``(front_slip_angle, rear_slip_angle, tracking_error, sideslip, yaw_moment,
    measured_yaw_rate_error, measured_sideslip)`` with ``tracking_error = r_ref − r`` (through the
    reference model), ``yaw_moment = M_z``, and the measurements :data:`MEASUREMENTS` of the module
    docstring. The steer weight's states are part of it.
    """
    gain = float(bicycle.reference_yaw_rate(1.0, speed, bicycle.wheelbase(params.lf, params.lr)))
    parts = [
        bicycle_lft(params, speed, spread),
        named_block(weights.steer, "driver_steer", "steer"),
        named_block(_reference(params, speed, weights.reference_lag), "steer", "r_ref"),
        named_block(gain, "steer", "r_neutral"),
        named_block(weights.yaw_rate_noise, "yaw_rate_noise", "n_r"),
        named_block(weights.sideslip_noise, "sideslip_noise", "n_b"),
        named_block(1.0, "yaw_moment", "effort"),
        control.summing_junction(["r_ref", "-yaw_rate"], "tracking_error"),
        control.summing_junction(["r_neutral", "-yaw_rate", "n_r"], "y_error"),
        control.summing_junction(["sideslip", "n_b"], "y_sideslip"),
    ]
    inputs = [*_DELTA_IN, *EXOGENOUS, *CONTROLS]
    outputs = [*_DELTA_OUT, "tracking_error", "sideslip", "effort", "y_error", "y_sideslip"]
    sys = control.interconnect(parts, inplist=inputs, outlist=outputs, check_unused=False)
    return control.ss(sys.A, sys.B, sys.C, sys.D, inputs=inputs,
                      outputs=[*_DELTA_OUT, *PERFORMANCE, *_measured()])


def _measured() -> tuple[str, ...]:
    """Labels of the measurements among the physical plant's outputs (distinct from ``sideslip``)."""
    return tuple(f"measured_{name}" for name in MEASUREMENTS)


def uncertain_plant(params: bicycle.BicycleParams, speed: float, weights: YawWeights,
                    spread: float = 0.3) -> UncertainPlant:
    """The weighted generalised plant with the stiffness blocks pulled out (module docstring).

    Inputs ``(w, d, u)`` = ``(front_force, rear_force, *EXOGENOUS, yaw_moment)``, outputs
    ``(z, e, y)`` = ``(front_slip_angle, rear_slip_angle, weighted tracking error, weighted
    sideslip, weighted yaw moment, *MEASUREMENTS)``; two real 1×1 blocks (:data:`STIFFNESS_BLOCKS`)
    and a 3×3 complex performance block.
    """
    phys = physical_plant(params, speed, weights, spread)
    raw = [f"raw_{name}" for name in PERFORMANCE]  # internal names: `yaw_moment` is also an input
    phys = control.ss(phys.A, phys.B, phys.C, phys.D, inputs=phys.input_labels,
                      outputs=[*_DELTA_OUT, *raw, *MEASUREMENTS])
    weighted = [f"weighted_{name}" for name in PERFORMANCE]
    shapes = (weights.tracking, weights.sideslip, weights.effort)
    parts = [phys, *(named_block(w, name, f"weighted_{perf}") for w, name, perf in
                     zip(shapes, raw, PERFORMANCE, strict=True))]
    inputs = list(phys.input_labels)
    outputs = [*_DELTA_OUT, *weighted, *MEASUREMENTS]
    sys = control.interconnect(parts, inplist=inputs, outlist=outputs, check_unused=False)
    plant = control.ss(sys.A, sys.B, sys.C, sys.D, inputs=inputs, outputs=outputs)
    structure = UncertaintyStructure(tuple(UncertainBlock(name, 1, "real") for name in STIFFNESS_BLOCKS),
                                     n_perf=len(PERFORMANCE))
    return UncertainPlant(plant, structure, nmeas=len(MEASUREMENTS), ncon=len(CONTROLS))


def generalised_plant(params: bicycle.BicycleParams, speed: float, weights: YawWeights) -> control.StateSpace:
    """The nominal weighted plant ``P`` for H∞: :func:`uncertain_plant` without its Δ channels.

    Inputs ``(*EXOGENOUS, yaw_moment)``, outputs ``(weighted tracking error, weighted sideslip,
    weighted yaw moment, *MEASUREMENTS)``.
    """
    full = uncertain_plant(params, speed, weights).plant
    n = len(STIFFNESS_BLOCKS)
    return control.ss(full.A, full.B[:, n:], full.C[n:], full.D[n:, n:], inputs=full.input_labels[n:],
                      outputs=full.output_labels[n:])


def stochastic_plant(params: bicycle.BicycleParams, speed: float, weights: YawWeights) -> LinearPlant:
    """The loop driven by a white driver steer of unit intensity through ``W_δ``, for H2/LQR/LQG and the
    per-candidate RMS outputs.

    Performance outputs :data:`PERFORMANCE` (physical units), measurements :data:`MEASUREMENTS`
    with white sensor noise of intensity ``diag(n_r², n_β²)`` (read by a Kalman filter only: the RMS
    of a loop closed through a proportional gain on white noise is unbounded).
    """
    phys = physical_plant(params, speed, weights)
    cols = {name: k for k, name in enumerate(phys.input_labels)}
    rows = {name: k for k, name in enumerate(phys.output_labels)}
    z = [rows[n] for n in PERFORMANCE]
    y = [rows[n] for n in _measured()]
    w, u = [cols["driver_steer"]], [cols[n] for n in CONTROLS]
    A, B, C, D = (np.asarray(m, dtype=float) for m in (phys.A, phys.B, phys.C, phys.D))
    if np.any(D[np.ix_(z + y, w)]):  # strictly proper W_δ (YawWeights.from_texts) rules this out
        raise ValueError("the driver steer reaches the outputs without a lag: steer_weight must be strictly "
                         "proper")
    return LinearPlant(A=A, Bw=B[:, w], Bu=B[:, u], Cz=C[z], Dzu=D[np.ix_(z, u)], Cy=C[y],
                       Dyu=D[np.ix_(y, u)], outputs=PERFORMANCE, measurements=MEASUREMENTS, controls=CONTROLS,
                       sensor_noise=np.diag([weights.yaw_rate_noise**2, weights.sideslip_noise**2]))


def stiffness_vertices(params: bicycle.BicycleParams, spread: float = 0.3
                       ) -> Sequence[bicycle.BicycleParams]:
    """The four corners ``C_f (1 ± s)``, ``C_r (1 ± s)`` of the stiffness box (real μ's parameter set)."""
    return tuple(replace(params, cf=params.cf * (1 + a * spread), cr=params.cr * (1 + b * spread))
                 for a in (-1.0, 1.0) for b in (-1.0, 1.0))
