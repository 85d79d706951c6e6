"""Active suspension of the pitch-plane half car: one actuator force per axle (book Sec. 3.3.2).

One physical loop (:mod:`workbench.problems.half_car_active.plant`: the bicycle pitch–bounce car of
Eq. 3.92–3.95, a white ISO 8608 road at the front wheel, the rear wheel on the same road ``L / V``
later, a controller reading the spec's measurements and commanding the two forces) designed by the
generic design solvers (:mod:`workbench.solvers.control_designs`: ``passive``, ``hinf``, ``musyn``,
``lqg``) on the family's :class:`HalfCarSetup`, and every design measured the same way
(:meth:`HalfCarActive.measure_controller`):

- the stationary RMS on the *real* road, not the design plants' Padé approximation
  (:func:`stationary_rms`): the controller closed on the car's :func:`plant.road_plant` (both road
  velocities as inputs), the ISO 2631-1 Wk filter in series with the seat acceleration, driven by the
  spec's ISO 8608 class at its speed with the rear wheel exactly ``L / V`` behind the front
  (:func:`road_velocity_csd`), integrated over frequency by the adaptive quadrature with an error
  estimate (:func:`workbench.models.spectral.output_variances`, relative tolerance :data:`RMS_RTOL`
  on each variance; the estimate is the output ``rms_error``): heave and pitch acceleration, the Wk
  weighted acceleration at the seat point, both travels, both dynamic tyre loads and both forces;
- the peak responses over a cosine bump (``road.bump``) met by the front wheel and, ``L / V`` later
  (exactly: the time step divides the delay), by the rear one, by a zero-order-hold simulation of the
  closed loop on the car without the Padé states (:func:`workbench.models.ride.lsim`; the road
  velocity held at each step's mean, so the road displacement is exact at the samples);
- the nominal weighted H∞ norm and μ upper bounds (real sprung-mass and pitch-inertia blocks,
  complex performance block) over frequency.

Two kinds of design are not LTI and are measured by simulation, in the same output names:

- **semi-active dampers** (the design solver ``semi_active`` on :meth:`HalfCarSetup.semi_active_model`:
  the car without its two dampers, a semi-active damper per axle; :meth:`HalfCarActive.measure_semi_active`):
  the RMS values are the mean over the design's seeds of a Monte Carlo on synthesised ISO 8608 roads
  (:func:`workbench.models.semi_active.random_ride_car`, the rear wheel on the front's road exactly
  ``L / V`` later), the bump peaks on the same bump and grid as the LTI designs. The force columns
  are then the damper's whole force (an active design's are the actuator's, beside the passive damper);
- **MPC** (the design solver ``mpc`` on :meth:`HalfCarSetup.mpc_model`, :mod:`.mpc`;
  :meth:`HalfCarActive.measure_mpc`): the bump, and the first :data:`MPC_ROADS` of the same synthesised
  roads the semi-active designs are measured on (the run's seed).

Neither has an H∞ norm, μ or poles: those outputs are undefined (empty in the table).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import astuple, dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench.figures import Column, DesignSection, Figure
from workbench.problems import active_ride
from workbench.problems import ride_views as rv
from workbench.problems.base import (
    NON_NEGATIVE,
    PADE_ORDERS,
    POSITIVE,
    REAL,
    SPREAD,
    ControlFamily,
    ControlSetup,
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

    from workbench.control.mpc import DiscreteModel
    from workbench.control.stationary import LinearPlant
    from workbench.control.uncertainty import UncertainPlant
    from workbench.models.spectral import CrossSpectrum
    from workbench.problems.half_car_active.plant import HalfCar, HalfCarWeights

ROAD_CLASSES = "ABCDEFGH"
#: Which noise parameter sizes each measurement's sensor noise.
NOISE_OF = {"travel_front": "travel_noise", "travel_rear": "travel_noise", "heave_velocity": "velocity_noise",
            "pitch_rate": "velocity_noise", "heave_accel": "acceleration_noise",
            "pitch_accel": "acceleration_noise"}
MU_OMEGA = np.logspace(-1, 3, 120)  # rad/s
MU_UPPER = "balanced"  # the balanced D-scaling bound, real blocks covered as complex scalars
BUMP_STEP = 5e-4  # s: the largest step of the bump simulation (it is shortened to divide L / V)
BUMP_SETTLE = 3.0  # s of simulation after the rear wheel leaves the bump
#: The MPC's random roads: how many of the run's road seeds (those of a semi-active design with the same
#: run seed), their period and the run before it (s), and the largest step of the simulation (s).
MPC_ROADS = 2
MPC_ROAD_SECONDS = 30.0
MPC_ROAD_SETTLE = 5.0
MPC_ROAD_STEP = 1e-3
#: Relative tolerance of the adaptive quadrature of each RMS output's variance (:func:`stationary_rms`):
#: 1e-8 costs about 0.02 s per design (6400 frequencies for the LQG loop).
RMS_RTOL = 1e-8


def _road_class(text: Any) -> str:
    value = str(text).strip().upper()
    if len(value) != 1 or value not in ROAD_CLASSES:
        raise ValueError(f"road_class {text!r} is not an ISO 8608 class; allowed: {', '.join(ROAD_CLASSES)}")
    return value


def _split(text: Any) -> tuple[str, ...]:
    return tuple(n.strip() for n in str(text).split(",") if n.strip())


def car(values: Mapping[str, Any]) -> HalfCar:
    """The pitch-plane car of the spec."""
    from workbench.problems.half_car_active.plant import HalfCar

    return HalfCar(*(float(values[k]) for k in ("ms", "iy", "a", "b", "ksf", "ksr", "csf", "csr", "muf",
                                                 "mur", "ktf", "ktr", "seat")))


def weights(values: Mapping[str, Any]) -> HalfCarWeights:
    """The design weights of the spec; the road intensity is half the ISO 8608 one-sided velocity PSD."""
    from workbench.models.road import iso8608_velocity_psd
    from workbench.problems.half_car_active.plant import HalfCarWeights

    q = 0.5 * iso8608_velocity_psd(str(values["road_class"]), float(values["speed"]))
    noise = {m: float(values[NOISE_OF[m]]) for m in _split(values["measurements"])}
    return HalfCarWeights.from_texts(str(values["heave_weight"]), str(values["pitch_weight"]),
                                     str(values["effort_weight"]), float(values["travel_limit"]),
                                     car(values).static_loads(), float(values["max_force"]), q, noise)


def _measurement_names() -> tuple[str, ...]:
    from workbench.problems.half_car_active.plant import MEASUREMENT_NAMES

    return MEASUREMENT_NAMES


@dataclass(frozen=True, kw_only=True)
class HalfCarSetup(ControlSetup):
    """What a design needs: the weighted generalised plant (:class:`ControlSetup`) and the car, weights,
    uncertainty, delay order and bump the family's metrics use."""

    car: HalfCar
    speed: float
    road_class: str
    weights: HalfCarWeights
    spread_mass: float
    spread_inertia: float
    pade_order: int
    bump_height: float
    bump_length: float

    def uncertain_plant(self) -> UncertainPlant:
        """The weighted plant with the sprung-mass and pitch-inertia blocks pulled out."""
        from workbench.problems.half_car_active.plant import uncertain_plant

        return uncertain_plant(self.car, self.speed, self.weights, self.spread_mass, self.spread_inertia,
                               self.pade_order)

    def stochastic_plant(self) -> LinearPlant:
        """The loop driven by the white road (unit intensity: the spec's road class) through the Padé delay,
        for LQG and the spectral abscissa (the RMS outputs use the exact delay, :func:`stationary_rms`)."""
        from workbench.problems.half_car_active.plant import stochastic_plant

        return stochastic_plant(self.car, self.speed, self.weights, self.pade_order)

    @property
    def delay(self) -> float:
        """The rear wheel's delay behind the front one, ``L / V`` (s)."""
        return self.car.wheelbase / self.speed

    def semi_active_model(self) -> SemiActiveModel:
        """The car without its dampers, a semi-active corner per axle: the pitch plane on the front and
        rear road velocities (the rear ``L / V`` later), the spec's damping as the passive one, and for
        the clipped-optimal law the stochastic plant of the undamped car (its car states first, then the
        Padé delay's)."""
        from workbench.models import pitch_plane
        from workbench.models.semi_active import LinearCar
        from workbench.problems.half_car_active.plant import stochastic_plant

        undamped = replace(self.car, csf=0.0, csr=0.0)
        car = LinearCar.from_state_space(*pitch_plane.actuated_state_space(*astuple(undamped)),
                                         states=pitch_plane.STATES, outputs=pitch_plane.OUTPUTS,
                                         corners=("front", "rear"),
                                         wheel_states=("wheel_front_velocity", "wheel_rear_velocity"),
                                         damper_outputs=("damper_velocity_front", "damper_velocity_rear"))
        return SemiActiveModel(car, (self.car.csf, self.car.csr),
                               stochastic_plant(undamped, self.speed, self.weights, self.pade_order),
                               (0.0, self.delay))

    def mpc_model(self, dt: float) -> DiscreteModel:
        """The full-state prediction model at ``dt`` (:func:`.mpc.prediction_model`): outputs
        :data:`.mpc.MODEL_OUTPUTS` (SI), inputs the two forces (N). ``ValueError`` (one line) for a ``dt``
        the family cannot simulate: no step of at most :data:`BUMP_STEP` divides both ``dt`` and ``L / V``."""
        from workbench.problems.half_car_active.mpc import grid, prediction_model

        grid(dt, self.delay, BUMP_STEP)
        return prediction_model(self.car, dt)


def _rms_outputs() -> tuple[Output, ...]:
    return tuple(Output(f"{name}_rms", unit, f"RMS {text}, ISO 8608 road (spec's class and speed)",
                        per_design=True) for name, unit, text in (
        ("heave_accel", "m/s^2", "heave acceleration"), ("pitch_accel", "rad/s^2", "pitch acceleration"),
        ("seat_wk", "m/s^2", "ISO 2631-1 Wk weighted vertical acceleration at the seat point"),
        ("travel_front", "m", "front suspension travel"), ("travel_rear", "m", "rear suspension travel"),
        ("tyre_load_front", "N", "front dynamic tyre load"),
        ("tyre_load_rear", "N", "rear dynamic tyre load"),
        ("force_front", "N", "front actuator force"), ("force_rear", "N", "rear actuator force")))


#: The adaptive quadrature's error estimate of the LTI RMS outputs (:func:`stationary_rms`).
RMS_ERROR = Output("rms_error", "", "largest estimated relative error of an RMS output of an LTI design "
                   "(adaptive quadrature, exact delay)", per_design=True)


BUMP_SIGNALS = ("heave_accel", "pitch_accel", "travel_front", "travel_rear", "tyre_load_front",
                "tyre_load_rear", "effort_front", "effort_rear")


def _bump_outputs() -> tuple[Output, ...]:
    units = ("m/s^2", "rad/s^2", "m", "m", "N", "N", "N", "N")
    return tuple(Output(f"bump_{name}_peak", unit, f"peak |{name}| over the bump (exact delay)",
                        per_design=True) for name, unit in zip(BUMP_SIGNALS, units, strict=True))


class HalfCarActive(ControlFamily):
    name = "half_car_active"
    description = ("Active suspension of the pitch-plane half car, one actuator per axle: synthesised "
                   "controllers (H∞, μ, LQG) judged by the exact RMS on an ISO 8608 road, a bump and μ")
    equations = "Eq. 3.92–3.95 (pitch plane); ISO 8608 road, ISO 2631-1 Wk"
    variables_optional = True
    parameters = (
        Parameter("ms", 690.0, "kg", "sprung mass m_s", domain=POSITIVE),
        Parameter("iy", 1222.0, "kg*m^2", "pitch inertia I_y about the CoG", domain=POSITIVE),
        Parameter("a", 1.3, "m", "CoG to front axle", domain=POSITIVE),
        Parameter("b", 1.5, "m", "CoG to rear axle", domain=POSITIVE),
        Parameter("ksf", 18e3, "N/m", "front suspension stiffness (axle)", domain=POSITIVE),
        Parameter("ksr", 22e3, "N/m", "rear suspension stiffness (axle)", domain=POSITIVE),
        Parameter("csf", 1000.0, "N*s/m", "front damping (axle)", domain=NON_NEGATIVE),
        Parameter("csr", 1200.0, "N*s/m", "rear damping (axle)", domain=NON_NEGATIVE),
        Parameter("muf", 40.0, "kg", "front unsprung mass (axle)", domain=POSITIVE),
        Parameter("mur", 45.0, "kg", "rear unsprung mass (axle)", domain=POSITIVE),
        Parameter("ktf", 200e3, "N/m", "front tyre stiffness (axle)", domain=POSITIVE),
        Parameter("ktr", 200e3, "N/m", "rear tyre stiffness (axle)", domain=POSITIVE),
        Parameter("seat", 0.3, "m", "seat point ahead of the CoG (Wk RMS there)", domain=REAL),
        Parameter("speed", 20.0, "m/s", "speed: the road's intensity and the wheelbase delay L / V",
                  domain=POSITIVE),
        Parameter("road_class", "C", "", "ISO 8608 road class A–H", parse=_road_class),
        Parameter("pade_order", 8, "", "order of the Padé approximant of the delay L / V in the design "
                  "plants", domain=PADE_ORDERS),
        Parameter("spread_mass", 0.2, "", "relative uncertainty of the sprung mass m_s (1 ± spread)",
                  domain=SPREAD),
        Parameter("spread_inertia", 0.2, "", "relative uncertainty of the pitch inertia I_y (1 ± spread)",
                  domain=SPREAD),
        *active_ride.design_weights(roll=False),
        Parameter("measurements", "travel_front, travel_rear, heave_velocity, pitch_rate", "",
                  "what the controller reads, in its input order",
                  parse=names_parser(_measurement_names, "measurement")),
        *active_ride.sensor_noises("pitch-rate"),
        Parameter("bump_height", 0.05, "m", "cosine bump height", domain=POSITIVE),
        Parameter("bump_length", 2.0, "m", "cosine bump length", domain=POSITIVE),
    )
    outputs = (
        Output("spectral_abscissa", "1/s", "largest real part of the closed-loop poles (< 0: stable)",
               per_design=True),
        Output("hinf_norm", "", "nominal closed-loop H∞ norm of the weighted plant", per_design=True),
        Output("mu_rs_peak", "", "peak μ upper bound, robust stability (m_s, I_y real)", per_design=True),
        Output("mu_rp_peak", "", "peak μ upper bound, robust performance", per_design=True),
        *_rms_outputs(),
        RMS_ERROR,
        *_bump_outputs(),
    )

    def validate(self, parameters: Mapping[str, Any], variables: Sequence[str]) -> None:
        if variables:
            raise ValueError(f"{', '.join(sorted(variables))} cannot be a decision variable of {self.name}: "
                             "its designs are synthesised (no tuned gains)")
        weights(parameters)  # the car and weights together (static loads, noise of each measurement)

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        return {}  # every output is measured per design (no per-candidate outputs)

    def setup(self, problem: Problem, design: Mapping[str, Any] | None = None) -> HalfCarSetup:
        """The weighted generalised plant ``P`` (inputs ``(road, noise_<m>..., force_front, force_rear)``,
        outputs the eight weighted performance signals and the measurements) and what the metrics need."""
        from workbench.problems.half_car_active.plant import CONTROLS, generalised_plant

        v = problem.parameters
        the_car, w = car(v), weights(v)
        order = int(v["pade_order"])
        return HalfCarSetup(plant=generalised_plant(the_car, float(v["speed"]), w, order),
                            nmeas=len(w.measurements), ncon=len(CONTROLS), measurements=w.measurements,
                            controls=CONTROLS, design_values=self.design_values(problem, design),
                            hinf_output="hinf_norm", mpc_preview=False, car=the_car, speed=float(v["speed"]),
                            road_class=str(v["road_class"]), weights=w, spread_mass=float(v["spread_mass"]),
                            spread_inertia=float(v["spread_inertia"]), pade_order=order,
                            bump_height=float(v["bump_height"]), bump_length=float(v["bump_length"]))

    def measure_controller(self, setup: HalfCarSetup, design: Design) -> tuple[dict[str, Any], Design]:
        """RMS, bump peaks, H∞ norm and μ of the design, with its μ curve and bump response."""
        metrics, mu, response = design_metrics(setup, design.controller.system())
        return metrics, replace(design, mu=mu, time_response=response)

    def measure_semi_active(self, setup: HalfCarSetup, design: Design) -> tuple[dict[str, Any], Design]:
        """A semi-active design measured by simulation (:func:`semi_active_metrics`)."""
        return semi_active_metrics(setup, design)

    def measure_mpc(self, setup: HalfCarSetup, design: Design, seed: int) -> tuple[dict[str, Any], Design]:
        """An MPC design measured by simulation (:func:`mpc_metrics`)."""
        return mpc_metrics(setup, design, seed)

    def design_section(self, problem: Problem, results: Any) -> DesignSection | None:
        """The designs side by side: the table, the bump responses, the ride views of the LTI designs
        (:func:`ride_figures`: seat PSD, Bode diagrams of the transmissibilities), the singular values of
        their weighted closed loops and μ_RP over frequency (upper and lower bounds, the line μ = 1)."""
        best = self.best_designs(problem, results)
        if not best:
            return None
        colors = design_colors(best)
        figures = response_plots(best, (("heave_accel", "m/s²"), ("pitch_accel", "rad/s²"),
                                        ("travel_front", "m"), ("travel_rear", "m")),
                                 "{signal} over the bump (front wheel at t = 0, the rear one L / V later)",
                                 colors)
        figures += ride_figures(problem.parameters, best, colors)
        sigma = sigma_plot(best, "spectral_abscissa", self.setup(problem), colors)
        mu = mu_plot(best, "sprung mass and pitch inertia real, complex performance block; balanced "
                           "D-scaling upper bound, the real blocks covered as complex scalars", colors)
        return DesignSection(DESIGN_INTRO, DESIGN_COLUMNS, design_rows(best, DESIGN_COLUMNS),
                             tuple(figures) + tuple(f for f in (sigma, mu) if f is not None))


#: The design table: the μ peaks pass below 1 (the whole uncertainty set holds).
DESIGN_COLUMNS = (Column("hinf_norm", "H∞ nominal"), Column("mu_rs_peak", "μ RS peak", below=1.0),
                  Column("mu_rp_peak", "μ RP peak", below=1.0),
                  *(Column(key, heading, unit) for key, heading, unit in (
    ("heave_accel_rms", "RMS z̈", "m/s²"),
    ("pitch_accel_rms", "RMS θ̈", "rad/s²"), ("seat_wk_rms", "RMS Wk seat", "m/s²"),
    ("travel_front_rms", "RMS s_f", "m"), ("travel_rear_rms", "RMS s_r", "m"),
    ("tyre_load_front_rms", "RMS F_tf", "N"), ("tyre_load_rear_rms", "RMS F_tr", "N"),
    ("force_front_rms", "RMS F_f", "N"), ("force_rear_rms", "RMS F_r", "N"),
    ("bump_heave_accel_peak", "bump peak z̈", "m/s²"), ("bump_travel_front_peak", "bump peak s_f", "m"))))
DESIGN_INTRO = ("The best run of each solver on one loop: RMS on the ISO 8608 road with the rear wheel "
                "exactly L / V behind the front (adaptive quadrature; the design plants' Padé delay is for "
                "the synthesis only), peaks over a cosine bump simulated "
                "with the exact delay, the nominal weighted H∞ norm and μ with the sprung mass and pitch "
                "inertia uncertain (< 1: the performance holds for the whole set). The semi-active dampers "
                "and the MPC are not LTI: their RMS values are means over simulated synthesised roads (the "
                "rear wheel exactly L / V behind; seeds and standard errors in each run's design record), "
                "and they have no H∞ norm or μ (—). The force columns are the actuator's force beside the "
                "passive damper, or the semi-active damper's whole force.")


#: The body acceleration (an output of :func:`plant.road_plant`) each road pattern of the ride views drives.
BODY_ROWS = {"heave": "heave_accel", "pitch": "pitch_accel"}


def _pitch_csd(speed: float, road_class: str, wheelbase: float,
               spectrum: Callable[..., np.ndarray]) -> CrossSpectrum:
    """``ω ↦ spectrum(ω, speed, ISO 8608 road_class, "pitch", wheelbase=wheelbase)`` (one-sided per rad/s,
    front then rear wheel): :func:`road_tracks.displacement_csd` or :func:`road_tracks.velocity_csd`."""
    from workbench.models import road_tracks

    road = road_tracks.iso8608_road(road_class)

    def csd(omega: np.ndarray) -> np.ndarray:
        return spectrum(omega, speed, road, "pitch", wheelbase=wheelbase)

    return csd


def elevation_csd(values: Mapping[str, Any]) -> rv.ElevationCsd:
    """The front and rear wheels' road-elevation CSD (one-sided per rad/s) as a function of ω: the spec's
    ISO 8608 class at its speed, the rear wheel on the front's road exactly ``L / V`` later
    (:func:`road_tracks.displacement_csd`, layout ``"pitch"``)."""
    from workbench.models import road_tracks

    return _pitch_csd(float(values["speed"]), str(values["road_class"]), car(values).wheelbase,
                      road_tracks.displacement_csd)


def road_velocity_csd(setup: HalfCarSetup) -> CrossSpectrum:
    """The front and rear wheels' road-velocity CSD (one-sided per rad/s): the setup's ISO 8608 class at its
    speed, the rear wheel exactly ``L / V`` behind (:func:`road_tracks.velocity_csd`). Its diagonal is the
    white ``S_v / 2π`` (``S_v`` the one-sided ISO 8608 velocity PSD per Hz), the stochastic plant's
    two-sided intensity ``q = S_v / 2`` over ``π``."""
    from workbench.models import road_tracks

    return _pitch_csd(setup.speed, setup.road_class, setup.car.wheelbase, road_tracks.velocity_csd)


def ride_views(values: Mapping[str, Any], controller: ControllerRecord,
               freq: np.ndarray = rv.FREQ) -> rv.RideViews:
    """The seat-acceleration PSD on the spec's road (:func:`elevation_csd`: the exact delay, not the design
    plants' Padé) and the heave and pitch transmissibilities of ``controller`` (inputs: its measurements)
    closed on the car's :func:`plant.road_plant`."""
    from workbench.problems.half_car_active.plant import road_plant

    the_car = car(values)
    loop = rv.closed_loop(road_plant(the_car, controller.inputs), controller)
    return rv.views(loop, "seat_accel", BODY_ROWS, rv.road_patterns(the_car.wheelbase), elevation_csd(values),
                    freq)


def ride_figures(values: Mapping[str, Any], best: Mapping[str, Result],
               colors: Mapping[str, str]) -> list[Figure]:
    """The seat PSD (Wk-weighted and unweighted) and the heave and pitch transmissibilities of each design
    with a stable LTI loop (:func:`ride_views`); the semi-active and MPC designs are not LTI and are named
    in the captions as not drawn."""
    road = (f"at the seat point, {float(values['speed']):g} m/s on the ISO 8608 class {values['road_class']} "
            "road, the rear wheel exactly L / V behind the front")
    return ride_plots(best, "spectral_abscissa", lambda k: ride_views(values, k), road, colors)


def stationary_rms(setup: HalfCarSetup, matrices: Sequence[np.ndarray]) -> tuple[float, dict[str, float]]:
    """The spectral abscissa of the loop on the stochastic plant (the car, the controller and the Padé
    states) and the RMS outputs with their error estimate ``rms_error`` (all NaN if unstable).

    The RMS values are those of the real road (module docstring): ``u = K y`` closed on
    :func:`plant.road_plant` with the Wk filter on ``seat_accel`` (:func:`with_output_filter`), its
    variances ``∫₀^∞ Re{h S hᴴ} dω`` with ``S`` = :func:`road_velocity_csd` (the exact delay
    ``e^{-jωL/V}`` in the cross terms) by :func:`workbench.models.spectral.output_variances` (breakpoint
    ``V / L``, where the cross terms start to oscillate). ``rms_error`` is the largest estimated error of
    a nonzero variance over twice it (the RMS's relative error)."""
    from workbench.control.stationary import OutputFilter, closed_loop_matrices, with_output_filter
    from workbench.models import iso2631, spectral
    from workbench.problems.half_car_active.plant import road_plant

    Acl, _, _ = closed_loop_matrices(setup.stochastic_plant(), *matrices)
    abscissa = float(np.max(np.linalg.eigvals(Acl).real))
    if abscissa >= 0:
        return abscissa, {o.name: math.nan for o in (*_rms_outputs(), RMS_ERROR)}
    Af, Bf, Cf, _ = iso2631.wk_state_space()
    lp = with_output_filter(road_plant(setup.car, setup.measurements),
                            OutputFilter("seat_wk", "seat_accel", Af, Bf, Cf))
    Acl, Bcl, Ccl = closed_loop_matrices(lp, *matrices)
    var = spectral.output_variances(Acl, Bcl, Ccl, np.zeros((Ccl.shape[0], Bcl.shape[1])),
                                    road_velocity_csd(setup), rtol=RMS_RTOL, breakpoints=(1.0 / setup.delay,))
    rms = dict(zip(lp.outputs, np.sqrt(np.maximum(var.value, 0.0)), strict=True))
    nonzero = var.value > 0
    names = {"force_front": "effort_front", "force_rear": "effort_rear"}
    out = {o.name: float(rms[names.get(o.name[:-4], o.name[:-4])]) for o in _rms_outputs()}
    out[RMS_ERROR.name] = float(np.max(var.error[nonzero] / (2 * var.value[nonzero])))
    return abscissa, out


def bump_road(setup: HalfCarSetup, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Times ``(N,)`` and road velocities ``(N, 2)`` (front, rear) of the cosine bump on the grid ``dt``
    (which divides ``L / V``): the front wheel meets it at ``t = 0``, the rear one exactly ``L / V`` later;
    each step holds its mean velocity, so the road displacement is exact at the samples."""
    from workbench.models import road
    from workbench.models.semi_active import delay_steps, delayed

    lag = delay_steps((setup.delay,), dt)[0]
    n = lag + math.ceil((setup.bump_length / setup.speed + BUMP_SETTLE) / dt) + 1
    t = dt * np.arange(n + 1)
    height = np.asarray(road.bump(setup.speed * t, setup.bump_height, setup.bump_length), dtype=float)
    return t[:-1], delayed(np.diff(height) / dt, (0, lag), periodic=False)


def bump_step(setup: HalfCarSetup) -> float:
    """The step of every bump simulation: the largest ``L / V / lag`` not above :data:`BUMP_STEP`."""
    return setup.delay / max(1, math.ceil(setup.delay / BUMP_STEP))


def bump_response(setup: HalfCarSetup, matrices: Sequence[np.ndarray]) -> SampledResponse:
    """The closed loop over the cosine bump, the rear road exactly ``L / V`` behind the front
    (module docstring): signals :data:`BUMP_SIGNALS`."""
    from workbench.control.stationary import closed_loop_matrices
    from workbench.models import ride
    from workbench.problems.half_car_active.plant import road_plant

    lp = road_plant(setup.car, setup.measurements)
    Acl, Bcl, Ccl = closed_loop_matrices(lp, *matrices)
    dt = bump_step(setup)
    t, w = bump_road(setup, dt)
    y = ride.lsim(Acl, Bcl, Ccl, np.zeros((Ccl.shape[0], 2)), w, dt)
    return SampledResponse(t, {name: y[:, lp.outputs.index(name)] for name in BUMP_SIGNALS})


#: The simulated series each family RMS output is (``seat_wk``: the Wk-weighted seat acceleration) and
#: each bump signal (``effort_*``: the force of the actuator or damper).
_SERIES = {"seat_wk": "seat_accel_wk", "effort_front": "force_front", "effort_rear": "force_rear"}


def _not_lti(outputs: Mapping[str, float]) -> dict[str, float]:
    """Every family output: ``outputs``, NaN for the LTI ones (poles, H∞ norm, μ) and any other."""
    return {o.name: float(outputs.get(o.name, math.nan)) for o in HalfCarActive.outputs}


def _peaks(signals: Mapping[str, np.ndarray]) -> dict[str, float]:
    return {f"bump_{name}_peak": float(np.max(np.abs(signals[name]))) for name in BUMP_SIGNALS}


def semi_active_metrics(setup: HalfCarSetup, design: Design) -> tuple[dict[str, float], Design]:
    """The outputs of a semi-active design (``design.semi_active``), measured by simulation, and the
    design with its bump response and Monte-Carlo statistics.

    RMS values: the mean over the design's seeds of :func:`~workbench.models.semi_active.random_ride_car`
    (one road period after ``settle``, the spec's road class and speed, the rear road ``L / V`` behind
    the front); their standard errors and the mean damper powers go to ``reported``. Bump peaks: the
    bump of the LTI designs on the same grid (:func:`bump_road`). The LTI outputs are undefined."""
    from workbench.models.semi_active import random_ride_car, simulate_car

    record = design.semi_active
    model = setup.semi_active_model()
    if record.corners != model.car.corners:
        raise ValueError(f"a semi-active design for corners {record.corners} on a car with corners "
                         f"{model.car.corners}")
    laws, dampers = record.laws(), record.dampers()
    ride = random_ride_car(model.car, laws, dampers, road_class=setup.road_class, speed=setup.speed,
                           seeds=record.seeds, delays=model.delays, duration=record.duration, dt=record.dt,
                           settle=record.settle, wk_outputs=("seat_accel",))
    keys = {o.name: f"{_SERIES.get(o.name[:-4], o.name[:-4])}_rms" for o in _rms_outputs()}
    outputs = {name: float(ride.mean[key]) for name, key in keys.items()}
    dt = bump_step(setup)
    t, w = bump_road(setup, dt)
    series = simulate_car(model.car, laws, dampers, w, dt).series
    signals = {name: series[_SERIES.get(name, name)] for name in BUMP_SIGNALS}
    outputs |= _peaks(signals)
    reported = {**design.reported, "rms_by": f"Monte Carlo: {len(record.seeds)} synthesised class "
                f"{setup.road_class} roads of {record.duration:g} s (seeds stored), dt = {record.dt:g} s",
                "standard_error": {name: float(ride.standard_error[key]) for name, key in keys.items()},
                "damper_power": {c: float(ride.mean[f"damper_power_{c}"]) for c in model.car.corners}}
    return _not_lti(outputs), replace(design, time_response=SampledResponse(t, signals), reported=reported)


def mpc_metrics(setup: HalfCarSetup, design: Design, seed: int) -> tuple[dict[str, float], Design]:
    """The outputs of an MPC design (``design.mpc``), measured by simulation (:mod:`.mpc`), and the
    design with its bump response and simulation statistics.

    Bump peaks: the bump of the LTI designs (:func:`bump_road`, on a grid that divides the MPC interval
    and ``L / V``). RMS values: the mean over the first :data:`MPC_ROADS` road seeds of the run's seed
    (:func:`~workbench.models.semi_active.road_seeds`: the roads of a semi-active design of the same run
    seed), one period of :data:`MPC_ROAD_SECONDS` after :data:`MPC_ROAD_SETTLE`, the Wk filter applied to
    the simulated seat acceleration. The LTI outputs are undefined."""
    from workbench.models import iso2631, ride
    from workbench.models.semi_active import delay_steps, delayed, iso8608_road_velocity, road_seeds
    from workbench.problems.half_car_active.mpc import grid, simulate_mpc

    mpc = design.mpc
    h = mpc.dt / grid(mpc.dt, setup.delay, BUMP_STEP)
    t, w = bump_road(setup, h)
    bump = simulate_mpc(mpc, setup.car, w, h)
    h_road = mpc.dt / grid(mpc.dt, setup.delay, MPC_ROAD_STEP)
    seeds = road_seeds(seed, MPC_ROADS)
    front = iso8608_road_velocity(setup.road_class, setup.speed, seeds, duration=MPC_ROAD_SECONDS, dt=h_road)
    n, lead = front.shape[1], int(round(MPC_ROAD_SETTLE / h_road))
    roads = delayed(front, delay_steps((0.0, setup.delay), h_road), periodic=True)[:, np.arange(-lead, n) % n]
    runs = [simulate_mpc(mpc, setup.car, r, h_road) for r in roads]
    Af, Bf, Cf, Df = iso2631.wk_state_space()
    values: dict[str, list[float]] = {o.name: [] for o in _rms_outputs()}
    for run in runs:
        signals = {**run.signals, "seat_accel_wk": ride.lsim(Af, Bf, Cf, Df, run.signals["seat_accel"],
                                                             h_road)[:, 0],
                   "force_front": run.signals["effort_front"], "force_rear": run.signals["effort_rear"]}
        for name in values:
            key = _SERIES.get(name[:-4], name[:-4])
            values[name].append(float(np.sqrt(np.mean(signals[key][lead:] ** 2))))
    outputs = {name: float(np.mean(v)) for name, v in values.items()} | _peaks(bump.signals)
    every = (bump, *runs)
    reported = {**design.reported, "road_seeds": list(seeds),
                "rms_by": f"simulation of {len(seeds)} synthesised class {setup.road_class} roads of "
                          f"{MPC_ROAD_SECONDS:g} s (seeds stored) after {MPC_ROAD_SETTLE:g} s, step "
                          f"{h_road:g} s",
                "standard_error": {name: float(np.std(v, ddof=1) / np.sqrt(len(v)))
                                   for name, v in values.items()},
                "median_step_ms": 1e3 * float(np.median(np.concatenate([r.step_time for r in every]))),
                "mpc_steps": int(sum(r.step_time.size for r in every)),
                "osqp_failures": int(sum(r.failures for r in every))}
    response = SampledResponse(bump.t, {name: bump.signals[name] for name in BUMP_SIGNALS})
    return _not_lti(outputs), replace(design, time_response=response, reported=reported)


def design_metrics(setup: HalfCarSetup, controller: control.LTI
                   ) -> tuple[dict[str, float], MuCurve | None, SampledResponse | None]:
    """Every output of :class:`HalfCarActive` for one controller (NaN where the loop is unstable), the μ
    curve and the bump response (None when unstable)."""
    import control

    from workbench.control.hinf import lower_lft
    from workbench.control.norms import hinf_norm
    from workbench.control.stationary import controller_matrices

    out = {o.name: math.nan for o in HalfCarActive.outputs}
    k = control.ss(controller)
    matrices = controller_matrices(k, setup.nmeas, setup.ncon)
    abscissa, rms = stationary_rms(setup, matrices)
    out.update(rms, spectral_abscissa=abscissa)
    if abscissa >= 0:
        return out, None, None
    out["hinf_norm"] = hinf_norm(lower_lft(setup.plant, k, setup.nmeas, setup.ncon)).norm
    mu, curve = mu_metrics(setup.uncertain_plant(), k, MU_OMEGA, MU_UPPER)
    out.update(mu)
    response = bump_response(setup, matrices)
    out.update({f"bump_{name}_peak": float(np.max(np.abs(response.signals[name]))) for name in BUMP_SIGNALS})
    return out, curve, response
