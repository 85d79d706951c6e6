"""Direct yaw-moment control (book Sec. 3.4.1: the ``M_z`` of Eq. 3.108 "determined by the control law").

Track the yaw rate of a neutral-steer vehicle within a sideslip limit, with
the front and rear cornering stiffnesses uncertain (real, ±30 %) and the speed
in a range. One physical loop (:mod:`workbench.problems.yaw_moment_control.plant`:
the linear bicycle, a driver steer, the neutral-steer reference, a controller
reading the yaw-rate error and the sideslip) judged two ways:

- **per candidate** (vectorised, CasADi-differentiable): the gains of a PI
  yaw-rate controller with an optional sideslip gain
  (:mod:`workbench.control.fixed_structure`) are decision variables; the exact
  stationary RMS tracking error, sideslip and yaw moment for a white driver
  steer shaped by ``W_δ`` (one Lyapunov equation each,
  :func:`workbench.control.stationary.closed_loop_rms`) at the nominal speed,
  for the nominal stiffnesses and at the four corners of the stiffness box,
  and the closed-loop spectral abscissa are the outputs any solver optimises;
- **per design** (:meth:`YawMomentControl.finish`): every LTI controller — PI or
  synthesised (H∞, μ by D–K, LQG: :mod:`workbench.solvers.control_designs`) —
  gets the nominal weighted H∞ norm, μ upper bounds (real stiffness blocks,
  complex performance block) for robust stability and performance at every speed of
  a grid over the speed range (speed enters the bicycle nonlinearly and is
  not a Δ block: the design is made at the nominal speed and its robustness
  judged over the grid; the worst μ is reported), and the nonlinear 9-DOF
  Dugoff vehicle's response in the ISO 7401 step steer, the FMVSS 126 sine
  with dwell and the ISO 3888-1 double lane change on each judged surface
  (:func:`workbench.problems.yaw_moment_control.judge.judge`), the controller
  sampled with a zero-order hold. An MPC design (``design.mpc``, not LTI) runs
  through the same judge (:mod:`workbench.problems.yaw_moment_control.mpc`, its
  prediction model :meth:`YawSetup.mpc_model`); its linear outputs are
  undefined.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench.figures import Column, Curve, DesignRow, DesignSection, LinePlot
from workbench.models import backend as bk
from workbench.models.vehicle import GRAVITY
from workbench.problems.base import (
    COUNT,
    NON_NEGATIVE,
    POSITIVE,
    REAL,
    ControlFamily,
    ControlSetup,
    Domain,
    DomainCheck,
    Output,
    Parameter,
    Problem,
    names_parser,
    weight_parser,
)
from workbench.problems.design_section import design_colors, mu_plot, sigma_plot
from workbench.result import Design, MuCurve, SampledResponse

if TYPE_CHECKING:  # python-control is imported when a model runs, not when the CLI starts
    import control

    from workbench.control.fixed_structure import FixedStructure
    from workbench.control.mpc import DiscreteModel, MpcDesign
    from workbench.control.stationary import LinearPlant
    from workbench.control.uncertainty import UncertainPlant
    from workbench.models.bicycle import BicycleParams
    from workbench.models.handling import VehicleParameters
    from workbench.problems.yaw_moment_control.judge import ClosedLoopRun, YawController
    from workbench.problems.yaw_moment_control.plant import YawWeights

#: Manoeuvres of :func:`judge.standard_manoeuvres`, by kind, and the short names of their outputs.
MANOEUVRES = {"step_steer": "step", "sine_with_dwell": "swd", "double_lane_change": "dlc"}
#: Road surfaces a design may be judged on (:data:`workbench.models.handling.SURFACES`).
SURFACES = ("dry_road", "wet_grass", "loose_soil", "icy_road")
FRICTION = Domain(0.0, 2.0, lower_open=True)
"""(0, 2]: tyre–road friction coefficients (racing tyres on dry asphalt reach about 1.5)."""
SPREAD = Domain(0.0, 1.0, lower_open=True, upper_open=True)
"""(0, 1): a relative stiffness spread (the stiffness stays positive)."""
SAMPLE_TIME = Domain(1e-4, 0.1)
PLOT_STEP = 0.02  # s: the grid the judged responses are kept on for the report


def _measurements(text: Any) -> str:
    from workbench.problems.yaw_moment_control.judge import MEASUREMENTS

    names = [n.strip() for n in str(text).split(",") if n.strip()]
    for n in names:
        if n not in MEASUREMENTS:
            raise ValueError(f"{n!r} is not a measurement of the loop; allowed: {', '.join(MEASUREMENTS)}")
    if tuple(names) != MEASUREMENTS:
        raise ValueError(f"the designs measure exactly {', '.join(MEASUREMENTS)} (in that order); "
                         f"got {', '.join(names) or 'nothing'}")
    return ", ".join(names)


def _steer_weight(text: Any) -> str:
    from workbench.control.weights import parse_transfer_function
    from workbench.problems.yaw_moment_control.plant import strictly_proper

    weight_parser("steer_weight")(text)
    strictly_proper(parse_transfer_function(text), "steer_weight")
    return str(text)


def _split(text: Any) -> tuple[str, ...]:
    return tuple(n.strip() for n in str(text).split(",") if n.strip())


# ------------------------------------------------------------------ the vehicle and its loop
def vehicle(values: Mapping[str, Any]) -> BicycleParams:
    """The single track of the spec (axle cornering stiffnesses)."""
    from workbench.models.bicycle import BicycleParams

    return BicycleParams(mass=float(values["mass"]), yaw_inertia=float(values["yaw_inertia"]),
                         lf=float(values["lf"]), lr=float(values["lr"]), cf=float(values["cf"]),
                         cr=float(values["cr"]))


def nonlinear_vehicle(values: Mapping[str, Any]) -> VehicleParameters:
    """The 9-DOF vehicle the designs are judged on: :func:`handling.reference_vehicle` with the spec's mass,
    yaw inertia, axle positions, track and per-tyre cornering stiffness (half the axle's), the sprung
    mass scaled with the mass; the rest (roll, wheels, tyres' longitudinal stiffness) the reference car's."""
    from workbench.models import handling

    ref = handling.reference_vehicle()
    mass = float(values["mass"])
    return replace(ref, mass=mass, sprung_mass=ref.sprung_mass * mass / ref.mass,
                   yaw_inertia=float(values["yaw_inertia"]), cog_to_front=float(values["lf"]),
                   cog_to_rear=float(values["lr"]), track=float(values["track"]),
                   cornering_stiffness_front=float(values["cf"]) / 2,
                   cornering_stiffness_rear=float(values["cr"]) / 2, friction=float(values["friction"]))


def brake_moment_bound(values: Mapping[str, Any]) -> float:
    """``μ m g w / 2``: the largest yaw moment differential braking can make (the whole weight on the
    braked side, every braked tyre at the friction limit), N m."""
    return float(values["friction"]) * float(values["mass"]) * GRAVITY * float(values["track"]) / 2


def weights(values: Mapping[str, Any]) -> YawWeights:
    """The design weights of the spec (:meth:`plant.YawWeights.from_texts`)."""
    from workbench.problems.yaw_moment_control.plant import YawWeights

    return YawWeights.from_texts(str(values["steer_weight"]), str(values["tracking_weight"]),
                                 str(values["sideslip_weight"]), str(values["effort_weight"]),
                                 float(values["sideslip_limit"]), float(values["max_yaw_moment"]),
                                 float(values["yaw_rate_noise"]), float(values["sideslip_noise"]),
                                 float(values["reference_lag"]))


_PLANT_KEYS = ("mass", "yaw_inertia", "lf", "lr", "cf", "cr", "speed", "spread", "steer_weight",
               "tracking_weight", "sideslip_weight", "effort_weight", "sideslip_limit", "max_yaw_moment",
               "yaw_rate_noise", "sideslip_noise", "reference_lag", "track", "friction")


def _plant_key(values: Mapping[str, Any]) -> tuple[Any, ...]:
    return tuple(values[k] if isinstance(values[k], str) else float(values[k]) for k in _PLANT_KEYS)


@lru_cache(maxsize=16)
def _loop_plants(key: tuple[Any, ...]) -> tuple[LinearPlant, ...]:
    """The stochastic plant at the nominal speed: nominal stiffnesses, then the four corners."""
    from workbench.problems.yaw_moment_control.plant import stiffness_vertices, stochastic_plant

    values = dict(zip(_PLANT_KEYS, key, strict=True))
    nominal, w = vehicle(values), weights(values)
    speed = float(values["speed"])
    return tuple(stochastic_plant(p, speed, w)
                 for p in (nominal, *stiffness_vertices(nominal, float(values["spread"]))))


def _worst(values: Sequence[Any]) -> Any:
    if bk.is_symbolic(*values):
        import casadi as ca

        out = values[0]
        for v in values[1:]:
            out = ca.fmax(out, v)
        return out
    return np.max(np.stack(np.broadcast_arrays(*values)), axis=0)


def loop_outputs(plants: Sequence[LinearPlant], loops: Sequence[tuple[Any, Any, Any]]) -> dict[str, Any]:
    """The per-candidate outputs from the closed loops ``(Acl, Bcl, Ccl)`` on ``plants`` (nominal first,
    then the stiffness corners): NumPy (batched) or CasADi."""
    from workbench.control.fixed_structure import abscissa_callback, spectral_abscissa
    from workbench.control.stationary import closed_loop_rms

    rms = [closed_loop_rms(p, *loop) for p, loop in zip(plants, loops, strict=True)]
    if bk.is_symbolic(*loops[0]):
        abscissa = [abscissa_callback(loop[0].shape[0])(loop[0]) for loop in loops]
    else:
        abscissa = [spectral_abscissa(loop[0]) for loop in loops]
    out = {}
    for output, signal in (("tracking_rms", "tracking_error"), ("sideslip_rms", "sideslip"),
                           ("yaw_moment_rms", "yaw_moment")):
        out[output] = rms[0][signal]
        out[f"{output}_worst"] = _worst([r[signal] for r in rms])
    out["spectral_abscissa"] = _worst(abscissa)
    return out


@dataclass(frozen=True, kw_only=True)
class YawSetup(ControlSetup):
    """What a design needs from the spec: the weighted generalised plant at the nominal speed
    (:class:`ControlSetup`), and the vehicle, weights, uncertainty, speed grid and judging the
    family's metrics use."""

    vehicle: BicycleParams
    speed: float
    speeds: tuple[float, ...]
    weights: YawWeights
    spread: float
    sideslip_limit: float
    max_yaw_moment: float
    sample_time: float
    surfaces: tuple[str, ...]
    manoeuvres: tuple[str, ...]
    nonlinear: VehicleParameters

    def uncertain_plant(self, speed: float | None = None) -> UncertainPlant:
        """The weighted plant with the two stiffness blocks pulled out, at ``speed`` (nominal by default)."""
        from workbench.problems.yaw_moment_control.plant import uncertain_plant

        return uncertain_plant(self.vehicle, self.speed if speed is None else speed, self.weights,
                               self.spread)

    def stochastic_plant(self) -> LinearPlant:
        """The loop driven by a white driver steer through ``W_δ`` (H2, LQR, LQG), at the nominal speed."""
        from workbench.problems.yaw_moment_control.plant import stochastic_plant

        return stochastic_plant(self.vehicle, self.speed, self.weights)

    def mpc_model(self, dt: float) -> DiscreteModel:
        """The MPC's prediction model at ``dt`` (:func:`.mpc.prediction_model`): the bicycle at the nominal
        speed, outputs ``yaw_rate_error``, ``sideslip``, ``lateral_acceleration``, control ``yaw_moment``
        (N m), measured disturbances the steer and the reference yaw rate."""
        from workbench.problems.yaw_moment_control.mpc import prediction_model

        return prediction_model(self.vehicle, self.speed, dt)


# ------------------------------------------------------------------ parameters and outputs
GAINS = (
    Parameter("kp", 0.0, "N*m*s/rad", "PI proportional gain on the yaw-rate error r_ref − r", domain=REAL),
    Parameter("ki", 0.0, "N*m/rad", "PI integral gain on the yaw-rate error", domain=REAL),
    Parameter("kb", 0.0, "N*m/rad", "proportional gain on the sideslip β (0 and not a variable: none)",
              domain=REAL),
)


def _judged_outputs() -> tuple[Output, ...]:
    outs = []
    for surface in SURFACES:
        for kind, short in MANOEUVRES.items():
            outs += [Output(f"{short}_yaw_rate_error_{surface}", "rad/s",
                            f"peak |r − r_ref|, nonlinear 9-DOF, {kind}, {surface}", per_design=True),
                     Output(f"{short}_sideslip_{surface}", "rad",
                            f"peak |β|, nonlinear 9-DOF, {kind}, {surface}", per_design=True)]
        outs += [Output(f"swd_ratio_1s_{surface}", "", f"FMVSS 126 yaw-rate ratio 1.0 s after completion "
                        f"of steer (≤ 0.35), {surface}", per_design=True),
                 Output(f"swd_ratio_175s_{surface}", "", f"FMVSS 126 yaw-rate ratio 1.75 s after completion "
                        f"of steer (≤ 0.20), {surface}", per_design=True),
                 Output(f"swd_displacement_{surface}", "m", f"FMVSS 126 lateral displacement 1.07 s after "
                        f"beginning of steer (≥ 1.83 m), {surface}", per_design=True),
                 Output(f"dlc_cones_{surface}", "", f"ISO 3888-1: 1 if a cone was hit, {surface}",
                        per_design=True)]
    return tuple(outs)


class YawMomentControl(ControlFamily):
    name = "yaw_moment_control"
    description = ("Direct yaw-moment control of a car: PI gains or synthesised controllers (H∞, μ, LQG, "
                   "MPC) tracking a neutral-steer yaw rate, judged on the nonlinear 9-DOF vehicle")
    equations = ("Eq. 3.107–3.111 (bicycle, M_z of Eq. 3.108), 3.116–3.125 (9-DOF, Dugoff tyres); ISO 7401, "
                 "FMVSS 126, ISO 3888-1")
    variables_optional = True
    parameters = (
        Parameter("mass", 1573.0, "kg", "vehicle mass m", domain=POSITIVE),
        Parameter("yaw_inertia", 2873.0, "kg*m^2", "yaw moment of inertia I_z", domain=POSITIVE),
        Parameter("lf", 1.1, "m", "CoG to front axle l_f", domain=POSITIVE),
        Parameter("lr", 1.58, "m", "CoG to rear axle l_r", domain=POSITIVE),
        Parameter("cf", 160e3, "N/rad", "front axle cornering stiffness C_f (both tyres)", domain=POSITIVE),
        Parameter("cr", 160e3, "N/rad", "rear axle cornering stiffness C_r (both tyres)", domain=POSITIVE),
        Parameter("track", 1.55, "m", "track width w (the brake forces' lever arm is w/2)", domain=POSITIVE),
        Parameter("speed", 80 / 3.6, "m/s", "nominal speed: the designs are made, and the manoeuvres "
                  "driven, at it", domain=POSITIVE),
        Parameter("speed_min", 15.0, "m/s", "lowest speed of the range μ is judged over", domain=POSITIVE),
        Parameter("speed_max", 35.0, "m/s", "highest speed of the range μ is judged over", domain=POSITIVE),
        Parameter("speed_points", 5, "", "speeds of the grid over [speed_min, speed_max] μ is computed at",
                  domain=COUNT),
        Parameter("friction", 0.9, "", "design road friction μ (dry road): bounds the brake moment",
                  domain=FRICTION),
        Parameter("spread", 0.3, "", "relative uncertainty of each cornering stiffness: C (1 ± spread)",
                  domain=SPREAD),
        Parameter("sideslip_limit", 0.05, "rad", "sideslip limit β_max: W_β = sideslip_weight / β_max, and "
                  "the pass mark of the nonlinear runs", domain=POSITIVE),
        Parameter("max_yaw_moment", 10759.0, "N*m", "brake-moment limit M_max (≤ μ m g w / 2): "
                  "W_u = effort_weight / M_max, and the saturation of the nonlinear runs", domain=POSITIVE),
        Parameter("steer_weight", "0.02/(s/10 + 1)", "", "W_δ: road-wheel steer (rad) per unit driver "
                  "input, strictly proper", parse=_steer_weight),
        Parameter("tracking_weight", "20*(s/20 + 1)/(s/2 + 1)", "", "W_e on the yaw-rate error (per "
                  "rad/s): 0.05 rad/s allowed at low frequency, 0.5 rad/s above 20 rad/s",
                  parse=weight_parser("tracking_weight")),
        Parameter("sideslip_weight", "10", "", "shape of W_β = shape / β_max: 10 asks the linear loop for "
                  "β_max / 10 at the design steer, which the FMVSS 126 sine (6.5 A) exceeds about 7 times",
                  parse=weight_parser("sideslip_weight")),
        Parameter("effort_weight", "(s/30 + 1)/(s/300 + 1)", "", "shape of W_u (1 at the brake-moment "
                  "limit; rising above the brakes' bandwidth)", parse=weight_parser("effort_weight")),
        Parameter("yaw_rate_noise", 0.005, "rad/s", "yaw-rate sensor noise n_r", domain=POSITIVE),
        Parameter("sideslip_noise", 0.01, "rad", "sideslip estimate noise n_β", domain=POSITIVE),
        Parameter("reference_lag", 0.0, "s", "time constant of the reference model 1/(τ s + 1) in the "
                  "tracking weight (0: none)", domain=NON_NEGATIVE),
        Parameter("measurements", "yaw_rate_error, sideslip", "", "what the controller reads",
                  parse=_measurements),
        Parameter("surfaces", "dry_road, wet_grass, loose_soil", "", "road surfaces the designs are "
                  "judged on", parse=names_parser(SURFACES, "surface")),
        Parameter("manoeuvres", "step_steer, sine_with_dwell, double_lane_change", "", "manoeuvres the "
                  "designs are judged in", parse=names_parser(tuple(MANOEUVRES), "manoeuvre")),
        Parameter("sample_time", 0.01, "s", "controller sample time in the nonlinear runs (ZOH)",
                  domain=SAMPLE_TIME),
        *GAINS,
    )
    outputs = (
        Output("tracking_rms", "rad/s", "RMS yaw-rate error r_ref − r, white driver steer through W_δ"),
        Output("sideslip_rms", "rad", "RMS sideslip β"),
        Output("yaw_moment_rms", "N*m", "RMS yaw moment M_z"),
        Output("tracking_rms_worst", "rad/s", "largest RMS yaw-rate error over the stiffness corners"),
        Output("sideslip_rms_worst", "rad", "largest RMS sideslip over the stiffness corners"),
        Output("yaw_moment_rms_worst", "N*m", "largest RMS yaw moment over the stiffness corners"),
        Output("spectral_abscissa", "1/s", "largest real part of the closed-loop poles, nominal and "
               "stiffness corners (< 0: stable)"),
        Output("hinf_norm", "", "nominal closed-loop H∞ norm of the weighted plant at the nominal speed",
               per_design=True),
        Output("mu_rs_peak", "", "peak μ upper bound, robust stability, worst speed of the grid",
               per_design=True),
        Output("mu_rp_peak", "", "peak μ upper bound, robust performance, worst speed of the grid",
               per_design=True),
        Output("mu_rp_nominal_speed", "", "peak μ_RP upper bound at the nominal speed", per_design=True),
        Output("peak_sideslip", "rad", "largest |β| of the nonlinear runs", per_design=True),
        Output("peak_yaw_rate_error", "rad/s", "largest |r − r_ref| of the nonlinear runs", per_design=True),
        Output("spins", "", "nonlinear runs in which the vehicle spun", per_design=True),
        Output("fmvss126_failures", "", "judged surfaces on which the sine with dwell fails FMVSS 126",
               per_design=True),
        Output("cones_hit", "", "judged surfaces on which the lane change hits a cone", per_design=True),
        *_judged_outputs(),
    )

    # ------------------------------------------------------------ set-up
    def validate(self, parameters: Mapping[str, Any], variables: Sequence[str]) -> None:
        tunable = {p.name for p in GAINS}
        fixed = sorted(set(variables) - tunable)
        if fixed:
            raise ValueError(f"{', '.join(fixed)} cannot be a decision variable of {self.name}; "
                             f"allowed: {', '.join(sorted(tunable))} (the controller gains)")
        values = {**parameters, **{v: 0.0 for v in variables}}
        bound = brake_moment_bound(values)
        if float(values["max_yaw_moment"]) > bound * (1 + 1e-9):
            raise ValueError(f"max_yaw_moment = {float(values['max_yaw_moment']):g} N*m exceeds μ m g w / 2 "
                             f"= {bound:.6g} N*m, the most differential braking can make")
        if not float(values["speed_min"]) <= float(values["speed"]) <= float(values["speed_max"]):
            raise ValueError(f"speed = {float(values['speed']):g} m/s must lie in [speed_min, speed_max] = "
                             f"[{float(values['speed_min']):g}, {float(values['speed_max']):g}] m/s")
        self.structure({**parameters, **{v: np.zeros(1) for v in variables}})

    def setup(self, problem: Problem, design: Mapping[str, Any] | None = None) -> YawSetup:
        """The weighted generalised plant ``P`` at the nominal speed (inputs ``(driver_steer,
        yaw_rate_noise, sideslip_noise, yaw_moment)``, outputs the three weighted performance signals
        and the measurements, :func:`plant.generalised_plant`) and what the metrics need."""
        from workbench.problems.yaw_moment_control.judge import MEASUREMENTS
        from workbench.problems.yaw_moment_control.plant import CONTROLS, generalised_plant

        v = problem.parameters
        values = self.design_values(problem, design)
        bike, w, speed = vehicle(v), weights(v), float(v["speed"])
        grid = np.linspace(float(v["speed_min"]), float(v["speed_max"]), int(v["speed_points"]))
        return YawSetup(plant=generalised_plant(bike, speed, w), nmeas=len(MEASUREMENTS), ncon=len(CONTROLS),
                        measurements=MEASUREMENTS, controls=CONTROLS, design_values=values,
                        hinf_output="hinf_norm", mpc_preview=False, vehicle=bike, speed=speed,
                        speeds=tuple(float(s) for s in np.unique(np.append(grid, speed))), weights=w,
                        spread=float(v["spread"]), sideslip_limit=float(v["sideslip_limit"]),
                        max_yaw_moment=float(v["max_yaw_moment"]), sample_time=float(v["sample_time"]),
                        surfaces=_split(v["surfaces"]), manoeuvres=_split(v["manoeuvres"]),
                        nonlinear=nonlinear_vehicle(v))

    # ----------------------------------------------------- per candidate
    @staticmethod
    def structure(values: Mapping[str, Any]) -> FixedStructure:
        """PI on the yaw-rate error (the terms whose gains are variables or non-zero) and a proportional
        sideslip gain when ``kb`` is; none of them: ``kp = 0``, the uncontrolled vehicle."""
        from workbench.control.fixed_structure import PID, Channel, FixedStructure, gain_present
        from workbench.problems.yaw_moment_control.judge import MEASUREMENTS
        from workbench.problems.yaw_moment_control.plant import CONTROLS

        error, sideslip = MEASUREMENTS
        terms = "".join(t for t in "pi" if gain_present(values[f"k{t}"]))
        channels = [Channel(error, CONTROLS[0], PID(terms or "p"))]
        if gain_present(values["kb"]):
            channels.append(Channel(sideslip, CONTROLS[0], PID("p")))
        return FixedStructure(MEASUREMENTS, CONTROLS, tuple(channels))

    @staticmethod
    def gains(values: Mapping[str, Any], structure: FixedStructure) -> Any:
        """The gain vector (SI), NumPy ``(n, g)`` or CasADi."""
        import casadi as ca

        from workbench.problems.yaw_moment_control.judge import MEASUREMENTS

        error, sideslip = MEASUREMENTS
        parameter = {f"{error}.kp": "kp", f"{error}.ki": "ki", f"{sideslip}.kp": "kb"}
        cols = [values[parameter[name]] for name in structure.names]
        if any(bk.is_symbolic(c) for c in cols):
            return ca.vertcat(*cols)
        return np.column_stack(np.broadcast_arrays(*[np.atleast_1d(np.asarray(c, float)) for c in cols]))

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        plants = _loop_plants(_plant_key(values))
        structure = self.structure(values)
        gains = self.gains(values, structure)
        return loop_outputs(plants, [structure.loop_matrices(gains, p) for p in plants])

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        check = DomainCheck(values, n)
        abscissa = np.asarray(outputs["spectral_abscissa"], dtype=float)
        check.require(abscissa < 0, np.maximum(abscissa, 0) + 1.0,
                      lambda i: f"closed loop unstable at a stiffness corner (pole with real part "
                                f"{abscissa[i]:.4g} 1/s)")
        return check.result()

    # ------------------------------------------------------- per design
    def measure_controller(self, setup: YawSetup, design: Design) -> tuple[dict[str, Any], Design]:
        """The loop's linear metrics over the speed grid and the nonlinear runs, with the μ curves and the
        judged responses."""
        metrics, mu, responses = design_metrics(setup, design.controller.system())
        return metrics, replace(design, mu=mu, time_response=responses)

    def measure_mpc(self, setup: YawSetup, design: Design, seed: int) -> tuple[dict[str, Any], Design]:
        """An MPC design by the nonlinear runs only (:func:`mpc_metrics`); one with preview is refused: the
        judge knows no steer ahead (the lane-change driver steers in closed loop)."""
        if design.mpc.preview:
            raise ValueError("the yaw-moment MPC has no steer preview (the judge knows no steer ahead: the "
                             "lane-change driver steers in closed loop); set preview = false")
        metrics, responses, reported = mpc_metrics(setup, design.mpc)
        return metrics, replace(design, time_response=responses, reported={**design.reported, **reported})

    # ------------------------------------------------------------ report
    def design_section(self, problem: Problem, results: Any) -> DesignSection | None:
        """The designs side by side: table, yaw rate and sideslip against time with the reference and the
        sideslip limit, the β–β̇ phase plane, friction-ellipse use, the understeer characteristic, the
        singular values of the weighted loops and μ_RP over frequency (upper and lower bounds, μ = 1)."""

        best = self.best_designs(problem, results)
        if not best:
            return None
        setup = self.setup(problem)
        rows = [DesignRow(solver, {**{c.key: r.outputs.get(c.key) for c in DESIGN_COLUMNS},
                                   "order": r.design.controller.order
                                   if r.design is not None and r.design.controller is not None else None})
                for solver, r in best.items()]
        colors = design_colors(best)
        responses = {s: r.design.time_response for s, r in best.items()
                     if r.design is not None and r.design.time_response is not None}
        figures = response_figures(setup, responses, colors)
        sigma = sigma_plot(best, "spectral_abscissa", setup, colors)
        mu = mu_plot(best, f"real stiffness blocks ±{100 * setup.spread:g} %, complex performance block; "
                     "balanced D-scaling upper bound; at each frequency the largest upper bound over the "
                     f"speeds {', '.join(f'{s:.3g}' for s in setup.speeds)} m/s, and the lower bound at that "
                     "speed", colors)
        figures += [f for f in (sigma, mu) if f is not None]
        # a design passes the sideslip column when its peak |β| stays below the spec's limit
        columns = tuple(replace(c, below=setup.sideslip_limit) if c.key == "peak_sideslip" else c
                        for c in DESIGN_COLUMNS) + (Column("order", "order"),)
        intro = DESIGN_INTRO.format(speed=setup.speed, limit=math.degrees(setup.sideslip_limit),
                                    surfaces=", ".join(setup.surfaces), moment=setup.max_yaw_moment,
                                    sample=1e3 * setup.sample_time)
        return DesignSection(intro, columns, tuple(rows), tuple(figures))


#: The design table; the μ peaks pass below 1 (the whole stiffness set holds).
DESIGN_COLUMNS = tuple(Column(key, heading, unit, below=1.0 if key.startswith("mu_") else None)
                       for key, heading, unit in (
    ("hinf_norm", "H∞ nominal", ""), ("mu_rs_peak", "μ RS peak (grid)", ""),
    ("mu_rp_peak", "μ RP peak (grid)", ""), ("mu_rp_nominal_speed", "μ RP peak (nominal speed)", ""),
    ("tracking_rms", "RMS r error", "rad/s"),
    ("peak_sideslip", "peak |β|", "rad"), ("peak_yaw_rate_error", "peak |r − r_ref|", "rad/s"),
    ("spins", "spins", ""), ("cones_hit", "cones hit", ""), ("fmvss126_failures", "FMVSS 126 fails", ""),
    *((f"swd_ratio_1s_{s}", f"SWD ratio 1 s, {s}", "") for s in ("dry_road", "wet_grass", "loose_soil")),
    *((f"swd_ratio_175s_{s}", f"SWD ratio 1.75 s, {s}", "") for s in ("dry_road", "wet_grass", "loose_soil")),
))
DESIGN_INTRO = (
    "The best run of each solver, measured on one loop: the linear bicycle at {speed:.4g} m/s for the norms "
    "(H∞: the nominal weighted loop; μ: upper bounds with the cornering stiffnesses uncertain, the "
    "largest upper bound over the speed grid, and at the nominal speed alone, where a μ-synthesis certifies "
    "its design; < 1 holds for the whole set) and the nonlinear 9-DOF vehicle "
    "with Dugoff tyres for the rest, the controller sampled every {sample:g} ms (zero-order hold), its "
    "demand saturated at {moment:.4g} N m and realised by differential braking, in the ISO 7401 step steer, "
    "the FMVSS 126 sine with dwell (6.5 A, coasting) and the ISO 3888-1 double lane change on {surfaces}. "
    "The reference is the neutral-steer yaw rate V δ / L limited to μ g / V. Sideslip limit {limit:.3g}°; "
    "FMVSS 126 asks for yaw-rate ratios ≤ 0.35 at 1 s and ≤ 0.20 at 1.75 s after the end of steer and a "
    "lateral displacement ≥ 1.83 m. —: not measured (the surface is not judged, or the vehicle spun).")


# ------------------------------------------------------------------ per-design metrics
#: μ upper bound of the per-design metrics (:func:`workbench.control.robust.mu_bounds`): the balanced
#: D-scaling bound at every frequency, with the real stiffness blocks covered as complex scalars. The
#: D–G LMI of mixed μ (``"auto"``: at the 8 largest points) is 1–3 % lower on these loops but costs
#: 0.7 s a frequency; on the flat low-frequency plateau of μ_RP it lowers only the points it visits,
#: so its curve has steps and its peak is the balanced bound anyway.
MU_UPPER = "balanced"
MU_OMEGA = np.logspace(-1, 3, 200)  # rad/s


def _mu_over_speeds(setup: YawSetup, k: control.StateSpace,
                    omega: np.ndarray) -> tuple[dict[str, float], MuCurve | None]:
    """Peak μ upper bounds (RS, RP) at every grid speed; the curve is the pointwise largest upper bound, with
    the RP lower bound at the speed that has it at each frequency (a lower bound of that speed's μ, hence
    of the largest μ over the speeds: one lower-bound sweep per design, not one per speed)."""
    from workbench.control.robust import loop_mu

    rs_all, rp_all, nominal_rp = [], [], math.nan
    for speed in setup.speeds:
        curves = loop_mu(k, setup.uncertain_plant(speed), omega, MU_UPPER, lower=False)
        if curves is None:
            return {"mu_rs_peak": math.inf, "mu_rp_peak": math.inf, "mu_rp_nominal_speed": math.nan}, None
        rs_all.append(curves.rs_upper)
        rp_all.append(curves.rp_upper)
        if speed == setup.speed:
            nominal_rp = float(np.max(rp_all[-1]))
    rs, rp = np.max(rs_all, axis=0), np.max(rp_all, axis=0)
    worst = np.argmax(rp_all, axis=0)
    rp_lower = np.empty_like(rp)
    for i, speed in enumerate(setup.speeds):
        if (at := worst == i).any():
            rp_lower[at] = loop_mu(k, setup.uncertain_plant(speed), omega[at], MU_UPPER).rp_lower
    return ({"mu_rs_peak": float(rs.max()), "mu_rp_peak": float(rp.max()), "mu_rp_nominal_speed": nominal_rp},
            MuCurve(omega, rs_upper=rs, rp_upper=rp, rp_lower=rp_lower))


def judged_outputs(setup: YawSetup, runs: Sequence[ClosedLoopRun]) -> dict[str, float]:
    """The nonlinear outputs of the judged runs (NaN for what was not judged or is undefined)."""
    out = {o.name: math.nan for o in _judged_outputs()}
    for run in runs:
        m, short, surface = run.metrics, MANOEUVRES[run.manoeuvre.kind], run.surface
        out[f"{short}_yaw_rate_error_{surface}"] = m.peak_yaw_rate_error
        out[f"{short}_sideslip_{surface}"] = m.peak_sideslip
        if m.sine_with_dwell is not None:
            swd = m.sine_with_dwell
            out[f"swd_ratio_1s_{surface}"], out[f"swd_ratio_175s_{surface}"] = swd.yaw_rate_ratios
            out[f"swd_displacement_{surface}"] = swd.lateral_displacement
        if m.lane_change is not None:
            out[f"dlc_cones_{surface}"] = float(m.lane_change.cones_hit)
    swd_runs = [r.metrics.sine_with_dwell for r in runs if r.metrics.sine_with_dwell is not None]
    lanes = [r.metrics.lane_change for r in runs if r.metrics.lane_change is not None]
    return {**out, "peak_sideslip": max(r.metrics.peak_sideslip for r in runs),
            "peak_yaw_rate_error": max(r.metrics.peak_yaw_rate_error for r in runs),
            "spins": float(sum(r.metrics.spun for r in runs)),
            "fmvss126_failures": float(sum(not s.passes for s in swd_runs)) if swd_runs else math.nan,
            "cones_hit": float(sum(lane.cones_hit for lane in lanes)) if lanes else math.nan}


#: Signals of the judged runs kept for the report (:data:`ClosedLoopRun` field names).
KEPT_SIGNALS = ("yaw_rate", "reference", "sideslip", "sideslip_rate", "lateral_acceleration", "steer")


def sampled_runs(runs: Sequence[ClosedLoopRun], understeer: tuple[np.ndarray, np.ndarray]) -> SampledResponse:
    """The judged runs on one time grid (:data:`PLOT_STEP`), NaN after a run ended: signals
    ``"<manoeuvre>/<surface>/<signal>"``, the tyres' friction-ellipse usage ``".../usage_<wheel>"``, and
    the understeer characteristic ``"understeer/lateral_acceleration"``, ``"understeer/steer"`` (as
    sampled, NaN-padded)."""
    from workbench.models.handling import WHEELS

    end = max(float(r.time[-1]) for r in runs)
    t = np.arange(0.0, end + PLOT_STEP / 2, PLOT_STEP)

    def on_grid(time: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.where(t <= time[-1], np.interp(t, time, y), np.nan)

    signals = {}
    for run in runs:
        tag = f"{run.manoeuvre.kind}/{run.surface}"
        signals |= {f"{tag}/{name}": on_grid(run.time, getattr(run, name)) for name in KEPT_SIGNALS}
        signals |= {f"{tag}/usage_{wheel}": on_grid(run.time, run.friction_usage[:, i])
                    for i, wheel in enumerate(WHEELS)}
    ay, steer = understeer
    keep = np.linspace(0, ay.size - 1, min(ay.size, t.size)).astype(int)
    for name, y in (("lateral_acceleration", ay), ("steer", steer)):
        padded = np.full(t.size, np.nan)
        padded[:keep.size] = y[keep]
        signals[f"understeer/{name}"] = padded
    return SampledResponse(t, signals)


def design_metrics(setup: YawSetup, controller: control.LTI
                   ) -> tuple[dict[str, float], MuCurve | None, SampledResponse | None]:
    """Every output of :class:`YawMomentControl` for one controller (NaN where the loop is unstable), the
    μ curve and the judged responses the report draws (None when the loop is unstable)."""
    import control

    from workbench.control.hinf import lower_lft
    from workbench.control.norms import hinf_norm
    from workbench.control.stationary import closed_loop_matrices, controller_matrices
    from workbench.problems.yaw_moment_control import judge
    from workbench.problems.yaw_moment_control.plant import stiffness_vertices, stochastic_plant

    out = {o.name: math.nan for o in YawMomentControl.outputs}
    k = control.ss(controller)
    plants = [stochastic_plant(p, setup.speed, setup.weights)
              for p in (setup.vehicle, *stiffness_vertices(setup.vehicle, setup.spread))]
    matrices = controller_matrices(k, setup.nmeas, setup.ncon)
    out.update({name: float(v) for name, v in
                loop_outputs(plants, [closed_loop_matrices(p, *matrices) for p in plants]).items()})
    if out["spectral_abscissa"] >= 0:
        return out, None, None
    out["hinf_norm"] = hinf_norm(lower_lft(setup.plant, k, setup.nmeas, setup.ncon)).norm
    mu, curve = _mu_over_speeds(setup, k, MU_OMEGA)
    out.update(mu)
    judged, responses = judged_design(setup, judge.lti_controller(*matrices, setup.sample_time))
    return {**out, **judged}, curve, responses


def judged_design(setup: YawSetup, controller: YawController) -> tuple[dict[str, float], SampledResponse]:
    """The nonlinear outputs of one sampled controller (:func:`judged_outputs` of its runs in the spec's
    manoeuvres on its surfaces) and the responses the report draws (:func:`sampled_runs`)."""
    from workbench.problems.yaw_moment_control import judge

    manoeuvres = [m for m in judge.standard_manoeuvres(setup.nonlinear, setup.speed)
                  if m.kind in setup.manoeuvres]
    wheelbase = float(setup.vehicle.lf + setup.vehicle.lr)
    runs = judge.judge(controller, setup.nonlinear, manoeuvres, setup.surfaces, reference_wheelbase=wheelbase,
                       max_yaw_moment=setup.max_yaw_moment)
    understeer = judge.understeer_characteristic(controller, setup.nonlinear, setup.surfaces[0], setup.speed,
                                                 reference_wheelbase=wheelbase,
                                                 max_yaw_moment=setup.max_yaw_moment)
    return judged_outputs(setup, runs), sampled_runs(runs, understeer)


def mpc_metrics(setup: YawSetup, design: MpcDesign
                ) -> tuple[dict[str, float], SampledResponse, dict[str, float]]:
    """Every output of :class:`YawMomentControl` for an MPC design, by simulation only, the judged
    responses, and the QP statistics (``mpc_steps``, ``osqp_failures``, ``mean_iterations``).

    The MPC runs every ``design.dt`` (not the spec's ``sample_time``) on :meth:`YawSetup.mpc_model`; it
    is not LTI, so the linear outputs (RMS by Lyapunov, spectral abscissa, H∞ norm, μ) are undefined:
    NaN, stored as None."""
    from workbench.problems.yaw_moment_control.mpc import MpcYawController

    controller = MpcYawController(design, setup.mpc_model(design.dt))
    judged, responses = judged_design(setup, controller)
    stats = controller.statistics
    out = {o.name: math.nan for o in YawMomentControl.outputs}
    reported = {"mpc_steps": float(stats.steps), "osqp_failures": float(stats.failures),
                "mean_iterations": stats.iterations / max(stats.steps, 1)}
    return {**out, **judged}, responses, reported


# ------------------------------------------------------------------ report figures
def response_figures(setup: YawSetup, responses: Mapping[str, SampledResponse],
                     colors: Mapping[str, str]) -> list[LinePlot]:
    """Yaw rate (with the reference) and sideslip against time per manoeuvre on the lowest-friction
    judged surface, the β–β̇ phase plane and the tyres' friction-ellipse use in the sine with dwell there,
    and the understeer characteristic on the first surface."""
    from workbench.models.handling import SURFACES as FRICTIONS
    from workbench.models.handling import WHEELS

    if not responses:
        return []
    surface = min(setup.surfaces, key=lambda s: FRICTIONS[s])
    figures = []
    for kind in setup.manoeuvres:
        tag = f"{kind}/{surface}"
        curves = {s: Curve(r.t, r.signals[f"{tag}/yaw_rate"]) for s, r in responses.items()}
        references = {s: Curve(r.t, r.signals[f"{tag}/reference"], "reference") for s, r in responses.items()}
        first = next(iter(references.values()))
        if all(np.array_equal(c.x, first.x) and np.array_equal(c.y, first.y) for c in references.values()):
            references = {"reference": first}  # an open-loop steer: one reference for every design
        else:
            references = {f"{s} reference": c for s, c in references.items()}
        figures.append(LinePlot(f"Yaw rate in the {kind.replace('_', ' ')} on {surface} (μ = "
                                f"{FRICTIONS[surface]:g}) with the neutral-steer reference (dashed; one per "
                                "design when the driver steers in closed loop).", curves | references,
                                xlabel="time (s)", ylabel="r (rad/s)", xscale="linear", yscale="linear",
                                colors=colors))
        t = next(iter(responses.values())).t
        bound = np.degrees(setup.sideslip_limit)  # angles drawn in degrees, as the report shows them
        limit = {f"limit ±{bound:.3g}°": Curve([t[0], t[-1], np.nan, t[0], t[-1]],
                                               [bound] * 2 + [np.nan] + [-bound] * 2, "reference")}
        figures.append(LinePlot(f"Sideslip in the {kind.replace('_', ' ')} on {surface}; the sideslip limit "
                                f"(dashed) is ±{bound:.3g}° ({setup.sideslip_limit:g} rad).",
                                {s: Curve(r.t, np.degrees(r.signals[f"{tag}/sideslip"]))
                                 for s, r in responses.items()}
                                | limit, xlabel="time (s)", ylabel="β (°)", xscale="linear",
                                yscale="linear", colors=colors))
    if "sine_with_dwell" in setup.manoeuvres:
        tag = f"sine_with_dwell/{surface}"
        figures.append(LinePlot(f"β–β̇ phase plane in the sine with dwell on {surface}: a trajectory that "
                                "leaves the origin's neighbourhood is a vehicle losing its stability.",
                                {s: Curve(np.degrees(r.signals[f"{tag}/sideslip"]),
                                          np.degrees(r.signals[f"{tag}/sideslip_rate"]))
                                 for s, r in responses.items()}, xlabel="β (°)", ylabel="β̇ (°/s)",
                                xscale="linear", yscale="linear", colors=colors))
        for wheel in WHEELS:
            figures.append(LinePlot(f"Friction-ellipse use of the {wheel.replace('_', ' ')} tyre in the sine "
                                    f"with dwell on {surface} (1: the tyre saturates).",
                                    {s: Curve(r.t, r.signals[f"{tag}/usage_{wheel}"])
                                     for s, r in responses.items()}, xlabel="time (s)",
                                    ylabel="usage (–)", xscale="linear", yscale="linear", colors=colors))
    figures.append(LinePlot(f"Understeer characteristic on {setup.surfaces[0]}: road-wheel steer against "
                            f"lateral acceleration in a slowly increasing steer at {setup.speed:.4g} m/s "
                            "(a neutral-steer vehicle has slope L / V², here in degrees).",
                            {s: Curve(r.signals["understeer/lateral_acceleration"],
                                      np.degrees(r.signals["understeer/steer"]))
                             for s, r in responses.items()},
                            xlabel="a_y (m/s²)", ylabel="δ (°)", xscale="linear", yscale="linear",
                            colors=colors))
    return figures
