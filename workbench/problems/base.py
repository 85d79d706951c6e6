"""Problem: named variables, objectives and constraints over a model family.

A *family* is a physics model written once (NumPy or CasADi through
``workbench.models.backend``) that maps named parameters to named outputs.
A *Problem* picks some parameters as decision variables (with bounds), some
outputs as objectives (with a sense) and some outputs as constraints (with
limits), and fixes the rest of the parameters. It reads like the math::

    minimise    accel_wk_rms(c_s, k_s)
    subject to  travel_3sigma(c_s, k_s)   <= 0.08 m
                tyre_load_ratio(c_s, k_s) <= 1/3
                500 <= c_s <= 10000,  5e3 <= k_s <= 1e5

Constraints are normalised to ``g(x) = (value - limit) / scale <= 0`` so that
solvers see one convention; reports show the raw value and the limit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np

from workbench.figures import DesignSection, Figure

if TYPE_CHECKING:  # python-control is imported when a design is set up, not when the CLI starts
    import control

    from workbench.control.fixed_structure import FixedStructure
    from workbench.control.mpc import DiscreteModel
    from workbench.control.stationary import LinearPlant
    from workbench.models.semi_active import DamperLaw, LinearCar, RandomRide, SemiActiveDamper
    from workbench.result import ControllerRecord, Design, Result

Sense = Literal["min", "max"]

FEASIBILITY_TOL = 1e-8
"""Tolerance on the normalised constraint rows (relative to each limit): a point
is feasible when it is inside the model's domain, every ``g <= tol`` and every
``|h| <= tol``. One rule for every solver, the reports and the CLI."""


@dataclass(frozen=True)
class Domain:
    """Where a numeric parameter may lie (SI): an interval, open or closed at each end, and
    optionally integer-valued. Every value is also finite. Declared once, on the
    :class:`Parameter`; the spec loader checks fixed values, bounds and ``--set``
    values against it, and :meth:`Problem.evaluate` checks decision variables."""

    lower: float = -math.inf
    upper: float = math.inf
    lower_open: bool = False
    upper_open: bool = False
    integer: bool = False

    def contains(self, value: Any) -> Any:
        """Elementwise: is ``value`` (a float or an array) finite and inside the domain?"""
        v = np.asarray(value, dtype=float)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(v)
            ok &= (v > self.lower) if self.lower_open else (v >= self.lower)
            ok &= (v < self.upper) if self.upper_open else (v <= self.upper)
            if self.integer:
                ok &= np.floor(v) == v
        return ok if ok.ndim else bool(ok)

    def distance(self, value: Any) -> Any:
        """How far ``value`` lies outside the interval (0 inside; 1 for a non-finite value)."""
        v = np.asarray(value, dtype=float)
        with np.errstate(invalid="ignore"):
            d = np.maximum(np.maximum(self.lower - v, v - self.upper), 0.0)
        return np.where(np.isfinite(v), d, 1.0)

    def describe(self, unit: str = "") -> str:
        """The rule in words, e.g. ``> 0 kg``, ``in [0, 1)``, ``an integer >= 1``."""
        u = f" {unit}" if unit else ""
        kind = "an integer " if self.integer else ""
        lo, hi = math.isfinite(self.lower), math.isfinite(self.upper)
        if lo and hi:
            return (f"{kind}in {'(' if self.lower_open else '['}{self.lower:g}, {self.upper:g}"
                    f"{')' if self.upper_open else ']'}{u}")
        if lo:
            return f"{kind}{'>' if self.lower_open else '>='} {self.lower:g}{u}"
        if hi:
            return f"{kind}{'<' if self.upper_open else '<='} {self.upper:g}{u}"
        return "an integer" if self.integer else "a finite number"


REAL = Domain()
POSITIVE = Domain(0.0, lower_open=True)
NON_NEGATIVE = Domain(0.0)
FRACTION = Domain(0.0, 1.0)
"""[0, 1]: shares, blends, probabilities."""
SLIP = Domain(0.0, 1.0, upper_open=True)
"""[0, 1): driving slip (1 is a spinning wheel that does not move)."""
SPREAD = Domain(0.0, 1.0, upper_open=True)
"""[0, 1): a relative spread of a mass or inertia, ``m (1 ± spread)`` (the mass stays positive)."""
PADE_ORDERS = Domain(1.0, 16.0, integer=True)
"""1–16: the order of a Padé approximant of a delay (``workbench.models.spectral.PADE_MAX_ORDER``)."""
COUNT = Domain(1.0, integer=True)
OPEN_FRACTION = Domain(0.0, 1.0, lower_open=True, upper_open=True)
"""(0, 1): confidence levels, braked-free rigid-wheel slip."""
SLOPE = Domain(-math.pi / 2, math.pi / 2, lower_open=True, upper_open=True)
"""(-90°, 90°): a ground slope in radians."""
FRICTION_ANGLE = Domain(0.0, math.pi / 2, upper_open=True)
"""[0°, 90°): an angle of shearing resistance or friction in radians."""


def weight_parser(name: str) -> Callable[[Any], str]:
    """A :attr:`Parameter.parse` for a stable, proper transfer function written as text in a spec
    (``"0.8*(s + 50)/(s + 500)"``, :func:`workbench.control.weights.parse_weight`); python-control is
    imported only when a value is parsed."""
    def parse(text: Any) -> str:
        from workbench.control.weights import parse_weight

        return parse_weight(text, name)

    return parse


def names_parser(allowed: Sequence[str] | Callable[[], Sequence[str]], what: str) -> Callable[[Any], str]:
    """A :attr:`Parameter.parse` for a comma-separated list of one or more distinct names from
    ``allowed`` (``"front_travel, rear_travel"``); ``what`` names one item in the error line.
    ``allowed`` may be a function returning the names, called when a value is parsed (names kept
    in a module the family imports only when a design runs)."""
    def parse(text: Any) -> str:
        allowed_names = allowed() if callable(allowed) else allowed
        names = [n.strip() for n in str(text).split(",") if n.strip()]
        for n in names:
            if n not in allowed_names:
                raise ValueError(f"unknown {what} {n!r}; allowed: {', '.join(allowed_names)}")
        if not names or len(set(names)) != len(names):
            raise ValueError(f"needs one or more distinct {what}s; allowed: {', '.join(allowed_names)}")
        return ", ".join(names)

    return parse


@dataclass(frozen=True)
class Parameter:
    """A model parameter: SI default, pint unit string, description and domain."""

    name: str
    default: float | str
    unit: str = ""
    description: str = ""
    choices: tuple[str, ...] = ()  # non-empty for categorical parameters
    # for text parameters (a transfer function, a list of names): returns the canonical text or raises
    # ValueError saying what is wrong and what is allowed
    parse: Callable[[Any], str] | None = None
    file: bool = False  # a data file next to the spec: its path is resolved there, its content hashed
    domain: Domain = REAL  # numeric parameters: where a value, a bound or a --set value may lie

    def outside(self, value: float) -> str:
        """The rule ``value`` breaks, e.g. ``damping = -5 N*s/m must be > 0 N*s/m``: one message for
        the spec loader, ``--set`` and :meth:`Problem.evaluate`."""
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.name} = {value:g}{unit} must be {self.domain.describe(self.unit)}"


@dataclass(frozen=True)
class EngineeringLimit:
    """Where an engineer would flag an output that a spec need not bound: ``lower <= value <= upper``
    (either side optional, SI, in the output's unit), why in one line, and the published source.

    Declared on the family's :class:`Output`; a comparison's verdict warns when the best design
    lies outside it and the spec has no constraint on that output. Checked here, once: a bound is
    finite, at least one is given, ``lower < upper``, and ``why`` and ``source`` are one non-empty line.
    """

    lower: float | None = None
    upper: float | None = None
    why: str = ""
    source: str = ""

    def __post_init__(self) -> None:
        bounds = [b for b in (self.lower, self.upper) if b is not None]
        if not bounds or not all(math.isfinite(b) for b in bounds):
            raise ValueError(f"an engineering limit needs a finite lower or upper bound, got lower = "
                             f"{self.lower}, upper = {self.upper}")
        if self.lower is not None and self.upper is not None and not self.lower < self.upper:
            raise ValueError(f"an engineering limit needs lower < upper, got lower = {self.lower:g}, "
                             f"upper = {self.upper:g}")
        for name in ("why", "source"):
            text = getattr(self, name)
            if not text.strip() or "\n" in text:
                raise ValueError(f"an engineering limit's {name} must be one non-empty line")

    def crossed(self, value: float | None) -> Literal["below", "above"] | None:
        """``"below"`` or ``"above"`` the limit, None inside it (or for an undefined value)."""
        if value is None or not math.isfinite(value):
            return None
        if self.lower is not None and value < self.lower:
            return "below"
        return "above" if self.upper is not None and value > self.upper else None


#: Ride: a body (heave, pitch) natural frequency of road and off-road vehicles.
RIDE_FREQUENCY_LIMIT = EngineeringLimit(
    0.8, 2.0, "below 0.8 Hz the body floats toward the 0.1–0.5 Hz band of motion sickness; above 2 Hz the "
              "ride is harsh, nearing the 4–8 Hz band of greatest sensitivity to vertical vibration",
    "Gillespie (1992), Fundamentals of Vehicle Dynamics, ch. 5; ISO 2631-1:1997")
#: Ride: the static spring deflection under the sprung weight, ``g / (2π f)²`` of the body frequency f.
STATIC_DEFLECTION_LIMIT = EngineeringLimit(
    upper=0.5, why="a body frequency of (1/2π)√(g/0.5 m) = 0.70 Hz, below the 1–1.5 Hz of road vehicles, and "
                   "no room to package the spring",
    source="Gillespie (1992), Fundamentals of Vehicle Dynamics, ch. 5")
#: Road holding: the RMS dynamic tyre load over the static wheel load.
TYRE_LOAD_RATIO_LIMIT = EngineeringLimit(
    upper=1.0, why="an RMS dynamic tyre load above the static load: a Gaussian load leaves the ground "
                   "Φ(−1) = 16 % of the time",
    source="Mitschke & Wallentowitz (2014), Dynamik der Kraftfahrzeuge, 5th ed., Springer, road holding")
#: Tractors: the share of the weight left on the front (steered) axle under drawbar load.
STEERING_LOAD_LIMIT = EngineeringLimit(
    lower=0.2, why="with less than 20 % of the weight on the front axle the tractor loses steering control "
                   "(and nears the front lifting: rearward overturn)",
    source="the implement and tractor makers' ballasting rule, front-axle load at least 20 % of the "
           "tractor's weight (e.g. Sulky, Cultiline VR owner's manual, start-up)")


@dataclass(frozen=True)
class Output:
    """A named model output (objective or constraint candidate), and optionally the engineering
    limit (:class:`EngineeringLimit`) a verdict flags it by when the spec leaves it unbounded."""

    name: str
    unit: str = ""
    description: str = ""
    per_design: bool = False  # computed once per finished design (Family.finish), not per candidate
    limit: EngineeringLimit | None = None


@dataclass(frozen=True)
class Variable:
    name: str
    lower: float
    upper: float
    unit: str = ""
    description: str = ""
    baseline: float | None = None  # the design we compare against (e.g. a stock damper)


@dataclass(frozen=True)
class Objective:
    name: str
    sense: Sense = "min"
    unit: str = ""
    description: str = ""

    @property
    def sign(self) -> float:
        """+1 for minimise, -1 for maximise: solvers minimise ``sign * value``."""
        return 1.0 if self.sense == "min" else -1.0


@dataclass(frozen=True)
class Constraint:
    """``lower <= output <= upper`` (either side optional) or ``output == equal``."""

    name: str
    upper: float | None = None
    lower: float | None = None
    equal: float | None = None
    unit: str = ""
    description: str = ""

    def rows(self) -> list[tuple[str, float, float]]:
        """(kind, limit, sign) rows: g = sign * (value - limit) / scale."""
        rows = []
        if self.equal is not None:
            rows.append(("==", self.equal, 1.0))
        if self.upper is not None:
            rows.append(("<=", self.upper, 1.0))
        if self.lower is not None:
            rows.append((">=", self.lower, -1.0))
        return rows


class DomainCheck:
    """Per point: how far outside the model's domain it is, and the first reason why.

    Families build one in :meth:`Family.domain`, state what must hold, and
    return :meth:`result`::

        check = DomainCheck(values, n)
        check.require(sinkage < radius, sinkage - radius, "the wheel sinks below its axle")
        return check.result()
    """

    def __init__(self, values: Mapping[str, Any], n: int):
        self.values, self.n = values, n
        self.violation = np.zeros(n)
        self.reasons: list[str | None] = [None] * n

    def array(self, name: str) -> np.ndarray:
        """Parameter ``name`` as an ``(n,)`` float array."""
        return np.broadcast_to(np.asarray(self.values[name], dtype=float), (self.n,))

    def require(self, ok: Any, amount: Any, message: str | Callable[[int], str]) -> None:
        """Where ``ok`` fails (NaN counts as failing), add ``|amount|`` (capped) and the reason."""
        bad = ~np.broadcast_to(np.asarray(ok, dtype=bool), (self.n,))
        if not bad.any():
            return
        with np.errstate(all="ignore"):
            size = np.minimum(np.nan_to_num(np.abs(np.asarray(amount, dtype=float)), nan=1.0,
                                            posinf=1.0), 1e6) + 1e-3
        self.violation = self.violation + np.where(bad, size, 0.0)
        for i in np.flatnonzero(bad):
            self.reasons[i] = self.reasons[i] or (message(i) if callable(message) else message)

    def result(self) -> tuple[np.ndarray, list[str | None]]:
        return self.violation, self.reasons


class Family:
    """A physics model exposed as a problem family.

    Subclasses set ``name``, ``description``, ``parameters`` and ``outputs`` and
    implement :meth:`model`. ``model`` receives a mapping of parameter name to
    value — NumPy arrays of shape ``(n,)`` for decision variables and floats
    (or strings for categorical parameters) for fixed ones, or CasADi symbols —
    and returns a mapping of output name to value of the same kind. It must be
    written with ``workbench.models.backend`` functions so both kinds work.
    """

    name: ClassVar[str]
    description: ClassVar[str]
    equations: ClassVar[str] = ""  # book equation numbers the model implements
    variables_optional: ClassVar[bool] = False  # True: a spec may have none (designs by synthesis)
    parameters: ClassVar[tuple[Parameter, ...]]
    outputs: ClassVar[tuple[Output, ...]]

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        raise NotImplementedError

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        """Domain violation (>= 0, 0 inside) and a reason per point (NumPy only).

        ``values`` is the same mapping :meth:`model` gets, for ``n`` points, and
        ``outputs`` what :meth:`model` returned for them (``(n,)`` arrays, NaN
        where the model broke down), so a check on a model quantity needs no
        second model evaluation.
        The default accepts every point. Families whose models have a domain
        (positive stiffness, sinkage below the wheel radius, ...) override it,
        usually with a :class:`DomainCheck`.
        """
        return np.zeros(n), [None] * n

    def figures(self, problem: Problem, x_best: Mapping[str, float]) -> list[Figure]:
        """Family-specific report figures at the design ``x_best``, as data
        (:data:`workbench.figures.Figure`: plots, tables): the report draws them."""
        return []

    def validate(self, parameters: Mapping[str, Any], variables: Sequence[str]) -> None:
        """Refuse a combination of parameters and decision variables the model cannot take
        (raise ``ValueError`` saying what is wrong); single values are checked by the spec loader."""

    def design_section(self, problem: Problem, results: Any) -> DesignSection | None:
        """A report section comparing the runs' designs (:class:`workbench.figures.DesignSection`:
        an introduction, a table of one row per design, figures as data). None: the family has
        no such section.
        """
        return None

    def finish(self, problem: Problem, result: Any) -> Any:
        """Complete a finished run's Result (a control family adds its controller and design metrics)."""
        return result

    @classmethod
    def parameter(cls, name: str) -> Parameter:
        return {p.name: p for p in cls.parameters}[name]

    @classmethod
    def output(cls, name: str) -> Output:
        return {o.name: o for o in cls.outputs}[name]


@dataclass(frozen=True, eq=False)
class SemiActiveModel:
    """What a family declares for semi-active damper designs (:meth:`ControlSetup.semi_active_model`).

    Attributes
    ----------
    car
        The car without its semi-active dampers (:class:`workbench.models.semi_active.LinearCar`: their
        corners undamped), on the road inputs the family drives it with.
    damping
        The family's passive damping at each corner (N·s/m): the ``passive`` law's coefficient and the
        damper range a design preset leaves unset.
    optimal_plant
        The car's stochastic model for the clipped-optimal law (a
        :class:`workbench.control.stationary.LinearPlant`): its first states are the car's (or, with
        ``plant_states``, ``T x`` of the car's state ``x``), any further states model the road (e.g. a
        delay); its controls the corner forces (the whole damper force), its named outputs those a
        preset's ``output_weights`` weight.
    delays
        Delay of each road input of ``car`` behind the first wheel on its track (s): a step ``dt`` of the
        simulation must divide every one.
    tracks
        The track of each road input: 0 (left, or the only one) or 1 (right); default all 0, one track
        (every input the same profile at its delay). With two, the tracks are synthesised ``track_width``
        (m) apart with the left/right ``coherence`` (:func:`workbench.models.road_tracks.coherency`).
    plant_states
        ``T`` (``(m, car.n_states)``): the optimal plant's first ``m`` states are ``T x`` (e.g. reduced
        coordinates of a car with a mode no force reaches); None: ``T = I``. The clipped-optimal law's gain
        on the car is the LQR gain on those ``m`` states times ``T``.
    """

    car: LinearCar
    damping: tuple[float, ...]
    optimal_plant: LinearPlant
    delays: tuple[float, ...]
    tracks: tuple[int, ...] = ()
    track_width: float | None = None
    coherence: str = "isotropic"
    plant_states: np.ndarray | None = None

    def __post_init__(self) -> None:
        from workbench.models.semi_active import check_tracks

        k, n = len(self.car.corners), self.car.n_states
        object.__setattr__(self, "damping", tuple(float(c) for c in self.damping))
        object.__setattr__(self, "delays", tuple(float(d) for d in self.delays))
        tracks = check_tracks(self.tracks or (0,) * self.car.n_road, self.car.n_road, self.track_width)
        object.__setattr__(self, "tracks", tracks)
        T = np.eye(n) if self.plant_states is None else np.asarray(self.plant_states, dtype=float)
        object.__setattr__(self, "plant_states", T)
        if (len(self.damping), len(self.delays)) != (k, self.car.n_road) or \
                self.optimal_plant.Bu.shape[1] != k or T.ndim != 2 or T.shape[1] != n or \
                self.optimal_plant.n_states < T.shape[0]:
            raise ValueError(f"a semi-active model of {k} corners and {self.car.n_road} road inputs needs "
                             "one damping per corner, one delay per road input and a plant with the car's "
                             "states (or plant_states of them) first and one control per corner")

    def random_ride(self, laws: Sequence[DamperLaw], dampers: Sequence[SemiActiveDamper],
                    **options: Any) -> RandomRide:
        """:func:`workbench.models.semi_active.random_ride_car` of the car on the model's roads (its
        delays, tracks, track width and coherence); ``options`` are the rest of its keywords."""
        from workbench.models.semi_active import random_ride_car

        return random_ride_car(self.car, laws, dampers, delays=self.delays, tracks=self.tracks,
                               track_width=self.track_width, coherence=self.coherence, **options)


@dataclass(frozen=True, kw_only=True)
class ControlSetup:
    """What a controller design of a control problem needs, declared by its family.

    A design solver reads only these fields, so it knows no vehicle: H∞ calls
    ``hinf_synthesis(setup.plant, setup.nmeas, setup.ncon)`` on whatever family it
    is given. Families subclass it (keyword-only fields) to keep what their own
    metrics need.

    Attributes
    ----------
    plant
        The generalised plant ``P`` (python-control): inputs (exogenous ``w``, then
        controls ``u``), outputs (performance ``z``, then measurements ``y``).
    nmeas, ncon
        Number of measurements ``y`` (the last outputs) and controls ``u`` (the last inputs).
    measurements, controls
        Names of ``y`` (the controller's inputs) and of ``u`` (its outputs).
    design_values
        The family's design parameters (:attr:`ControlFamily.design_parameters`) in effect:
        the spec's values, or those a design preset set.
    hinf_output
        The family output that measures ``‖F_l(P, K)‖∞`` at the spec's design values, if any.
    mpc_preview
        Whether the family measures an MPC that previews its disturbance ahead; if not, the ``mpc``
        precheck refuses ``preview = true``.
    """

    plant: control.StateSpace
    nmeas: int
    ncon: int
    measurements: tuple[str, ...]
    controls: tuple[str, ...]
    design_values: Mapping[str, Any] = field(default_factory=dict)
    hinf_output: str | None = None
    mpc_preview: bool = True

    def __post_init__(self) -> None:
        if (len(self.measurements), len(self.controls)) != (self.nmeas, self.ncon):
            raise ValueError(f"a control setup with nmeas = {self.nmeas}, ncon = {self.ncon} names "
                             f"{len(self.measurements)} measurements and {len(self.controls)} controls")

    def zero_controller(self) -> control.StateSpace:
        """``u = 0``: the static ``ncon × nmeas`` zero gain (the passive design)."""
        import control

        return control.ss([], [], [], np.zeros((self.ncon, self.nmeas)), inputs=list(self.measurements),
                          outputs=list(self.controls))

    def controller_record(self, controller: control.LTI) -> ControllerRecord:
        """``controller`` (``y → u``) as a :class:`workbench.result.ControllerRecord` named by this setup."""
        from workbench.result import ControllerRecord

        return ControllerRecord.from_system(controller, self.measurements, self.controls)

    def uncertain_plant(self) -> Any:
        """The plant with its uncertainty pulled out (a :class:`workbench.control.uncertainty.UncertainPlant`
        for μ analysis and D–K synthesis), or ``None`` for a family that models no uncertainty."""
        return None

    def stochastic_plant(self) -> LinearPlant | None:
        """The white-noise-driven plant the LQG cost is defined on, or ``None`` if the family offers none.

        A :class:`workbench.control.stationary.LinearPlant` with named performance
        outputs (a preset's ``output_weights`` name them), measurements
        :attr:`measurements` with their sensor noise and controls :attr:`controls`.
        """
        return None

    def mpc_model(self, dt: float) -> DiscreteModel | None:
        """The full-state prediction model at the interval ``dt`` (s), or ``None`` if the family offers none.

        A :class:`workbench.control.mpc.DiscreteModel` with named outputs in SI (a
        preset's weights and constraints name them), one input per control of
        :attr:`controls` (in the units of the family's controllers' outputs) and the
        measured disturbance an MPC may preview (``E0``, ``E1``, ``F``). A family
        that offers it measures the MPC in its ``finish`` (``Design.mpc``).
        """
        return None

    def semi_active_model(self) -> SemiActiveModel | None:
        """The car a semi-active damper design runs on (:class:`SemiActiveModel`), or ``None`` if the
        family offers none. A family that offers it measures the design in its ``finish``
        (``Design.semi_active``, :meth:`ControlFamily.measure_semi_active`)."""
        return None


class ControlFamily(Family):
    """A family whose problems also take controller designs (H∞, μ, LQG, MPC, fixed structure).

    Design solvers (``kind = "design"`` in the solver registry) accept only
    problems of such a family. :meth:`setup` gives them what a design needs (the
    generalised plant, the measurements and controls, the uncertainty) as a
    :class:`ControlSetup`; :meth:`finish` measures every finished run's controller
    with the family's per-design metrics; :meth:`design_section` puts the designs
    side by side. :attr:`design_parameters` names the parameters a design preset
    may set for its own design (the weights' blend ``beta`` of the active
    suspension): the preset chooses the design, the spec's value still judges it.
    """

    design_parameters: ClassVar[tuple[str, ...]] = ()
    stability_output: ClassVar[str] = "spectral_abscissa"
    """The output that is negative exactly when a design's closed loop is stable (the largest real
    part of its poles)."""

    def judge_design(self, problem: Problem, result: Result) -> None:
        """Objectives, constraints and status of a design run (no decision variables) from its outputs:
        infeasible when the loop is unstable, an objective or constraint is undefined for the design, or a
        constraint is violated. A design's own history (γ, μ per iteration) that measures something else
        than the spec's first objective moves to ``Design.own_history``."""
        out = result.outputs
        abscissa = out.get(self.stability_output)
        if abscissa is not None and abscissa >= 0:
            result.status = "infeasible"
            result.message = f"closed loop unstable (pole with real part {abscissa:.4g} 1/s)"
            return
        undefined = [n for n in [o.name for o in problem.objectives] + [c.name for c in problem.constraints]
                     if out.get(n) is None or not math.isfinite(out[n])]
        if undefined:
            result.status = "infeasible"
            result.message = f"{', '.join(undefined)} not defined for this design"
            return
        if problem.n_obj and result.design is not None and \
                result.design.history_of != problem.objectives[0].name:
            result.design = replace(result.design, own_history=tuple(map(tuple, result.history)))
            result.history = []
        result.objectives = {o.name: float(out[o.name]) for o in problem.objectives}
        result.constraints = problem.constraint_report(out)
        ineq, eq = problem.normalised_rows(out)
        violated = [c.name for c, g in ineq if g > FEASIBILITY_TOL]
        violated += [c.name for c, h in eq if abs(h) > FEASIBILITY_TOL]
        if violated:
            result.status = "infeasible"
            result.message = "violates " + ", ".join(violated)

    @staticmethod
    def best_designs(problem: Problem, results: Sequence[Result]) -> dict[str, Result]:
        """Each solver's best usable run (by the spec's first objective), in the order solvers first
        appear: the designs a family's :meth:`design_section` puts side by side."""
        def value(r: Result) -> float:  # smaller is better
            return float(problem.sign[0] * r.objectives[problem.objectives[0].name]) if problem.n_obj else 0.0

        best: dict[str, Result] = {}
        for r in results:
            if r.ok and r.outputs and (r.solver not in best or value(r) < value(best[r.solver])):
                best[r.solver] = r
        return best

    def setup(self, problem: Problem, design: Mapping[str, Any] | None = None) -> ControlSetup:
        """What a design of this problem needs, with the design parameters ``design`` (a preset's;
        the spec's values by default): :meth:`design_values`."""
        raise NotImplementedError

    @staticmethod
    def structure(values: Mapping[str, Any]) -> FixedStructure:
        """The fixed-structure controller whose gains the spec's decision variables are (a family that
        tunes no gains leaves this out)."""
        raise NotImplementedError

    @staticmethod
    def gains(values: Mapping[str, Any], structure: FixedStructure) -> Any:
        """The gain vector of ``structure`` in the controller's units, NumPy ``(n, g)`` or CasADi."""
        raise NotImplementedError

    def controller(self, problem: Problem, x: Mapping[str, float]) -> control.StateSpace:
        """The fixed-structure controller at the decision variables ``x``."""
        values = {**problem.parameters, **{k: np.array([v]) for k, v in x.items()}}
        structure = self.structure(values)
        return structure.controller(self.gains(values, structure)[0])

    def measure_controller(self, setup: ControlSetup, design: Design) -> tuple[dict[str, Any], Design]:
        """The per-design outputs of an LTI design (``design.controller``) and the design with what the
        report draws of it (μ curves, responses)."""
        raise NotImplementedError

    def measure_mpc(self, setup: ControlSetup, design: Design, seed: int) -> tuple[dict[str, Any], Design]:
        """The outputs of an MPC design (``design.mpc``), measured by simulation, and the design with its
        responses; ``ValueError`` (one line) for an MPC this family cannot run. Only a family whose setup
        offers :meth:`ControlSetup.mpc_model` needs it."""
        raise ValueError(f"{self.name} measures no MPC designs")

    def measure_semi_active(self, setup: ControlSetup, design: Design) -> tuple[dict[str, Any], Design]:
        """The outputs of a semi-active design (``design.semi_active``), measured by simulation on the
        design's seeds, and the design with its responses; ``ValueError`` (one line) for a design this
        family cannot run. Only a family whose setup offers :meth:`ControlSetup.semi_active_model`
        needs it."""
        raise ValueError(f"{self.name} measures no semi-active designs")

    def finish(self, problem: Problem, result: Result) -> Result:
        """Measure a finished run's controller — synthesised by a design solver, or the fixed structure
        at the tuned gains — with the per-design metrics; a design run (no decision variables) also gets
        its objectives, constraints and status (:meth:`judge_design`). Non-finite outputs become None."""
        from workbench.result import Design, strict

        if result.status == "failed":
            return result
        setup = self.setup(problem)
        if result.design is None and result.x:
            tuned = self.controller(problem, result.x)
            result.design = Design("fixed_structure", setup.controller_record(tuned))
        if result.design is not None and result.design.controller is not None:
            metrics, result.design = self.measure_controller(setup, result.design)
            result.outputs = {**metrics, **result.outputs} if result.x else metrics
        elif result.design is not None and (result.design.mpc is not None
                                            or result.design.semi_active is not None):
            try:
                if result.design.mpc is not None:
                    result.outputs, result.design = self.measure_mpc(setup, result.design, result.seed)
                else:
                    result.outputs, result.design = self.measure_semi_active(setup, result.design)
            except ValueError as exc:
                result.status, result.message = "failed", str(exc)
                return result
        if not result.x:
            self.judge_design(problem, result)
        result.outputs = strict(result.outputs)
        return result

    def design_values(self, problem: Problem, design: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The spec's values of :attr:`design_parameters`, overridden by ``design``.

        Raises ``ValueError`` (one line) for a name that is not a design parameter of this family or
        a value outside the parameter's domain.
        """
        values = {name: problem.parameters[name] for name in self.design_parameters}
        for name, value in (design or {}).items():
            if name not in self.design_parameters:
                raise ValueError(f"{name!r} is not a design parameter of {self.name}; allowed: "
                                 + (", ".join(self.design_parameters) or "none"))
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"design parameter {name} = {value!r} must be a number")
            parameter = self.parameter(name)
            if not parameter.domain.contains(value):
                raise ValueError(f"design parameter {parameter.outside(float(value))}")
            values[name] = float(value)
        return values


class EstimatorFamily(Family):
    """A family whose problems are parameter estimations (estimator solvers accept only these)."""

    def estimate(self, problem: Problem) -> Any:
        """The estimate with its uncertainty, as the family's own typed record."""
        raise NotImplementedError


@dataclass
class Evaluation:
    """Objectives, constraints and outputs at ``n`` points.

    ``F`` holds raw objective values ``(n, n_obj)`` (not sign-flipped);
    ``G`` is ``(n, n_ineq)`` with ``G <= 0`` feasible; ``H`` is ``(n, n_eq)``
    with ``H == 0`` feasible; ``domain`` is ``(n,)``, 0 inside the model's
    domain; ``reasons`` says why a point is outside it.
    """

    F: np.ndarray
    G: np.ndarray
    H: np.ndarray
    outputs: dict[str, np.ndarray]
    domain: np.ndarray
    reasons: list[str | None]

    def violation(self, tol: float = FEASIBILITY_TOL) -> np.ndarray:
        """Constraint violation per point beyond ``tol`` (0 for feasible points)."""
        cv = self.domain.astype(float).copy()
        if self.G.shape[1]:
            cv += np.maximum(self.G - tol, 0.0).sum(axis=1)
        if self.H.shape[1]:
            cv += np.maximum(np.abs(self.H) - tol, 0.0).sum(axis=1)
        return cv

    @property
    def feasible(self) -> np.ndarray:
        return self.violation() <= 0.0


@dataclass
class Symbolic:
    """CasADi form of a problem: functions of the variable vector ``x``."""

    x: Any  # casadi.MX column (n_var)
    f: Any  # objective values (n_obj), raw
    g: Any  # inequality rows (n_ineq), <= 0
    h: Any  # equality rows (n_eq), == 0
    outputs: dict[str, Any]


@dataclass
class Problem:
    """An optimisation problem over a family (see module docstring)."""

    name: str
    family: Family
    parameters: dict[str, float | str]
    variables: list[Variable]
    objectives: list[Objective]
    constraints: list[Constraint] = field(default_factory=list)
    title: str = ""
    spec_sha256: str = ""

    # ----------------------------------------------------------------- shape
    @property
    def n_var(self) -> int:
        return len(self.variables)

    @property
    def n_obj(self) -> int:
        return len(self.objectives)

    @property
    def lower(self) -> np.ndarray:
        return np.array([v.lower for v in self.variables], dtype=float)

    @property
    def upper(self) -> np.ndarray:
        return np.array([v.upper for v in self.variables], dtype=float)

    @property
    def sign(self) -> np.ndarray:
        return np.array([o.sign for o in self.objectives])

    @property
    def variable_names(self) -> list[str]:
        return [v.name for v in self.variables]

    def constraint_rows(self) -> tuple[list[tuple[Constraint, str, float, float]], ...]:
        """(inequality rows, equality rows) as (constraint, kind, limit, sign)."""
        ineq, eq = [], []
        for c in self.constraints:
            for kind, limit, sign in c.rows():
                (eq if kind == "==" else ineq).append((c, kind, limit, sign))
        return ineq, eq

    @staticmethod
    def _scale(limit: float) -> float:
        return max(abs(limit), 1e-12) if limit != 0 else 1.0

    def normalised_rows(self, outputs: Mapping[str, Any]) -> tuple[list[tuple[Constraint, Any]], ...]:
        """(inequality rows ``g <= 0``, equality rows ``h = 0``) as (constraint, normalised value),
        for outputs that are NumPy arrays, floats or CasADi expressions."""
        ineq, eq = self.constraint_rows()
        return ([(c, s * (outputs[c.name] - lim) / self._scale(lim)) for c, _, lim, s in ineq],
                [(c, (outputs[c.name] - lim) / self._scale(lim)) for c, _, lim, _ in eq])

    # ------------------------------------------------------------- evaluate
    def values(self, X: np.ndarray) -> dict[str, Any]:
        """Parameter mapping for a population ``X`` of shape ``(n, n_var)``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        vals: dict[str, Any] = dict(self.parameters)
        for j, v in enumerate(self.variables):
            vals[v.name] = X[:, j]
        return vals

    def evaluate(self, X: np.ndarray) -> Evaluation:
        """Vectorised evaluation of a population ``X`` of shape ``(n, n_var)``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        n = X.shape[0]
        vals = self.values(X)
        with np.errstate(all="ignore"):
            out = self.family.model(vals)
        out = {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for k, v in out.items()}
        declared, why = self.declared_domain(X)
        domain, reasons = self.family.domain(vals, n, out)
        domain = declared + domain
        reasons = [a or b for a, b in zip(why, reasons, strict=True)]
        bad = ~np.all(np.isfinite(np.column_stack(list(out.values()))), axis=1) & (domain <= 0)
        if bad.any():  # never a silent NaN: a non-finite output is a domain failure
            domain = domain + bad
            reasons = [(r or "model output is not finite") if b else r
                       for r, b in zip(reasons, bad, strict=True)]
        F = np.column_stack([out[o.name] for o in self.objectives]) if self.objectives else np.zeros((n, 0))
        ineq, eq = self.normalised_rows(out)
        G = np.column_stack([v for _, v in ineq]) if ineq else np.zeros((n, 0))
        H = np.column_stack([v for _, v in eq]) if eq else np.zeros((n, 0))
        outside = domain > 0
        if outside.any():  # keep solvers away from garbage: finite, dominated values
            F = np.where(outside[:, None], np.where(self.sign > 0, 1e300, -1e300), F)
            G = np.where(outside[:, None], np.nan_to_num(G, nan=1e300, posinf=1e300, neginf=1e300), G)
            H = np.where(outside[:, None], np.nan_to_num(H, nan=1e300, posinf=1e300, neginf=1e300), H)
        return Evaluation(F=F, G=G, H=H, outputs=out, domain=domain, reasons=reasons)

    def declared_domain(self, X: np.ndarray) -> tuple[np.ndarray, list[str | None]]:
        """Per point of ``X``: how far its parameters (variables and fixed numbers) lie outside
        their declared :class:`Domain` (0 inside), and the first reason why."""
        n = X.shape[0]
        check = DomainCheck({}, n)
        for p, column in self._declared:
            x = X[:, column] if column is not None else float(self.parameters[p.name])
            ok = p.domain.contains(x)
            if not np.all(ok):  # the distance and the reasons only where something is outside
                x = np.broadcast_to(x, (n,))
                check.require(ok, p.domain.distance(x), lambda i, p=p, x=x: p.outside(x[i]))
        return check.result()

    @cached_property
    def _declared(self) -> list[tuple[Parameter, int | None]]:
        """The numeric parameters: (parameter, its column of ``X``, or None when it is fixed)."""
        columns = {v.name: j for j, v in enumerate(self.variables)}
        return [(p, columns.get(p.name)) for p in self.family.parameters
                if not p.choices and p.parse is None and (p.name in columns or p.name in self.parameters)]

    def evaluate_point(self, x: Mapping[str, float]) -> Evaluation:
        """Evaluate one point given as name -> value (SI)."""
        return self.evaluate(np.array([[x[v.name] for v in self.variables]]))

    def as_dict(self, x: np.ndarray) -> dict[str, float]:
        return {v.name: float(xi) for v, xi in zip(self.variables, np.ravel(x), strict=True)}

    # ------------------------------------------------------------- symbolic
    def symbolic(self) -> Symbolic:
        """CasADi form with exact derivatives (same model code as :meth:`evaluate`).

        Built once per Problem (a gradient solver and the KKT certificate of the same
        run share it); CasADi expressions are immutable, so sharing is safe."""
        return self._symbolic

    @cached_property
    def _symbolic(self) -> Symbolic:
        import casadi as ca

        x = ca.MX.sym("x", self.n_var)
        vals: dict[str, Any] = dict(self.parameters)
        for j, v in enumerate(self.variables):
            vals[v.name] = x[j]
        out = self.family.model(vals)
        f = ca.vertcat(*[out[o.name] for o in self.objectives])
        ineq, eq = self.normalised_rows(out)
        g = ca.vertcat(*[v for _, v in ineq])
        h = ca.vertcat(*[v for _, v in eq])
        return Symbolic(x=x, f=f, g=g, h=h, outputs=out)

    # -------------------------------------------------------------- helpers
    def with_objectives(self, objectives: list[Objective], extra: list[Constraint] = ()) -> Problem:
        """A copy with other objectives and extra constraints (ε-constraint sweeps)."""
        return Problem(self.name, self.family, self.parameters, self.variables, objectives,
                       [*self.constraints, *extra], self.title, self.spec_sha256)

    def baseline(self) -> dict[str, float] | None:
        """The baseline design, if every variable names one."""
        if self.variables and all(v.baseline is not None for v in self.variables):
            return {v.name: float(v.baseline) for v in self.variables}
        return None

    def constraint_report(self, outputs: Mapping[str, float],
                          rtol: float = 1e-3) -> dict[str, dict[str, Any]]:
        """Each constraint's value among ``outputs``, its limits and whether it is active."""
        report = {}
        for c in self.constraints:
            value = float(outputs[c.name])
            limits = [lim for _, lim, _ in c.rows()]
            active = any(abs(value - lim) <= rtol * self._scale(lim) for lim in limits)
            report[c.name] = {"value": value, "lower": c.lower, "upper": c.upper,
                              "equal": c.equal, "unit": c.unit, "active": bool(active)}
        return report

