"""Active-suspension control family (book Sec. 5.4, Eq. 5.49–5.52).

One physical loop (:mod:`workbench.problems.active_suspension.loop`: the quarter car, the nominal
actuator, a controller reading suspension deflection and body acceleration)
judged two ways:

- **per candidate** (vectorised, CasADi-differentiable): the gains of a
  fixed-structure controller (:mod:`workbench.control.fixed_structure`, the
  book's ICA "country" [KP, KI, KD], Eq. 5.35) are decision variables; the exact
  RMS responses on an ISO 8608 road (:mod:`workbench.problems.active_suspension.stochastic`) and
  the closed-loop spectral abscissa are the outputs any solver optimises;
- **per design** (:meth:`ActiveSuspension.finish`, once per finished run):
  every controller — fixed-structure or synthesised (H∞, μ, LQG: the design
  solvers of :mod:`workbench.solvers.control_designs`) — gets the same
  metrics: the nominal weighted H∞ norm at the spec's blend β, μ for robust
  stability and performance with the actuator uncertainty
  (:mod:`workbench.control.robust`), the worst-case gain, peaks on the
  reference bump (:mod:`workbench.problems.active_suspension.response`) and the H2 bound
  (:mod:`workbench.problems.active_suspension.h2`): how close the design's comfort comes to the
  best any controller achieves at its road-holding level.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench.figures import BodePlot, Column, Curve, DesignRow, DesignSection, Figure, LinePlot
from workbench.models import backend as bk
from workbench.models.vehicle import GRAVITY
from workbench.problems.base import (
    FRACTION,
    POSITIVE,
    REAL,
    TYRE_LOAD_RATIO_LIMIT,
    ControlFamily,
    ControlSetup,
    Domain,
    DomainCheck,
    Output,
    Parameter,
    Problem,
    weight_parser,
)
from workbench.problems.design_section import design_colors, mu_plot, sigma_plot
from workbench.result import Design, MuCurve

if TYPE_CHECKING:  # python-control is imported when a model runs, not when the CLI starts
    import control

    from workbench.control.fixed_structure import FixedStructure
    from workbench.control.mpc import DiscreteModel
    from workbench.control.uncertainty import UncertainPlant
    from workbench.problems.active_suspension.plant import QuarterCarParams
    from workbench.problems.active_suspension.stochastic import RoadPlant

CARS = ("reference", "book")  # QuarterCarParams.reference(), .book()
PLANT_OUTPUTS = ("xb", "sd", "ab", "tyre_deflection", "fs")
#: The blocks of Δ a spec may pull out (each 1x1): the actuator (complex, Act = ActNom (1 + Wunc Δ)), the
#: sprung mass and the damper (real, ±20 %: ``uncertain_plant.uncertain_suspension_plant``).
UNCERTAINTY_BLOCKS = {"actuator": "an actuator input and output", "mass": "a real sprung-mass parameter",
                      "damper": "a real damping parameter"}


def _car(name: str) -> QuarterCarParams:
    from workbench.problems.active_suspension.plant import QuarterCarParams

    return getattr(QuarterCarParams, name)()


def _measurements(text: Any) -> str:
    from workbench.problems.active_suspension import loop

    names = [n.strip() for n in str(text).split(",") if n.strip()]
    for n in names:
        if n not in PLANT_OUTPUTS:
            raise ValueError(f"{n!r} is not an output of the plant; allowed: {', '.join(PLANT_OUTPUTS)}")
    if tuple(names) != loop.MEASUREMENTS:
        raise ValueError(f"the designs measure exactly {', '.join(loop.MEASUREMENTS)} (in that order); "
                         f"got {', '.join(names) or 'nothing'}")
    return ", ".join(names)


def _uncertainty(text: Any) -> str:
    """``"actuator"``, ``"actuator, mass, damper"``, ``"actuator:1x1"``: the blocks of Δ (and their sizes)."""
    blocks = []
    for item in [b.strip() for b in str(text).split(",") if b.strip()]:
        name, _, size = item.partition(":")
        name = name.strip()
        if name not in UNCERTAINTY_BLOCKS:
            raise ValueError(f"unknown uncertainty block {name!r}; allowed: {', '.join(UNCERTAINTY_BLOCKS)}")
        if size and size.replace(" ", "") != "1x1":
            raise ValueError(f"uncertainty block {name!r} is 1x1 ({UNCERTAINTY_BLOCKS[name]}); "
                             f"got {size.strip()!r}")
        if name in blocks:
            raise ValueError(f"uncertainty block {name!r} is named twice")
        blocks.append(name)
    if not blocks:
        raise ValueError(f"needs at least one uncertainty block; allowed: {', '.join(UNCERTAINTY_BLOCKS)}")
    return ", ".join(blocks)


@dataclass(frozen=True, kw_only=True)
class SuspensionSetup(ControlSetup):
    """What a design needs from the spec: the generalised plant (:class:`ControlSetup`) and the car,
    road, weights and uncertainty the family's metrics use. ``beta`` is the blend in effect (the
    spec's, or a design preset's: the family's design parameter)."""

    car: QuarterCarParams
    road_class: str
    speed: float
    road_seconds: float
    beta: float
    actuator_weight: str
    handling_target: str
    comfort_target: str
    uncertainty_weight: str
    uncertainty: tuple[str, ...]  # the blocks of Δ, by name

    def uncertain_plant(self, beta: float | None = None) -> UncertainPlant:
        """The spec's plant with its uncertainty blocks pulled out, for blend ``beta`` (spec's by default)."""
        from workbench.control.weights import parse_transfer_function
        from workbench.problems.active_suspension.uncertain_plant import uncertain_suspension_plant

        return uncertain_suspension_plant(
            self.beta if beta is None else beta, self.car, blocks=self.uncertainty,
            w_unc=parse_transfer_function(self.uncertainty_weight),
            w_act=parse_transfer_function(self.actuator_weight),
            target_sd=parse_transfer_function(self.handling_target),
            target_ab=parse_transfer_function(self.comfort_target))

    def stochastic_plant(self) -> RoadPlant:
        """The car driven by the white road velocity of the spec's road and speed
        (:func:`~workbench.problems.active_suspension.stochastic.road_plant`): outputs ``ab``,
        ``sd``, ``tyre_load``, ``force``, ``command``; measurements ``(sd, ab)`` with their noise."""
        from workbench.problems.active_suspension import stochastic

        intensity = stochastic.road_intensity(self.road_class, self.speed)
        return stochastic.road_plant(self.car, intensity=intensity)

    def mpc_model(self, dt: float) -> DiscreteModel:
        """The MPC's prediction model at ``dt``
        (:func:`~workbench.problems.active_suspension.mpc.prediction_model`): outputs ``ab``, ``sd``,
        ``tyre_deflection`` (m), ``fs`` (N); the road as the measured disturbance."""
        from workbench.problems.active_suspension.mpc import prediction_model

        return prediction_model(self.car, dt)


#: gain name in :class:`FixedStructure` → (parameter prefix, scaled by the force unit)
GAIN_PARAMETERS = {"kp": ("kp", True), "ki": ("ki", True), "kd": ("kd", True), "k": ("k", True),
                   "z": ("zero", False), "p": ("pole", False)}

GAINS = (
    Parameter("kp_sd", 0.0, "N/m", "proportional gain on suspension deflection (KP)", domain=REAL),
    Parameter("ki_sd", 0.0, "N/(m*s)", "integral gain on suspension deflection (KI)", domain=REAL),
    Parameter("kd_sd", 0.0, "N*s/m", "derivative gain on suspension deflection (KD)", domain=REAL),
    Parameter("kp_ab", 0.0, "N*s^2/m", "proportional gain on body acceleration", domain=REAL),
    Parameter("ki_ab", 0.0, "N*s/m", "integral gain on body acceleration (skyhook-like)", domain=REAL),
    Parameter("kd_ab", 0.0, "N*s^3/m", "derivative gain on body acceleration", domain=REAL),
    Parameter("k_sd", 0.0, "N/m", "lead–lag k (s/z + 1)/(s/p + 1) on suspension deflection: gain k",
              domain=REAL),
    Parameter("zero_sd", 10.0, "1/s", "lead–lag zero z on suspension deflection (rad/s)", domain=POSITIVE),
    Parameter("pole_sd", 100.0, "1/s", "lead–lag pole p on suspension deflection (rad/s)", domain=POSITIVE),
    Parameter("k_ab", 0.0, "N*s^2/m", "lead–lag k (s/z + 1)/(s/p + 1) on body acceleration: gain k",
              domain=REAL),
    Parameter("zero_ab", 10.0, "1/s", "lead–lag zero z on body acceleration (rad/s)", domain=POSITIVE),
    Parameter("pole_ab", 100.0, "1/s", "lead–lag pole p on body acceleration (rad/s)", domain=POSITIVE),
)


class ActiveSuspension(ControlFamily):
    name = "active_suspension"
    description = ("Active quarter-car suspension: fixed-structure gains or synthesised controllers "
                   "(H∞, μ, LQG, MPC) judged on one loop")
    equations = ("Eq. 5.49–5.52 (plant), 5.35 (ICA country [KP, KI, KD]); ISO 8608 road, ISO 2631-1 Wk; "
                 "MathWorks Robust Control Toolbox example 'Robust Control of Active Suspension'")
    variables_optional = True
    parameters = (
        Parameter("car", "reference", "", "quarter-car parameter set: reference (300/60 kg, "
                  "16/190 kN/m) or book (400/50 kg, 15/200 kN/m)", tuple(CARS)),
        Parameter("road_class", "C", "", "ISO 8608 road class for the RMS responses", tuple("ABCDEFGH")),
        Parameter("speed", 20.0, "m/s", "forward speed over the random road", domain=POSITIVE),
        Parameter("road_seconds", 20.0, "s", "length of the synthesised ISO 8608 road a design that is not "
                  "LTI (MPC) is simulated on for its RMS values", domain=Domain(1.0, 600.0)),
        Parameter("beta", 0.5, "", "blend of the weighted H∞ and μ metrics: 0.01 comfort … 0.99 handling",
                  domain=FRACTION),
        Parameter("actuator_weight", "0.8*(s + 50)/(s + 500)", "", "Wact, control effort weight",
                  parse=weight_parser("actuator_weight")),
        Parameter("handling_target", "0.04*(s/8 + 1)/(s/80 + 1)", "", "road → sd target; Wsd = β/target",
                  parse=weight_parser("handling_target")),
        Parameter("comfort_target", "0.4*(s/0.45 + 1)/(s/150 + 1)", "", "road → ab target; "
                  "Wab = (1 − β)/target", parse=weight_parser("comfort_target")),
        Parameter("uncertainty_weight", "(3*s + 46.2910049886276*0.4)/(s + 46.2910049886276)", "",
                  "Wunc of Act = ActNom (1 + Wunc Δ): makeweight(0.40, 15, 3)",
                  parse=weight_parser("uncertainty_weight")),
        Parameter("uncertainty", "actuator", "", "blocks of Δ: actuator (complex), mass, damper (real ±20 %)",
                  parse=_uncertainty),
        Parameter("measurements", "sd, ab", "", "measured plant outputs the controller reads",
                  parse=_measurements),
        Parameter("derivative_filter", 0.002, "s", "time constant τ of the derivative terms s/(τ s + 1)",
                  domain=POSITIVE),
        *GAINS,
    )
    outputs = (
        Output("accel_rms", "m/s^2", "RMS body acceleration on the ISO 8608 road"),
        Output("accel_wk_rms", "m/s^2", "ISO 2631-1 Wk weighted RMS body acceleration"),
        Output("travel_rms", "m", "RMS suspension deflection"),
        Output("travel_3sigma", "m", "3 x RMS suspension deflection, compared with the rattle space"),
        Output("tyre_load_rms", "N", "RMS dynamic tyre load"),
        Output("tyre_load_ratio", "", "RMS dynamic tyre load / static wheel load",
               limit=TYRE_LOAD_RATIO_LIMIT),
        Output("force_rms", "N", "RMS actuator force"),
        Output("spectral_abscissa", "1/s", "largest real part of the closed-loop poles (< 0: stable)"),
        Output("hinf_norm", "", "nominal closed-loop H∞ norm of the weighted plant at β", per_design=True),
        Output("mu_rs_peak", "", "peak μ upper bound, robust stability (actuator uncertainty)",
               per_design=True),
        Output("mu_rp_peak", "", "peak μ upper bound, robust performance at β", per_design=True),
        Output("worst_case_gain", "", "worst-case weighted gain over the uncertain actuators (lower bound)",
               per_design=True),
        Output("bump_travel_peak", "m", "peak suspension deflection on the reference bump", per_design=True),
        Output("bump_accel_peak", "m/s^2", "peak body acceleration on the reference bump", per_design=True),
        Output("bump_force_peak", "N", "peak actuator force on the reference bump", per_design=True),
        Output("bump_tyre_load_peak", "N", "peak dynamic tyre load on the reference bump", per_design=True),
        Output("h2_bound_accel_rms", "m/s^2", "smallest RMS body acceleration any controller reaches "
               "at this design's RMS tyre load and travel (full-state H2 bound)", per_design=True),
        Output("comfort_to_bound", "", "H2 bound / this design's RMS body acceleration (1 = optimal)",
               per_design=True),
    )

    #: A design preset may choose its own blend (``beta = 0.01`` in ``hinf_comfort``); the spec's
    #: ``beta`` still weighs the per-design metrics every design is judged by.
    design_parameters = ("beta",)

    # ------------------------------------------------------------ set-up
    def setup(self, problem: Problem, design: Mapping[str, Any] | None = None) -> SuspensionSetup:
        """The weighted generalised plant ``P`` (inputs ``(d1, d2, d3, u)``, outputs ``(e1, e2, e3,
        y1, y2)``, :func:`~workbench.problems.active_suspension.interconnect.suspension_plant`) at the
        blend in effect, and what the metrics need."""
        from workbench.control.weights import parse_transfer_function
        from workbench.problems.active_suspension import loop
        from workbench.problems.active_suspension.interconnect import ROAD_WEIGHT, suspension_plant

        v = problem.parameters
        values = self.design_values(problem, design)
        car = _car(str(v["car"]))
        weights = {name: str(v[name]) for name in ("actuator_weight", "handling_target", "comfort_target")}
        plant = suspension_plant(values["beta"], car, w_road=ROAD_WEIGHT,
                                 w_act=parse_transfer_function(weights["actuator_weight"]),
                                 target_sd=parse_transfer_function(weights["handling_target"]),
                                 target_ab=parse_transfer_function(weights["comfort_target"]))
        return SuspensionSetup(plant=plant, nmeas=len(loop.MEASUREMENTS), ncon=len(loop.CONTROLS),
                               measurements=loop.MEASUREMENTS, controls=loop.CONTROLS, design_values=values,
                               hinf_output="hinf_norm", car=car, road_class=str(v["road_class"]),
                               speed=float(v["speed"]), road_seconds=float(v["road_seconds"]),
                               beta=values["beta"], **weights,
                               uncertainty_weight=str(v["uncertainty_weight"]),
                               uncertainty=tuple(b.strip() for b in str(v["uncertainty"]).split(",")))

    # ----------------------------------------------------- per candidate
    def validate(self, parameters: Mapping[str, Any], variables: Sequence[str]) -> None:
        self.structure({**parameters, **{v: np.zeros(1) for v in variables}})

    @staticmethod
    def structure(values: Mapping[str, Any]) -> FixedStructure:
        """Each channel's structure: PID terms whose gains are variables or non-zero, or a lead–lag
        when its gain ``k_<channel>`` is; neither on both channels: the passive suspension."""
        from workbench.control.fixed_structure import PID, Channel, FixedStructure, LeadLag, gain_present
        from workbench.problems.active_suspension.loop import MEASUREMENTS

        tau = float(values["derivative_filter"])

        def channel(name: str) -> PID | LeadLag | None:
            terms = "".join(t for t in "pid" if gain_present(values[f"k{t}_{name}"]))
            if gain_present(values[f"k_{name}"]):
                if terms:
                    raise ValueError(f"the {name} channel is either a PID (kp_{name}, ki_{name}, kd_{name}) "
                                     f"or a lead–lag (k_{name}, zero_{name}, pole_{name}), not both")
                return LeadLag()
            return PID(terms, tau) if terms else None

        laws = {name: channel(name) for name in MEASUREMENTS}
        if all(law is None for law in laws.values()):
            laws["sd"] = PID("p", tau)  # kp = 0: the passive suspension
        return FixedStructure(MEASUREMENTS, ("u",),
                              tuple(Channel(name, "u", law) for name, law in laws.items() if law is not None))

    @staticmethod
    def gains(values: Mapping[str, Any], structure: FixedStructure) -> Any:
        """The gain vector in the controller's units (kN per measurement unit; zeros and poles in
        rad/s), NumPy ``(n, g)`` or CasADi."""
        import casadi as ca

        force_unit = _car(str(values["car"])).force_unit
        cols = []
        for name in structure.names:  # "sd.kp", "ab.k", "ab.z", ...
            channel, gain = name.split(".")
            param, scale = GAIN_PARAMETERS[gain]
            cols.append(values[f"{param}_{channel}"] / (force_unit if scale else 1.0))
        if any(bk.is_symbolic(c) for c in cols):
            return ca.vertcat(*cols)
        return np.column_stack(np.broadcast_arrays(*[np.atleast_1d(np.asarray(c, float)) for c in cols]))

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        from workbench.control.fixed_structure import abscissa_callback
        from workbench.problems.active_suspension import stochastic

        car = _car(str(values["car"]))
        structure = self.structure(values)
        gains = self.gains(values, structure)
        plant = stochastic.road_plant(car)
        intensity = stochastic.road_intensity(str(values["road_class"]), values["speed"])
        rms = stochastic.closed_loop_rms(plant, *structure.loop_matrices(gains, plant), intensity)
        if bk.is_symbolic(gains):
            a_cl = structure.loop_matrices(gains, plant)[0]
            abscissa = abscissa_callback(a_cl.shape[0])(a_cl)
        else:
            abscissa = structure.spectral_abscissa(gains, plant)
        return {**ride_outputs(rms, car), "spectral_abscissa": abscissa}

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        check = DomainCheck(values, n)
        abscissa = np.asarray(outputs["spectral_abscissa"], dtype=float)
        check.require(abscissa < 0, np.maximum(abscissa, 0) + 1.0,
                      lambda i: f"closed loop unstable (pole with real part {abscissa[i]:.4g} 1/s)")
        return check.result()

    # ------------------------------------------------------- per design
    def measure_controller(self, setup: SuspensionSetup, design: Design) -> tuple[dict[str, Any], Design]:
        """Every per-design metric of the loop closed by ``design.controller``, and its μ curves."""
        metrics, mu = design_metrics(setup, design.controller.system())
        return metrics, replace(design, mu=mu)

    def measure_mpc(self, setup: SuspensionSetup, design: Design, seed: int) -> tuple[dict[str, Any], Design]:
        """An MPC design measured by simulation (:func:`mpc_metrics`)."""
        return mpc_metrics(setup, design, seed)

    # ------------------------------------------------------------ report
    def design_section(self, problem: Problem, results: Any) -> DesignSection | None:
        """The designs side by side: metrics table, Bode diagrams of road → xb, sd, ab (magnitude and phase of
        the exact closed loop), the singular values of the weighted loops, bump responses and μ_RP over
        frequency (upper and lower bounds, the line μ = 1)."""
        from workbench.control.robust import frequency_response
        from workbench.problems.active_suspension import loop, response

        best = self.best_designs(problem, results)
        if not best:
            return None
        setup = self.setup(problem)
        rows = []
        for solver, r in best.items():
            own = r.design.achieved if r.design is not None else None
            order = r.design.controller.order if r.design is not None and r.design.controller else None
            rows.append(DesignRow(solver, {"own_hinf": own.value if own and own.norm == "hinf" else None,
                                           **{c.key: r.outputs.get(c.key) for c in DESIGN_COLUMNS},
                                           "order": order}))
        designs = {s: r.design.controller.system() for s, r in best.items()
                   if r.design is not None and r.design.controller is not None}
        if not any(r.design is not None and r.design.method == "passive" for r in best.values()):
            designs = {"passive": None} | designs
        colors = design_colors(dict.fromkeys([*designs, *best]))
        # road r (m) → LOOP_OUTPUTS, complex, of each exact closed loop (the MPC is not LTI: not drawn)
        bode = {s: frequency_response(loop.closed_loop(k, setup.car), BODE_OMEGA)[:, :, 0]
                for s, k in designs.items()}
        outputs = {name: i for i, name in enumerate(loop.LOOP_OUTPUTS)}
        figures: list[Figure] = [
            BodePlot(f"Road r → {label} {key} / r of the closed loop: magnitude and phase, passive vs each "
                     "LTI design.", BODE_OMEGA, {s: h[:, outputs[key]] for s, h in bode.items()}, unit=unit,
                     colors=colors)
            for key, label, unit in (("xb", "body travel", "m/m"), ("sd", "suspension deflection", "m/m"),
                                     ("ab", "body acceleration", "m/s² per m"))]
        times = {s: response.time_response(k, params=setup.car) for s, k in designs.items()}
        times |= {s: response.TimeResponse(t=r.design.time_response.t, **r.design.time_response.signals)
                  for s, r in best.items() if r.design is not None and r.design.time_response is not None}
        figures += [LinePlot(f"{label} on the bump r(t) = 0.025 (1 − cos 8πt) m, 0 ≤ t ≤ 0.25 s.",
                             {s: Curve(tr.t, scale * getattr(tr, key)) for s, tr in times.items()},
                             xlabel="time (s)", ylabel=ylabel, xscale="linear", yscale="linear",
                             colors=colors)
                    for key, label, ylabel, scale in (("sd", "Suspension deflection", "sd (mm)", 1e3),
                                                      ("ab", "Body acceleration", "ab (m/s²)", 1.0),
                                                      ("fs", "Actuator force", "fs (kN)", 1e-3))]
        sigma = sigma_plot(best, "spectral_abscissa", setup, colors)
        mu = mu_plot(best, f"β = {setup.beta:g}, {', '.join(setup.uncertainty)} uncertainty; the robust "
                     "analysis's upper bound: the two-block D-scaling, μ itself, when the actuator is the "
                     "only block", colors)
        figures += [f for f in (sigma, mu) if f is not None]
        columns = (Column("own_hinf", "H∞ at own β"), *DESIGN_COLUMNS, Column("order", "order"))
        return DesignSection(DESIGN_INTRO.format(beta=setup.beta, road=setup.road_class, speed=setup.speed),
                             columns, tuple(rows), tuple(figures))


#: The Bode diagrams' frequency grid (rad/s): 300 points, log-spaced over 0.1–300 rad/s.
BODE_OMEGA = np.logspace(-1, np.log10(300.0), 300)

#: The design table; the μ peaks pass below 1 (the whole uncertainty set holds).
DESIGN_COLUMNS = tuple(Column(key, heading, unit, below=1.0 if key.startswith("mu_") else None)
                       for key, heading, unit in (
    ("hinf_norm", "H∞ at spec β", ""), ("mu_rs_peak", "μ RS peak", ""), ("mu_rp_peak", "μ RP peak", ""),
    ("worst_case_gain", "worst-case gain ≥", ""), ("accel_rms", "RMS ab", "m/s^2"),
    ("accel_wk_rms", "RMS ab, Wk", "m/s^2"), ("travel_rms", "RMS sd", "m"),
    ("tyre_load_rms", "RMS tyre load", "N"), ("force_rms", "RMS force", "N"),
    ("h2_bound_accel_rms", "H2 bound RMS ab", "m/s^2"), ("comfort_to_bound", "bound / RMS ab", ""),
    ("bump_travel_peak", "bump sd peak", "m"), ("bump_accel_peak", "bump ab peak", "m/s^2"),
    ("bump_force_peak", "bump force peak", "N"),
))
DESIGN_INTRO = ("The best run of each solver, measured on one loop (reference quarter car, nominal "
                "actuator). H∞ at own β: the norm the design achieves on its own weights (verified "
                "independently of the synthesis); at spec β: on the spec's weights (β = {beta:g}). μ: peak "
                "upper bounds with the actuator uncertainty (robust stability, robust performance; < 1 "
                "holds for the whole set). RMS on an ISO 8608 class {road} road at {speed:g} m/s. H2 bound: "
                "the smallest RMS body acceleration any controller reaches with the design's RMS tyre load "
                "and suspension travel; bound / RMS ab = 1 is optimal comfort at that road holding and "
                "rattle space. Bump peaks: the reference bump. —: not defined (a worst-case gain is "
                "unbounded when μ RS ≥ 1; MPC is not LTI; only H∞ and μ designs have an own β).")


def ride_outputs(rms: Mapping[str, Any], car: QuarterCarParams) -> dict[str, Any]:
    """The RMS outputs on the random road from the RMS values (exact or simulated): adds 3σ travel and
    the tyre load over the static wheel load."""
    keys = ("accel_rms", "accel_wk_rms", "travel_rms", "tyre_load_rms", "force_rms")
    return {**{k: rms[k] for k in keys}, "travel_3sigma": 3.0 * rms["travel_rms"],
            "tyre_load_ratio": rms["tyre_load_rms"] / ((car.mb + car.mw) * GRAVITY)}


def design_metrics(setup: SuspensionSetup,
                   controller: control.LTI) -> tuple[dict[str, float], MuCurve | None]:
    """Every output of :class:`ActiveSuspension` for one controller (NaN where the loop is unstable).

    Returns the outputs and what the report draws from them: the μ upper bounds over frequency
    (None when the loop is unstable).
    """
    import control

    from workbench.control import robust
    from workbench.control.hinf import lower_lft
    from workbench.control.norms import hinf_norm
    from workbench.problems.active_suspension import h2, loop, response, stochastic

    cl = loop.closed_loop(controller, setup.car)
    abscissa = float(np.max(np.linalg.eigvals(np.asarray(cl.A, dtype=float)).real))
    out = {o.name: float("nan") for o in ActiveSuspension.outputs}
    out["spectral_abscissa"] = abscissa
    if abscissa >= 0:
        return out, None
    rms = stochastic.road_rms(controller, setup.car, setup.road_class, setup.speed)
    out.update({k: float(v) for k, v in ride_outputs(rms, setup.car).items()})
    k = control.ss(controller)
    out["hinf_norm"] = hinf_norm(lower_lft(setup.plant, k, setup.nmeas, setup.ncon)).norm
    ra = robust.analyse_loop(k, setup.uncertain_plant())
    out["mu_rs_peak"], out["mu_rp_peak"] = ra.rs_peak.upper, ra.rp_peak.upper
    out["worst_case_gain"] = ra.worst_case.lower
    peaks = response.time_response(controller, params=setup.car).peaks()
    out.update(bump_travel_peak=peaks["sd_peak"], bump_accel_peak=peaks["ab_peak"],
               bump_force_peak=peaks["fs_peak"], bump_tyre_load_peak=peaks["tyre_load_peak"])
    bound = h2.h2_bound(out["tyre_load_rms"], travel_rms=out["travel_rms"], params=setup.car,
                        road_class=setup.road_class, speed=setup.speed)
    out["h2_bound_accel_rms"] = bound.bound
    out["comfort_to_bound"] = bound.fraction(out["accel_rms"])
    return out, MuCurve(ra.rp.omega, rs_upper=ra.rs.upper, rp_upper=ra.rp.upper, rs_lower=ra.rs.lower,
                        rp_lower=ra.rp.lower)


def mpc_metrics(setup: SuspensionSetup, design: Design, seed: int) -> tuple[dict[str, float], Design]:
    """The outputs of an MPC design (``design.mpc``), measured by simulation, and the design with its
    bump response and simulation statistics.

    The RMS values come from ``setup.road_seconds`` of a synthesised road (seed ``seed``,
    :func:`~workbench.problems.active_suspension.mpc.measure_mpc`), the bump peaks from the
    reference bump; the LTI metrics (norms, μ, H2 bound, spectral abscissa) are not defined.
    """
    from workbench.problems.active_suspension.mpc import measure_mpc
    from workbench.result import SampledResponse

    m = measure_mpc(design.mpc, setup.car, setup.road_class, setup.speed, setup.road_seconds, seed)
    outputs = {**ride_outputs(m.rms, setup.car), "spectral_abscissa": float("nan")}
    peaks = m.bump.response.peaks()
    outputs |= {"bump_travel_peak": peaks["sd_peak"], "bump_accel_peak": peaks["ab_peak"],
                "bump_force_peak": peaks["fs_peak"], "bump_tyre_load_peak": peaks["tyre_load_peak"]}
    outputs = {o.name: outputs.get(o.name, float("nan")) for o in ActiveSuspension.outputs}
    keep = slice(None, None, 4)  # every 4 ms of the 1 ms record: enough for the report's curves
    signals = ("r", "xb", "sd", "ab", "tyre_load", "fs")
    bump = SampledResponse(m.bump.response.t[keep], {k: getattr(m.bump.response, k)[keep] for k in signals})
    runs = (m.bump, m.road)
    reported = {**design.reported,
                "median_step_ms": 1e3 * float(np.median(np.concatenate([r.step_time for r in runs]))),
                "mpc_steps": int(sum(r.iterations.size for r in runs)),
                "osqp_failures": int(sum(r.failures for r in runs)),
                "force_violation": max(r.force_violation for r in runs),
                "travel_violation": max(r.travel_violation for r in runs), "rms_by": m.rms_by}
    return outputs, replace(design, time_response=bump, reported=reported)
