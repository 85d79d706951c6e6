"""Active suspension of the 7-DOF full car: one actuator force per corner (book Sec. 3.3.4).

One physical loop (:mod:`workbench.problems.full_car_active.plant`: the full car of Eq. 3.100–3.106, a
two-track ISO 8608 road, the rear wheels on the front ones' road ``L / V`` later, a controller reading
the spec's measurements and commanding the four forces) designed by the generic design solvers
(:mod:`workbench.solvers.control_designs`: ``passive``, ``hinf``, ``musyn``, ``lqg``, ``mpc``) on the
family's :class:`FullCarSetup`, and every LTI design measured the same way
(:meth:`FullCarActive.measure_controller`):

- the exact stationary RMS on the *real* two-track road, not the design plant's approximation: the
  closed loop's rational part (the car with its four road velocities as inputs, the warp integrator
  included, and the controller) times the road's CSD with the isotropic left/right coherency (over the
  mean track) and the exact delay ``e^{-jωL/V}``, summed on a fixed frequency grid
  (:func:`workbench.models.spectral.grid_variances`; :mod:`workbench.problems.full_car_ride`'s panels
  and tail, extended down to :data:`GRID_F_MIN` with a flat low band): heave,
  pitch and roll acceleration, the seat's ISO 2631-1 comfort vibration total value (Clause 8.2,
  Eq. 9: Wk vertical, Wd fore-aft and lateral, We roll and pitch) and its Wk vertical RMS, the travels,
  dynamic tyre loads and forces (the worse corner of each axle);
- the peak responses over a cosine bump (``road.bump``) under the **left** wheels only (so heave, pitch
  and roll are all excited), met by the front wheel and exactly ``L / V`` later by the rear one
  (:func:`bump_road`), by a zero-order-hold simulation of the closed loop on the car without the road
  model (:func:`workbench.models.ride.lsim`; each wheel's road velocity held at its step's mean, so the
  road displacement is exact at the samples);
- the nominal weighted H∞ norm and μ upper bounds (real sprung-mass, pitch- and roll-inertia blocks,
  complex performance block) over frequency.

Two kinds of design are not LTI and are measured by simulation, in the same output names; their linear
outputs (H∞, μ, spectral abscissa) are undefined:

- **semi-active dampers** (the design solver ``semi_active`` on :meth:`FullCarSetup.semi_active_model`:
  the car without its four dampers, a semi-active damper per corner; :func:`semi_active_metrics`): the
  RMS values are the mean over the design's seeds of a Monte Carlo on synthesised periodic two-track
  ISO 8608 roads (:func:`workbench.models.semi_active.random_ride_car`: the left and right tracks with
  the spec's coherency over the mean track, the rear wheels in the front ones' tracks exactly ``L / V``
  later), with their standard errors; the bump peaks on the same bump and grid as the LTI designs. The
  force columns are then the damper's whole force (an active design's are the actuator's, beside the
  passive damper);
- **MPC** (``design.mpc``; :func:`mpc_metrics`): the same bump, and :data:`MPC_ROADS` synthesised
  two-track roads (:func:`workbench.models.road_tracks.synthesize_tracks`, seeds from the run's seed)
  for its RMS values, with their standard errors.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench.figures import Column, DesignSection, Figure
from workbench.problems import active_ride, full_car_ride
from workbench.problems import ride_views as rv
from workbench.problems.base import (
    PADE_ORDERS,
    POSITIVE,
    SPREAD,
    TYRE_LOAD_RATIO_LIMIT,
    ControlFamily,
    ControlSetup,
    Domain,
    Output,
    Parameter,
    Problem,
    SemiActiveModel,
    names_parser,
)
from workbench.problems.design_section import (
    design_colors,
    design_rows,
    mu_metrics,
    mu_plot,
    response_plots,
    ride_plots,
    sigma_plot,
)
from workbench.result import ControllerRecord, Design, MuCurve, Result, SampledResponse

if TYPE_CHECKING:  # python-control is imported when a model runs, not when the CLI starts
    import control

    from workbench.control.mpc import DiscreteModel, MpcDesign
    from workbench.control.stationary import LinearPlant
    from workbench.control.uncertainty import UncertainPlant
    from workbench.models.full_car import FullCarParams
    from workbench.problems.full_car_active.plant import FullCarWeights, RoadModel

CORNERS = ("FL", "FR", "RL", "RR")
AXLES = {"front": ("FL", "FR"), "rear": ("RL", "RR")}
#: Which noise parameter sizes each measurement's sensor noise.
NOISE_OF = {**{f"travel_{c}": "travel_noise" for c in CORNERS},
            **{m: "velocity_noise" for m in ("heave_velocity", "pitch_rate", "roll_rate")},
            **{m: "acceleration_noise" for m in ("heave_accel", "pitch_accel", "roll_accel")}}
#: The ISO 2631-1 seated axes of the comfort vibration total value and the car's output for each
#: (the seat translations of ``full_car.OUTPUTS``; the roll and pitch accelerations are r_x, r_y).
SEAT_AXES = (("seat_z", "seat_accel_z"), ("seat_x", "seat_accel_x"), ("seat_y", "seat_accel_y"),
             ("seat_rx", "roll_accel"), ("seat_ry", "pitch_accel"))
MU_OMEGA = np.logspace(-1, 3, 100)  # rad/s
MU_UPPER = "balanced"  # the balanced D-scaling bound, real blocks covered as complex scalars
BUMP_STEP = 5e-4  # s: the largest step of the bump simulation (shortened to divide L / V, or the MPC's dt)
BUMP_SETTLE = 3.0  # s of simulation after the rear wheel leaves the bump
#: Lowest frequency of the RMS grid (Hz). Below the passive family's 0.05 Hz an active loop's travel PSD
#: is still flat (a body held by sky-hook-like feedback lags the road: travel ∝ road velocity), not
#: rising like ω²: with full_car_ride's grid the LQG design's RMS travel came out 1.1 % low.
GRID_F_MIN = 0.005
MPC_SETTLING = 2.0  # s of the MPC's road record left out of its RMS values (the response from rest)
#: How many synthesised roads an MPC's RMS values are the mean of (``road_seeds(run seed, MPC_ROADS)``).
MPC_ROADS = 2
#: The car's parameters, taken from the passive family (same names, defaults and domains).
_CAR_NAMES = ("sprung_mass", "pitch_inertia", "roll_inertia", "cog_to_front_axle", "cog_to_rear_axle",
              "front_track", "rear_track", "spring_stiffness_front", "spring_stiffness_rear", "damping_front",
              "damping_rear", "unsprung_mass_front", "unsprung_mass_rear", "tyre_stiffness_front",
              "tyre_stiffness_rear", "antiroll_stiffness_front", "antiroll_stiffness_rear", "seat_x",
              "seat_y", "seat_height", "road_class", "coherence")
_COHERENCES = ("isotropic", "identical")


def _split(text: Any) -> tuple[str, ...]:
    return tuple(n.strip() for n in str(text).split(",") if n.strip())


def _measurement_names() -> tuple[str, ...]:
    from workbench.problems.full_car_active.plant import MEASUREMENT_NAMES

    return MEASUREMENT_NAMES


def weights(values: Mapping[str, Any]) -> FullCarWeights:
    """The design weights of the spec; the tyre loads' scales are the static corner loads."""
    from workbench.problems.full_car_active.plant import FullCarWeights

    noise = {m: float(values[NOISE_OF[m]]) for m in _split(values["measurements"])}
    loads = tuple(float(x) for x in full_car_ride.static_corner_loads(values))
    return FullCarWeights.from_texts(str(values["heave_weight"]), str(values["pitch_weight"]),
                                     str(values["roll_weight"]), str(values["effort_weight"]),
                                     float(values["travel_limit"]), loads, float(values["max_force"]), noise)


def road_model(values: Mapping[str, Any]) -> RoadModel:
    """The design plants' road: ``q`` half the one-sided ISO 8608 velocity PSD, ``ω_c`` from the isotropic
    coherency over the mean track, the delay ``L / V`` and the spec's Padé order."""
    from workbench.models import road, road_tracks
    from workbench.problems.full_car_active.plant import RoadModel, coherence_cutoff

    speed = float(values["speed"])
    track = 0.5 * (float(values["front_track"]) + float(values["rear_track"]))
    wheelbase = float(values["cog_to_front_axle"]) + float(values["cog_to_rear_axle"])
    return RoadModel(0.5 * float(road.iso8608_velocity_psd(str(values["road_class"]), speed)),
                     coherence_cutoff(road_tracks.iso8608_road(str(values["road_class"])), track, speed),
                     wheelbase / speed, int(values["pade_order"]))


@dataclass(frozen=True, kw_only=True)
class FullCarSetup(ControlSetup):
    """What a design needs: the weighted generalised plant (:class:`ControlSetup`) and the car, road,
    weights, uncertainty and bump the family's metrics use (``values``: the spec's parameters)."""

    car: FullCarParams
    road: RoadModel
    weights: FullCarWeights
    spreads: tuple[float, float, float]
    values: Mapping[str, Any]

    @property
    def speed(self) -> float:
        return float(self.values["speed"])

    def uncertain_plant(self) -> UncertainPlant:
        """The weighted plant with the sprung-mass, pitch- and roll-inertia blocks pulled out."""
        from workbench.problems.full_car_active.plant import uncertain_plant

        return uncertain_plant(self.car, self.road, self.weights, self.spreads)

    def stochastic_plant(self) -> LinearPlant:
        """The loop driven by the two white road inputs (unit intensity: the spec's road class), for LQG."""
        from workbench.problems.full_car_active.plant import stochastic_plant

        return stochastic_plant(self.car, self.road, self.weights)

    def mpc_model(self, dt: float) -> DiscreteModel:
        """The MPC's prediction model at ``dt`` (:func:`prediction_model`)."""
        return prediction_model(self.car, dt)

    def semi_active_model(self) -> SemiActiveModel:
        """The car without its dampers, a semi-active corner each (FL, FR, RL, RR; the anti-roll bars kept):
        :func:`full_car.actuated_state_space` on the four road velocities, the left wheels on track 0 and
        the right ones on track 1 (the mean track apart, the spec's coherency), the rear wheels ``L / V``
        later; the spec's damping as the passive one; for the clipped-optimal law the stochastic plant of
        the undamped car, whose first states are the reduced coordinates ``R x`` (:func:`plant.warp_split`:
        the road warp, which no force reaches, split off)."""
        from workbench.models import full_car
        from workbench.models.semi_active import LinearCar
        from workbench.problems.full_car_active.plant import stochastic_plant, warp_split

        undamped = replace(self.car, csf=0.0, csr=0.0)
        car = LinearCar.from_state_space(*full_car.actuated_state_space(undamped), states=full_car.STATES,
                                         outputs=full_car.OUTPUTS, corners=CORNERS,
                                         wheel_states=tuple(f"wheel_velocity_{c}" for c in CORNERS),
                                         damper_outputs=tuple(f"damper_velocity_{c}" for c in CORNERS))
        v, tau = self.values, self.road.delay
        return SemiActiveModel(car, (self.car.csf, self.car.csf, self.car.csr, self.car.csr),
                               stochastic_plant(undamped, self.road, self.weights), (0.0, 0.0, tau, tau),
                               tracks=(0, 1, 0, 1),
                               track_width=0.5 * (float(v["front_track"]) + float(v["rear_track"])),
                               coherence=str(v["coherence"]), plant_states=warp_split(undamped).R)


def prediction_model(car: FullCarParams, dt: float) -> DiscreteModel:
    """The full-state MPC model at the interval ``dt``: the reduced car (:func:`plant.reduced_car`, the warp
    integrator split off) sampled with a zero-order hold on the forces, and the force held over the last
    interval as four more states.

    States ``(x_r, F_held)``, ``x_{j+1} = Φ x_j + Γ u_j``, ``F_held,j+1 = u_j``; outputs
    :data:`plant.PERFORMANCE` at ``t_j`` with the force of the interval before (``z_j = C_r x_j + D
    F_held,j``: the accelerations' left limits; ``effort_<c>`` is ``F_held``); the measured disturbance is
    the warp ``ξ`` (held: it enters the outputs only, through ``C p``, so ``E0 = E1 = 0``). The road
    ahead is not predicted (zero). Raises ``ValueError`` (one line) for ``dt`` not finite and > 0.
    """
    from workbench.control.mpc import DiscreteModel
    from workbench.models.ride import discretise
    from workbench.problems.full_car_active.plant import CONTROLS, PERFORMANCE, road_plant, warp_split

    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"prediction_model: dt = {dt!r} must be positive and finite")
    lp = road_plant(car, ("heave_velocity",), reduced=True)
    rows = [lp.output_index(name) for name in PERFORMANCE]
    n, nu = lp.n_states, len(CONTROLS)
    phi, gamma = discretise(lp.A, lp.Bu, dt)
    A = np.block([[phi, np.zeros((n, nu))], [np.zeros((nu, n + nu))]])
    B = np.vstack([gamma, np.eye(nu)])
    C = np.hstack([lp.Cz[rows], lp.Dzu[rows]])
    F = (road_plant(car, ("heave_velocity",)).Cz[rows] @ warp_split(car).right)[:, None]  # C p
    return DiscreteModel(A=A, B=B, C=C, outputs=PERFORMANCE, E0=np.zeros((n + nu, 1)),
                         E1=np.zeros((n + nu, 1)), F=F)


# ------------------------------------------------------------------ parameters and outputs
def _car_parameters() -> tuple[Parameter, ...]:
    by_name = {p.name: p for p in full_car_ride.FullCarRide.parameters}
    out = []
    for name in _CAR_NAMES:
        p = by_name[name]
        if name == "coherence":
            p = replace(p, choices=_COHERENCES, description="left/right coherency of the judged road "
                        "(isotropic: Kamash & Robson 1978; identical: one track); the design plants use "
                        "the first-order shaping of the isotropic one")
        out.append(p)
    return tuple(out)


_RMS = (("heave_accel", "m/s^2", "heave acceleration"), ("pitch_accel", "rad/s^2", "pitch acceleration"),
        ("roll_accel", "rad/s^2", "roll acceleration"),
        ("seat_wk", "m/s^2", "ISO 2631-1 Wk weighted vertical acceleration at the seat"),
        *((f"{kind}_{axle}", unit, f"{text}, worse {axle} corner") for kind, unit, text in
          (("travel", "m", "suspension travel"), ("tyre_load", "N", "dynamic tyre load"),
           ("force", "N", "actuator force")) for axle in AXLES))


def _rms_outputs() -> tuple[Output, ...]:
    return (*(Output(f"{name}_rms", unit, f"RMS {text}, two-track ISO 8608 road (spec's class and speed)",
                     per_design=True) for name, unit, text in _RMS),
            Output("seat_vtv", "m/s^2", "ISO 2631-1 comfort vibration total value at the seat (Wk z, Wd x/y, "
                   "We roll 0.63 and pitch 0.40 m/rad)", per_design=True),
            Output("tyre_load_ratio_worst", "", "largest RMS dynamic tyre load / static corner load",
                   per_design=True, limit=TYRE_LOAD_RATIO_LIMIT))


#: Bump peaks: the body accelerations, and the worst corner of each corner signal.
BUMP_PEAKS = (("heave_accel", "m/s^2"), ("pitch_accel", "rad/s^2"), ("roll_accel", "rad/s^2"),
              ("travel", "m"), ("tyre_load", "N"), ("force", "N"))
BUMP_SIGNALS = ("heave_accel", "pitch_accel", "roll_accel",
                *(f"{k}_{c}" for k in ("travel", "tyre_load", "effort") for c in CORNERS))


def _bump_outputs() -> tuple[Output, ...]:
    return tuple(Output(f"bump_{name}_peak", unit, f"peak |{name}| over the left-wheel bump (worst corner; "
                        "exact delay)", per_design=True) for name, unit in BUMP_PEAKS)


class FullCarActive(ControlFamily):
    name = "full_car_active"
    description = ("Active suspension of the 7-DOF full car, one actuator per corner: synthesised "
                   "controllers (H∞, μ, LQG, MPC) judged by the exact RMS on a two-track ISO 8608 road, a "
                   "bump and μ")
    equations = ("Eq. 3.100–3.106 (full car, rear roll signs corrected, anti-roll bars); ISO 8608 two-track "
                 "road with isotropic coherency; ISO 2631-1 Eq. 9")
    variables_optional = True
    parameters = (
        *_car_parameters(),
        Parameter("speed", 20.0, "m/s", "speed: the road's intensity and coherency and the delay L / V",
                  domain=POSITIVE),
        Parameter("pade_order", 6, "", "order of the Padé approximants of the delay L / V in the design "
                  "plants", domain=PADE_ORDERS),
        Parameter("spread_mass", 0.2, "", "relative uncertainty of the sprung mass (1 ± spread)",
                  domain=SPREAD),
        Parameter("spread_pitch_inertia", 0.2, "", "relative uncertainty of the pitch inertia I_y",
                  domain=SPREAD),
        Parameter("spread_roll_inertia", 0.2, "", "relative uncertainty of the roll inertia I_x",
                  domain=SPREAD),
        *active_ride.design_weights(roll=True),
        Parameter("measurements", "travel_FL, travel_FR, travel_RL, travel_RR, heave_velocity, pitch_rate, "
                  "roll_rate", "", "what the controller reads, in its input order",
                  parse=names_parser(_measurement_names, "measurement")),
        *active_ride.sensor_noises("pitch- and roll-rate"),
        Parameter("bump_height", 0.05, "m", "cosine bump height (under the left wheels)", domain=POSITIVE),
        Parameter("bump_length", 2.0, "m", "cosine bump length", domain=POSITIVE),
        Parameter("mpc_road_seconds", 20.0, "s", "length of the synthesised road an MPC's RMS values are "
                  "simulated on", domain=Domain(5.0, 600.0)),
    )
    outputs = (
        Output("spectral_abscissa", "1/s", "largest real part of the closed-loop poles, warp integrator "
               "left out (< 0: stable)", per_design=True),
        Output("hinf_norm", "", "nominal closed-loop H∞ norm of the weighted plant", per_design=True),
        Output("mu_rs_peak", "", "peak μ upper bound, robust stability (m_s, I_y, I_x real)",
               per_design=True),
        Output("mu_rp_peak", "", "peak μ upper bound, robust performance", per_design=True),
        *_rms_outputs(),
        *_bump_outputs(),
    )

    def validate(self, parameters: Mapping[str, Any], variables: Sequence[str]) -> None:
        if variables:
            raise ValueError(f"{', '.join(sorted(variables))} cannot be a decision variable of {self.name}: "
                             "its designs are synthesised (no tuned gains)")
        n_meas = len(_split(parameters["measurements"]))
        if n_meas > 13:
            raise ValueError(f"measurements: {n_meas} given; allowed: at most 13 (the 15-square performance "
                             "block less the two road inputs)")
        weights(parameters)  # the weights, noise of each measurement and the static loads (one line)
        full_car_ride.car(parameters)

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        return {}  # every output is measured per design (no per-candidate outputs)

    def setup(self, problem: Problem, design: Mapping[str, Any] | None = None) -> FullCarSetup:
        """The weighted generalised plant ``P`` (inputs ``(road_in_phase, road_anti_phase, noise_<m>...,
        force_<c>...)``, outputs the 15 weighted performance signals and the measurements) and what the
        metrics need."""
        from workbench.problems.full_car_active.plant import CONTROLS, generalised_plant

        v = problem.parameters
        the_car, w, road = full_car_ride.car(v), weights(v), road_model(v)
        spreads = (float(v["spread_mass"]), float(v["spread_pitch_inertia"]), float(v["spread_roll_inertia"]))
        return FullCarSetup(plant=generalised_plant(the_car, road, w), nmeas=len(w.measurements),
                            ncon=len(CONTROLS), measurements=w.measurements, controls=CONTROLS,
                            design_values=self.design_values(problem, design), hinf_output="hinf_norm",
                            mpc_preview=False, car=the_car, road=road, weights=w, spreads=spreads,
                            values=dict(v))

    def measure_controller(self, setup: FullCarSetup, design: Design) -> tuple[dict[str, Any], Design]:
        """RMS, bump peaks, H∞ norm and μ of the design, with its μ curve and bump response."""
        metrics, mu, response = design_metrics(setup, design.controller.system())
        return metrics, replace(design, mu=mu, time_response=response)

    def measure_mpc(self, setup: FullCarSetup, design: Design, seed: int) -> tuple[dict[str, Any], Design]:
        """An MPC design by simulation only (:func:`mpc_metrics`); one with preview is refused."""
        if design.mpc.preview:
            raise ValueError("the full-car MPC has no road preview (the road ahead is predicted as zero); "
                             "set preview = false")
        metrics, response, reported = mpc_metrics(setup, design.mpc, seed)
        return metrics, replace(design, time_response=response, reported={**design.reported, **reported})

    def measure_semi_active(self, setup: FullCarSetup, design: Design) -> tuple[dict[str, Any], Design]:
        """A semi-active design by simulation (:func:`semi_active_metrics`)."""
        return semi_active_metrics(setup, design)

    def design_section(self, problem: Problem, results: Any) -> DesignSection | None:
        """The designs side by side: the table, the bump responses, the ride views of the LTI designs
        (:func:`ride_figures`: seat PSD, Bode diagrams of the transmissibilities), the singular values of
        their weighted closed loops and μ_RP over frequency (upper and lower bounds, the line μ = 1)."""
        best = self.best_designs(problem, results)
        if not best:
            return None
        colors = design_colors(best)
        figures = response_plots(best, (("heave_accel", "m/s²"), ("pitch_accel", "rad/s²"),
                                        ("roll_accel", "rad/s²"), ("travel_FL", "m")),
                                 "{signal} over the bump under the left wheels (front wheel at t = 0, the "
                                 "rear one L / V later)", colors)
        figures += ride_figures(problem.parameters, best, colors)
        sigma = sigma_plot(best, "spectral_abscissa", self.setup(problem), colors)
        mu = mu_plot(best, "sprung mass, pitch and roll inertia real, complex performance block; balanced "
                           "D-scaling upper bound, the real blocks covered as complex scalars", colors)
        return DesignSection(DESIGN_INTRO, DESIGN_COLUMNS, design_rows(best, DESIGN_COLUMNS),
                             tuple(figures) + tuple(f for f in (sigma, mu) if f is not None))


#: The design table: the μ peaks pass below 1 (the whole uncertainty set holds).
DESIGN_COLUMNS = (Column("hinf_norm", "H∞ nominal"), Column("mu_rs_peak", "μ RS peak", below=1.0),
                  Column("mu_rp_peak", "μ RP peak", below=1.0),
                  *(Column(key, heading, unit) for key, heading, unit in (
    ("heave_accel_rms", "RMS z̈", "m/s²"),
    ("pitch_accel_rms", "RMS θ̈", "rad/s²"), ("roll_accel_rms", "RMS φ̈", "rad/s²"),
    ("seat_vtv", "seat VTV", "m/s²"), ("travel_front_rms", "RMS s_f", "m"),
    ("travel_rear_rms", "RMS s_r", "m"),
    ("tyre_load_front_rms", "RMS F_tf", "N"), ("tyre_load_rear_rms", "RMS F_tr", "N"),
    ("force_front_rms", "RMS F_f", "N"), ("force_rear_rms", "RMS F_r", "N"),
    ("bump_heave_accel_peak", "bump z̈", "m/s²"), ("bump_roll_accel_peak", "bump φ̈", "rad/s²"),
    ("bump_travel_peak", "bump s", "m"), ("bump_force_peak", "bump F", "N"))))
DESIGN_INTRO = ("The best run of each solver on one loop: exact RMS on the two-track ISO 8608 road "
                "(isotropic coherency, exact delay), peaks over a cosine bump under the left wheels "
                "simulated with the exact delay, the nominal weighted H∞ norm and μ with the sprung mass, "
                "pitch and roll inertia uncertain (< 1: the performance holds for the whole set). The "
                "semi-active dampers and the MPC are not LTI: their RMS values are means over simulated "
                "synthesised two-track roads (seeds and standard errors in each run's design record), and "
                "they have no H∞ norm or μ (—). The force columns are the actuator's force beside the "
                "passive damper, or the semi-active damper's whole force.")


# ------------------------------------------------------------------ metrics
def spectral_abscissa(setup: FullCarSetup, matrices: Sequence[np.ndarray]) -> float:
    """Largest real part of the loop's poles on the reduced car (the warp integrator, which no force
    reaches, left out)."""
    from workbench.control.stationary import closed_loop_matrices
    from workbench.problems.full_car_active.plant import road_plant

    Acl, _, _ = closed_loop_matrices(road_plant(setup.car, setup.measurements, reduced=True), *matrices)
    return float(np.max(np.linalg.eigvals(Acl).real))


@lru_cache(maxsize=1)
def _grid() -> tuple[np.ndarray, np.ndarray]:
    """The fixed frequency grid: :mod:`workbench.problems.full_car_ride`'s panels and tail node, extended
    down to :data:`GRID_F_MIN` with a flat low band (module docstring)."""
    from workbench.models import spectral

    f = full_car_ride
    omega, w = spectral.frequency_grid(GRID_F_MIN, f.F_MAX, f.PANELS_PER_DECADE, f.NODES,
                                       tail_decay=f.TAIL_DECAY, low_slope=0.0)
    for a in (omega, w):
        a.setflags(write=False)
    return omega, w


@lru_cache(maxsize=16)
def _road_csd(speed: float, road_class: str, coherence: str, track: float, wheelbase: float) -> np.ndarray:
    from workbench.models import road_tracks

    s = road_tracks.velocity_csd(_grid()[0], speed, road_tracks.iso8608_road(road_class), "full",
                                 track_width=track, wheelbase=wheelbase, model=coherence)
    s.setflags(write=False)
    return s


def road_csd(setup: FullCarSetup) -> np.ndarray:
    """The four road velocities' CSD on the grid (one-sided per rad/s): the spec's class and coherency over
    the mean track ``(B_f + B_r) / 2``, the rear wheels in the front ones' tracks ``L / V`` later."""
    v = setup.values
    return _road_csd(setup.speed, str(v["road_class"]), str(v["coherence"]),
                     0.5 * (float(v["front_track"]) + float(v["rear_track"])),
                     float(v["cog_to_front_axle"]) + float(v["cog_to_rear_axle"]))


def grid_rms(setup: FullCarSetup, Acl: np.ndarray, Bcl: np.ndarray, Ccl: np.ndarray,
             csd: np.ndarray | None = None) -> dict[str, float]:
    """RMS of the loop's outputs :data:`plant.STOCHASTIC_OUTPUTS` and of the ISO-weighted seat axes
    (``iso_<axis>``) on the fixed grid, driven by the four road velocities with CSD ``csd`` on the grid
    (default: the spec's two-track road, :func:`road_csd`)."""
    from workbench.models import iso2631, spectral
    from workbench.problems.full_car_active.plant import STOCHASTIC_OUTPUTS

    omega, w = _grid()
    S = road_csd(setup) if csd is None else csd
    rows = [STOCHASTIC_OUTPUTS.index(row) for _, row in SEAT_AXES]
    C = np.vstack([Ccl, Ccl[rows]])
    factor = np.ones((omega.size, C.shape[0]))
    for j, (axis, _) in enumerate(SEAT_AXES):
        weighting = iso2631.SEATED_AXES[axis].weighting
        factor[:, len(STOCHASTIC_OUTPUTS) + j] = np.abs(iso2631.frequency_weighting(weighting,
                                                                                    omega / (2 * np.pi))) ** 2
    var = spectral.grid_variances(Acl, Bcl, C, np.zeros((C.shape[0], Bcl.shape[1])), S, omega, w, factor)
    rms = np.sqrt(np.maximum(np.asarray(var, dtype=float), 0.0))
    names = [*STOCHASTIC_OUTPUTS, *(f"iso_{axis}" for axis, _ in SEAT_AXES)]
    return dict(zip(names, (float(x) for x in rms), strict=True))


def summarise(setup: FullCarSetup, rms: Mapping[str, float]) -> dict[str, float]:
    """The family's RMS outputs from the per-signal RMS values of :func:`grid_rms` (or a simulation)."""
    from workbench.models import iso2631

    out = {f"{name}_rms": rms[name] for name in ("heave_accel", "pitch_accel", "roll_accel")}
    out["seat_wk_rms"] = rms["iso_seat_z"]
    weighted = {axis: rms[f"iso_{axis}"] for axis, _ in SEAT_AXES}
    out["seat_vtv"] = float(iso2631.vibration_total_value(weighted))
    for kind, signal in (("travel", "travel"), ("tyre_load", "tyre_load"), ("force", "effort")):
        for axle, corners in AXLES.items():
            out[f"{kind}_{axle}_rms"] = max(rms[f"{signal}_{c}"] for c in corners)
    front, rear = (float(x) for x in full_car_ride.static_corner_loads(setup.values))
    out["tyre_load_ratio_worst"] = max(rms[f"tyre_load_{c}"] / (front if c[0] == "F" else rear)
                                       for c in CORNERS)
    return out


def bump_road(setup: FullCarSetup, dt: float, n: int) -> np.ndarray:
    """Road velocities ``(n, 4)`` (m/s) of the cosine bump under the left wheels, each held at its step's
    mean (the displacement exact at the samples ``t = k dt``): the front wheel meets it at ``t = 0``, the
    rear one exactly ``L / V`` later (its profile evaluated ``L`` behind)."""
    from workbench.models import road

    v = setup.values
    L = float(v["cog_to_front_axle"]) + float(v["cog_to_rear_axle"])
    x = setup.speed * dt * np.arange(n + 1)
    out = np.zeros((n, 4))
    for j, behind in ((0, 0.0), (2, L)):  # FL, RL; the right wheels stay on a flat road
        height = np.asarray(road.bump(x - behind, float(v["bump_height"]), float(v["bump_length"])),
                            dtype=float)
        out[:, j] = np.diff(height) / dt
    return out


def _bump_duration(setup: FullCarSetup) -> float:
    v = setup.values
    L = float(v["cog_to_front_axle"]) + float(v["cog_to_rear_axle"])
    return (L + float(v["bump_length"])) / setup.speed + BUMP_SETTLE


def _peaks(response: SampledResponse) -> dict[str, float]:
    s = response.signals
    out = {f"bump_{name}_peak": float(np.max(np.abs(s[name]))) for name in ("heave_accel", "pitch_accel",
                                                                           "roll_accel")}
    for kind, signal in (("travel", "travel"), ("tyre_load", "tyre_load"), ("force", "effort")):
        out[f"bump_{kind}_peak"] = max(float(np.max(np.abs(s[f"{signal}_{c}"]))) for c in CORNERS)
    return out


def bump_response(setup: FullCarSetup, matrices: Sequence[np.ndarray]) -> SampledResponse:
    """The closed loop over the left-wheel bump (:func:`bump_road`; the step divides ``L / V``):
    signals :data:`BUMP_SIGNALS`."""
    from workbench.control.stationary import closed_loop_matrices
    from workbench.models import ride
    from workbench.problems.full_car_active.plant import road_plant

    lp = road_plant(setup.car, setup.measurements)
    Acl, Bcl, Ccl = closed_loop_matrices(lp, *matrices)
    dt = setup.road.delay / max(1, math.ceil(setup.road.delay / BUMP_STEP))
    n = math.ceil(_bump_duration(setup) / dt) + 1
    y = ride.lsim(Acl, Bcl, Ccl, np.zeros((Ccl.shape[0], 4)), bump_road(setup, dt, n), dt)
    return SampledResponse(dt * np.arange(n), {name: y[:, lp.outputs.index(name)] for name in BUMP_SIGNALS})


def design_metrics(setup: FullCarSetup, controller: control.LTI
                   ) -> tuple[dict[str, float], MuCurve | None, SampledResponse | None]:
    """Every output of :class:`FullCarActive` for one controller (NaN where the loop is unstable), the μ
    curve and the bump response (None when unstable)."""
    import control

    from workbench.control.hinf import lower_lft
    from workbench.control.norms import hinf_norm
    from workbench.control.stationary import closed_loop_matrices, controller_matrices
    from workbench.problems.full_car_active.plant import road_plant

    out = {o.name: math.nan for o in FullCarActive.outputs}
    k = control.ss(controller)
    matrices = controller_matrices(k, setup.nmeas, setup.ncon)
    abscissa = spectral_abscissa(setup, matrices)
    out["spectral_abscissa"] = abscissa
    if abscissa >= 0:
        return out, None, None
    Acl, Bcl, Ccl = closed_loop_matrices(road_plant(setup.car, setup.measurements), *matrices)
    out.update(summarise(setup, grid_rms(setup, Acl, Bcl, Ccl)))
    out["hinf_norm"] = hinf_norm(lower_lft(setup.plant, k, setup.nmeas, setup.ncon)).norm
    mu, curve = mu_metrics(setup.uncertain_plant(), k, MU_OMEGA, MU_UPPER)
    out.update(mu)
    response = bump_response(setup, matrices)
    out.update(_peaks(response))
    return out, curve, response


def ride_views(values: Mapping[str, Any], controller: ControllerRecord,
               freq: np.ndarray = rv.FREQ) -> rv.RideViews:
    """The seat-acceleration PSD on the spec's two-track road (:func:`full_car_ride.elevation_csd`: the
    isotropic coherence and the exact delay, as :func:`grid_rms`) and the heave, pitch and roll
    transmissibilities (:func:`full_car_ride.road_patterns`) of ``controller`` (inputs: its measurements)
    closed on the unreduced car's :func:`plant.road_plant`."""
    from workbench.problems.full_car_active.plant import road_plant

    loop = rv.closed_loop(road_plant(full_car_ride.car(values), controller.inputs), controller)
    return rv.views(loop, "seat_accel_z", full_car_ride.BODY_ROWS, full_car_ride.road_patterns(values),
                    full_car_ride.elevation_csd(values, float(values["speed"])), freq)


def ride_figures(values: Mapping[str, Any], best: Mapping[str, Result],
                 colors: Mapping[str, str]) -> list[Figure]:
    """The seat PSD (Wk-weighted and unweighted) and the heave, pitch and roll transmissibilities of each
    design with a stable LTI loop (:func:`ride_views`); an MPC is not LTI and is named in the captions as
    not drawn."""
    road = (f"at the seat point, {float(values['speed']):g} m/s on the two-track ISO 8608 class "
            f"{values['road_class']} road, {values['coherence']} coherence, the rear wheels exactly L / V "
            "behind the front")
    return ride_plots(best, "spectral_abscissa", lambda k: ride_views(values, k), road, colors)


# ------------------------------------------------------------------ MPC
@dataclass
class MpcRun:
    """One closed-loop MPC simulation: the outputs :data:`plant.STOCHASTIC_OUTPUTS` on the record grid and
    the QP statistics (``failures``: steps where OSQP did not report ``solved``; the previous plan's next
    move was applied)."""

    t: np.ndarray
    y: np.ndarray
    steps: int
    failures: int
    iterations: int


def simulate_mpc(setup: FullCarSetup, design: MpcDesign, road_velocity: np.ndarray, dt: float,
                 road_start: np.ndarray | None = None) -> MpcRun:
    """The MPC on the car: the car (warp integrator included) propagated exactly every ``dt`` (forces and
    road velocities held), the MPC acting every ``design.dt`` (a whole number of ``dt``) from the measured
    state ``(R x, u_prev)`` and the measured warp ``ξ = l·x`` held over its horizon.

    The car starts at rest, or, given the elevations under the wheels at the start ``road_start`` (m, FL
    FR RL RR), on that road's static warp (:func:`workbench.models.ride.static_projector`): a start at
    rest would leave a constant warp load for the whole run."""
    from workbench.control.mpc import LinearMpc
    from workbench.models.ride import discretise, static_projector
    from workbench.problems.full_car_active.plant import road_plant, warp_split

    m = int(round(design.dt / dt))
    if m < 1 or abs(design.dt / dt - m) > 1e-6 * m:
        raise ValueError(f"the MPC's dt = {design.dt} s must be a whole number of simulation steps ({dt} s)")
    lp = road_plant(setup.car, setup.measurements)
    split = warp_split(setup.car)
    phi, gamma = discretise(lp.A, np.hstack([lp.Bw, lp.Bu]), dt)
    gw, gu = gamma[:, :4], gamma[:, 4:]
    mpc = LinearMpc(setup.mpc_model(design.dt), design.options)
    N = design.options.horizon
    n = road_velocity.shape[0]
    x = np.zeros(lp.n_states) if road_start is None else static_projector(lp.A) @ lp.Bw @ road_start
    u, plan = np.zeros(4), np.zeros((0, 4))
    y = np.zeros((n, len(lp.outputs)))
    steps = failures = iterations = 0
    for k in range(n):
        if k % m == 0:
            new = mpc.step(np.concatenate([split.R @ x, u]), u, np.full((N + 1, 1), split.left @ x))
            steps, iterations = steps + 1, iterations + new.iterations
            if new.solved:
                u, plan = np.asarray(new.u[0], dtype=float), np.asarray(new.u[1:], dtype=float)
            else:
                failures += 1
                u, plan = (plan[0], plan[1:]) if plan.shape[0] else (u, plan)
        y[k] = lp.Cz @ x + lp.Dzu @ u
        x = phi @ x + gw @ road_velocity[k] + gu @ u
    return MpcRun(dt * np.arange(n), y, steps, failures, iterations)


def mpc_road(setup: FullCarSetup, dt: float, seconds: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Road velocities ``(n, 4)`` of a synthesised two-track road (the spec's class and coherency over the
    mean track, the rear wheels in the front ones' tracks ``L`` behind), each held at its step's mean, and
    the elevations under the four wheels at the start (m)."""
    from workbench.models import road_tracks

    v = setup.values
    L = float(v["cog_to_front_axle"]) + float(v["cog_to_rear_axle"])
    track = 0.5 * (float(v["front_track"]) + float(v["rear_track"]))
    spacing = 0.05  # m: the band's top 2 cycle/m (40 Hz at 20 m/s) at 0.1 cycle per sample
    tracks = road_tracks.synthesize_tracks(road_tracks.iso8608_road(str(v["road_class"])), track,
                                           setup.speed * seconds + L + 10.0, spacing,
                                           np.random.default_rng(seed), band=(0.01, 0.1 / spacing),
                                           model=str(v["coherence"]))
    _, z, _ = road_tracks.wheel_inputs(tracks, setup.speed, seconds, dt, "full", wheelbase=L)
    return np.diff(z, axis=0) / dt, z[0]


def _monte_carlo(setup: FullCarSetup, per_road: Sequence[Mapping[str, float]]
                 ) -> tuple[dict[str, float], dict[str, float]]:
    """The family's RMS outputs (:func:`summarise`) of the mean over the roads of each signal's RMS, and
    their standard errors ``s / sqrt(n)``, ``s`` the sample standard deviation of each road's own
    summary. (Summarising the mean, not averaging each road's summary: the mean of the worse corner's
    RMS per road would be biased up by the roads' scatter between two equal corners.)"""
    names = per_road[0].keys()
    mean = {name: float(np.mean([r[name] for r in per_road])) for name in names}
    each = [summarise(setup, r) for r in per_road]
    return summarise(setup, mean), {name: float(np.std([e[name] for e in each], ddof=1) / np.sqrt(len(each)))
                                    for name in each[0]}


def _not_lti(outputs: Mapping[str, float]) -> dict[str, float]:
    """Every family output: ``outputs``, NaN for the LTI ones (poles, H∞ norm, μ)."""
    return {o.name: float(outputs.get(o.name, math.nan)) for o in FullCarActive.outputs}


def _seat_filters() -> tuple[tuple[str, str], ...]:
    """``(car output, ISO 2631-1 weighting)`` of each seat axis of :data:`SEAT_AXES`, in its order."""
    from workbench.models import iso2631

    return tuple((row, iso2631.SEATED_AXES[axis].weighting) for axis, row in SEAT_AXES)


def semi_active_metrics(setup: FullCarSetup, design: Design) -> tuple[dict[str, float], Design]:
    """The outputs of a semi-active design (``design.semi_active``), measured by simulation, and the design
    with its bump response and Monte-Carlo statistics.

    RMS values: each signal's RMS over one road period after ``settle`` of
    :meth:`SemiActiveModel.random_ride` (two tracks, the spec's class, speed and coherency; the seat axes
    weighted by their ISO 2631-1 filters in the simulation), averaged over the design's seeds and
    summarised as the LTI designs (:func:`summarise`: the worse corner per axle, the VTV;
    :func:`_monte_carlo`); their standard errors and the mean damper powers go to ``reported``. Bump
    peaks: the LTI designs' bump on the same grid (:func:`bump_road`). The LTI outputs are undefined."""
    from workbench.models.semi_active import simulate_car, weighted_name

    record = design.semi_active
    model = setup.semi_active_model()
    if record.corners != model.car.corners:
        raise ValueError(f"a semi-active design for corners {record.corners} on a car with corners "
                         f"{model.car.corners}")
    laws, dampers = record.laws(), record.dampers()
    road_class = str(setup.values["road_class"])
    ride = model.random_ride(laws, dampers, road_class=road_class, speed=setup.speed, seeds=record.seeds,
                             duration=record.duration, dt=record.dt, settle=record.settle,
                             weighted_outputs=_seat_filters())
    keys = {**{name: f"{name}_rms" for name in ("heave_accel", "pitch_accel", "roll_accel")},
            **{f"iso_{axis}": f"{weighted_name(*f)}_rms" for (axis, _), f in
               zip(SEAT_AXES, _seat_filters(), strict=True)},
            **{f"{kind}_{c}": f"{kind}_{c}_rms" for kind in ("travel", "tyre_load") for c in CORNERS},
            **{f"effort_{c}": f"force_{c}_rms" for c in CORNERS}}
    per_seed = [{name: float(ride.rms[key][i]) for name, key in keys.items()}
                for i in range(len(record.seeds))]
    outputs, se = _monte_carlo(setup, per_seed)
    dt = setup.road.delay / max(1, math.ceil(setup.road.delay / BUMP_STEP))
    n = math.ceil(_bump_duration(setup) / dt) + 1
    series = simulate_car(model.car, laws, dampers, bump_road(setup, dt, n), dt).series
    damper = {f"effort_{c}": f"force_{c}" for c in CORNERS}  # the damper's whole force
    response = SampledResponse(dt * np.arange(n), {name: series[damper.get(name, name)]
                                                   for name in BUMP_SIGNALS})
    outputs |= _peaks(response)
    reported = {**design.reported, "rms_by": f"Monte Carlo: {len(record.seeds)} synthesised two-track class "
                f"{road_class} roads of {record.duration:g} s (seeds stored), dt = {record.dt:g} s",
                "standard_error": se,
                "damper_power": {c: float(ride.mean[f"damper_power_{c}"]) for c in model.car.corners}}
    return _not_lti(outputs), replace(design, time_response=response, reported=reported)


def mpc_metrics(setup: FullCarSetup, design: MpcDesign, seed: int
                ) -> tuple[dict[str, float], SampledResponse, dict[str, Any]]:
    """Every output for an MPC design by simulation: the bump peaks, the RMS values (the mean over
    :data:`MPC_ROADS` synthesised roads of ``mpc_road_seconds``, seeds ``road_seeds(seed, MPC_ROADS)``, the
    first :data:`MPC_SETTLING` s of each left out; seat axes ISO-weighted by :func:`iso2631.weighted_signal`)
    with their standard errors, and the QP statistics. The linear outputs are NaN (stored as None)."""
    from workbench.models import iso2631
    from workbench.models.semi_active import road_seeds
    from workbench.problems.full_car_active.plant import STOCHASTIC_OUTPUTS

    dt = design.dt / max(1, math.ceil(design.dt / BUMP_STEP))
    n = math.ceil(_bump_duration(setup) / dt) + 1
    on_bump = simulate_mpc(setup, design, bump_road(setup, dt, n), dt)
    response = SampledResponse(on_bump.t, {s: on_bump.y[:, STOCHASTIC_OUTPUTS.index(s)]
                                           for s in BUMP_SIGNALS})
    seconds = float(setup.values["mpc_road_seconds"])
    seeds = road_seeds(seed, MPC_ROADS)
    runs = [simulate_mpc(setup, design, velocity, dt, start)
            for velocity, start in (mpc_road(setup, dt, seconds, s) for s in seeds)]
    per_road = []
    for run in runs:
        keep = run.t >= MPC_SETTLING
        rms = {name: float(np.sqrt(np.mean(run.y[keep, j] ** 2)))
               for j, name in enumerate(STOCHASTIC_OUTPUTS)}
        for axis, row in SEAT_AXES:
            weighted = iso2631.weighted_signal(run.y[:, STOCHASTIC_OUTPUTS.index(row)], dt,
                                               iso2631.SEATED_AXES[axis].weighting)
            rms[f"iso_{axis}"] = float(np.sqrt(np.mean(weighted[keep] ** 2)))
        per_road.append(rms)
    outputs, se = _monte_carlo(setup, per_road)
    out = _not_lti(outputs | _peaks(response))
    stats = (on_bump, *runs)
    steps = sum(r.steps for r in stats)
    reported = {"mpc_steps": float(steps), "osqp_failures": float(sum(r.failures for r in stats)),
                "mean_iterations": sum(r.iterations for r in stats) / max(steps, 1),
                "road_seeds": list(seeds), "standard_error": se,
                "rms_by": f"simulation of {len(seeds)} synthesised two-track roads of {seconds:g} s (seeds "
                          f"stored), the first {MPC_SETTLING:g} s of each left out"}
    return out, response, reported
