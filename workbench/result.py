"""Result: what one solver run on one problem with one seed produced.

The JSON form (``Result.to_json``) is the ``result.json`` users read and the row
the store keeps; ``docs/results.md`` documents every field.
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

if TYPE_CHECKING:  # python-control is imported when a controller is rebuilt, not when a result loads
    import control

    from workbench.control.mpc import MpcDesign

Status = Literal["optimal", "acceptable", "feasible", "infeasible", "failed", "budget"]
#: Every status, best first. ``acceptable``: a gradient solver stopped at its looser "acceptable"
#: tolerances (IPOPT's ``Solved_To_Acceptable_Level``): a feasible point, not certified optimal.
STATUSES: tuple[str, ...] = ("optimal", "acceptable", "feasible", "infeasible", "failed", "budget")
#: Statuses of a run that produced a feasible point (see :attr:`Result.ok`).
FEASIBLE_STATUSES: tuple[str, ...] = ("optimal", "acceptable", "feasible", "budget")
#: IPOPT's return status for an exit at its acceptable tolerances: the run's status is ``acceptable``.
IPOPT_ACCEPTABLE = "Solved_To_Acceptable_Level"

#: Version of the stored JSON form. 2: controller designs as a typed :class:`Design` (format 1 kept a
#: ``controller`` field and certificate keys). A store records the format it holds (``store.Store``).
RESULT_FORMAT = 2


def strict(data: Any) -> Any:
    """``data`` with every non-finite float (NaN, ±inf) replaced by None, at any depth.

    JSON has no NaN or Infinity; an undefined value is ``null`` and the run's
    ``message`` (or the field's own reason) says why."""
    if isinstance(data, float | np.floating):
        return float(data) if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: strict(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [strict(v) for v in data]
    if isinstance(data, np.ndarray):
        return strict(data.tolist())
    return data


def html_table(caption: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A compact HTML table for a notebook (``_repr_html_``): text escaped, floats to 6 significant
    digits, None and non-finite values as an em dash; no script, no external style."""
    def cell(value: Any) -> str:
        if value is None or (isinstance(value, float) and not math.isfinite(value)):
            return "—"
        return html.escape(f"{value:.6g}" if isinstance(value, float) else str(value))

    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>" for row in rows)
    return (f'<table style="font-size:smaller"><caption style="text-align:left">{html.escape(caption)}'
            f"</caption><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")


#: Front points a notebook table shows of a multi-objective run before it says how many more there are.
FRONT_ROWS_SHOWN = 10


def _array(values: Any, what: str, ndim: int) -> np.ndarray:
    """``values`` as a read-only float array of ``ndim`` dimensions (None read back from JSON is NaN)."""
    array = np.array(values, dtype=float)
    if array.ndim != ndim:
        raise ValueError(f"{what} must have {ndim} dimension(s), got shape {array.shape}")
    array.setflags(write=False)
    return array


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))


@dataclass(frozen=True, eq=False)
class ControllerRecord:
    """An LTI controller ``u = K y`` as state-space matrices, named by its inputs and outputs.

    ``A`` is ``(n, n)``, ``B`` ``(n, len(inputs))``, ``C`` ``(len(outputs), n)`` and ``D``
    ``(len(outputs), len(inputs))``; ``n = 0`` is a static gain.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        n, m, p = math.isqrt(np.asarray(self.A, dtype=float).size), len(self.inputs), len(self.outputs)
        shapes = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
        for name, shape in shapes.items():
            matrix = np.asarray(getattr(self, name), dtype=float)
            if matrix.size != shape[0] * shape[1]:
                raise ValueError(f"controller {name} has {matrix.size} entries; a {n}-state controller "
                                 f"with {m} inputs and {p} outputs needs {shape[0]}x{shape[1]}")
            matrix = matrix.reshape(shape)
            if not np.all(np.isfinite(matrix)):
                raise ValueError(f"controller {name} has a non-finite entry; allowed: finite numbers")
            matrix.setflags(write=False)
            object.__setattr__(self, name, matrix)

    @property
    def order(self) -> int:
        """Number of states ``n``."""
        return int(self.A.shape[0])

    @classmethod
    def from_system(cls, system: control.LTI, inputs: Sequence[str],
                    outputs: Sequence[str]) -> ControllerRecord:
        """The record of a python-control system with ``len(inputs)`` inputs and ``len(outputs)`` outputs."""
        import control

        k = control.ss(system)
        if (k.ninputs, k.noutputs) != (len(inputs), len(outputs)):
            raise ValueError(f"the controller has {k.ninputs} inputs and {k.noutputs} outputs; expected "
                             f"{len(inputs)} ({', '.join(inputs)}) and {len(outputs)} ({', '.join(outputs)})")
        return cls(*(np.array(m, dtype=float) for m in (k.A, k.B, k.C, k.D)), tuple(inputs), tuple(outputs))

    def system(self) -> control.StateSpace:
        """The controller as a python-control system, inputs and outputs named."""
        import control

        names = {"inputs": list(self.inputs), "outputs": list(self.outputs)}
        if self.order == 0:
            return control.ss([], [], [], self.D, **names)
        return control.ss(self.A, self.B, self.C, self.D, **names)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, ControllerRecord)
                and (self.inputs, self.outputs) == (other.inputs, other.outputs)
                and all(_same(getattr(self, m), getattr(other, m)) for m in "ABCD"))

    __hash__ = None  # type: ignore[assignment]

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ControllerRecord:
        return cls(data["A"], data["B"], data["C"], data["D"], tuple(data["inputs"]), tuple(data["outputs"]))


@dataclass(frozen=True)
class VerifiedNorm:
    """The closed-loop norm a design claims (``"hinf"`` or ``"h2"``, on its own design weights) and
    how it was verified, independently of the synthesis."""

    norm: Literal["hinf", "h2"]
    value: float
    verified_by: str

    def __post_init__(self) -> None:
        if self.norm not in ("hinf", "h2"):
            raise ValueError(f"norm {self.norm!r} is not allowed; allowed: hinf, h2")


@dataclass(frozen=True, eq=False)
class SampledResponse:
    """A response sampled at times ``t`` (s): signal name to a 1-D array as long as ``t`` (SI)."""

    t: np.ndarray
    signals: Mapping[str, np.ndarray]

    def __post_init__(self) -> None:
        t = _array(self.t, "a response's t", 1)
        signals = {name: _array(v, f"signal {name!r}", 1) for name, v in self.signals.items()}
        for name, v in signals.items():
            if v.shape != t.shape:
                raise ValueError(f"signal {name!r} has {v.size} samples; t has {t.size}")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "signals", signals)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, SampledResponse) and _same(self.t, other.t)
                and self.signals.keys() == other.signals.keys()
                and all(_same(v, other.signals[k]) for k, v in self.signals.items()))

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True, eq=False)
class MuCurve:
    """μ over frequency ``omega`` (rad/s): upper bounds for robust stability and robust performance, and
    their lower bounds where they were computed (None otherwise; results stored before lower bounds were
    kept have none)."""

    omega: np.ndarray
    rs_upper: np.ndarray
    rp_upper: np.ndarray
    rs_lower: np.ndarray | None = None
    rp_lower: np.ndarray | None = None

    _FIELDS = ("omega", "rs_upper", "rp_upper", "rs_lower", "rp_lower")

    def __post_init__(self) -> None:
        for name in self._FIELDS:
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _array(getattr(self, name), f"μ curve {name}", 1))
        if any(getattr(self, n) is not None and getattr(self, n).shape != self.omega.shape
               for n in self._FIELDS[1:]):
            raise ValueError("a μ curve's omega and its bounds (rs_upper, rp_upper, rs_lower, rp_lower) must "
                             "have the same length")

    def __eq__(self, other: object) -> bool:
        def same(a: np.ndarray | None, b: np.ndarray | None) -> bool:
            return a is None and b is None or a is not None and b is not None and _same(a, b)

        return isinstance(other, MuCurve) and all(same(getattr(self, n), getattr(other, n))
                                                  for n in self._FIELDS)

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class SemiActiveDesign:
    """A semi-active damper design: the law at every corner, the damper range, and the Monte Carlo it is
    measured by (:mod:`workbench.models.semi_active`; the family's ``finish`` runs it).

    Attributes
    ----------
    law
        One of :data:`workbench.models.semi_active.LAW_NAMES` (the same law at every corner).
    corners
        The car's corner names, in the order of every per-corner field.
    c_min, c_max
        Damper range per corner (N·s/m, finite, ``0 <= c_min <= c_max``).
    gains
        The law's coefficient per corner (N·s/m): ``c`` of ``passive``, ``c_sky`` of ``skyhook``,
        ``c_ground`` of ``groundhook``, the gain of ``hybrid``; empty for ``on_off_skyhook`` and
        ``clipped_optimal``.
    alpha
        The skyhook share of ``hybrid`` (None for the other laws).
    state_gain
        ``clipped_optimal``: ``K`` (one row per corner, one column per state of the car), the demanded
        force ``F = -K x``; empty for the other laws.
    dt, duration, settle
        Step (s), road period over which the statistics are taken (s) and the run before it (s).
    seeds
        The ``numpy.random.default_rng`` seed of each synthesised road.
    """

    law: str
    corners: tuple[str, ...]
    c_min: tuple[float, ...]
    c_max: tuple[float, ...]
    gains: tuple[float, ...] = ()
    alpha: float | None = None
    state_gain: tuple[tuple[float, ...], ...] = ()
    dt: float = 1e-3
    duration: float = 30.0
    settle: float = 5.0
    seeds: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        k = len(self.corners)
        object.__setattr__(self, "corners", tuple(self.corners))
        for name in ("c_min", "c_max", "gains"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        object.__setattr__(self, "state_gain", tuple(tuple(float(v) for v in row) for row in self.state_gain))
        object.__setattr__(self, "seeds", tuple(int(s) for s in self.seeds))
        sizes = {"c_min": len(self.c_min), "c_max": len(self.c_max)}
        if self.gains:
            sizes["gains"] = len(self.gains)
        if self.state_gain:
            sizes["state_gain"] = len(self.state_gain)
        wrong = [f"{name} has {n}" for name, n in sizes.items() if n != k]
        if wrong or not self.seeds:
            raise ValueError(f"a semi-active design with {k} corners needs one value per corner and at least "
                             f"one seed ({', '.join(wrong) or 'no seeds'})")
        values = (*self.c_min, *self.c_max, *self.gains, *(v for row in self.state_gain for v in row))
        if not all(math.isfinite(v) for v in values) or any(lo > hi for lo, hi in zip(self.c_min, self.c_max,
                                                                                       strict=True)):
            raise ValueError("a semi-active design needs finite values and c_min <= c_max at every corner")

    def laws(self) -> tuple[Any, ...]:
        """The :class:`workbench.models.semi_active.DamperLaw` of each corner."""
        from workbench.models.semi_active import corner_laws

        return corner_laws(self.law, len(self.corners), self.gains, self.alpha, self.state_gain)

    def dampers(self) -> tuple[Any, ...]:
        """The :class:`workbench.models.semi_active.SemiActiveDamper` of each corner."""
        from workbench.models.semi_active import SemiActiveDamper

        return tuple(SemiActiveDamper(lo, hi) for lo, hi in zip(self.c_min, self.c_max, strict=True))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SemiActiveDesign:
        """The inverse of ``dataclasses.asdict`` after JSON."""
        return cls(**{**data, "corners": tuple(data["corners"]), "seeds": tuple(data["seeds"])})


@dataclass(frozen=True)
class Design:
    """What a controller design produced, typed: the record families, solvers and reports share.

    Attributes
    ----------
    method
        The design method: ``"hinf"``, ``"musyn"``, ``"lqg"``, ``"mpc"``, ``"passive"``,
        ``"semi_active"``, ``"fixed_structure"`` (tuned gains), ...
    controller
        The LTI controller; None for a design that is not LTI (MPC, semi-active).
    history_of
        The output the run's ``history`` measures (e.g. ``"hinf_norm"``), or None when it
        measures something no output of the spec is (a norm on other design weights).
    achieved
        The closed-loop norm the design claims and how it was verified.
    time_response
        A response the design was measured by in simulation (MPC on the reference bump).
    mu
        μ bounds of the design's loop over frequency (added by the family's ``finish``).
    reported
        Design-specific numbers for the reader (plain JSON data: a cost, per-iteration μ bounds,
        solver statistics). Shown, never read back.
    own_history
        The design's own history, moved here from ``Result.history`` when it measures something
        other than the spec's objective.
    mpc
        A constrained MPC's set-up (:class:`workbench.control.mpc.MpcDesign`: options and
        interval), which the family's ``finish`` runs in closed loop; None for other designs.
    semi_active
        A semi-active damper design (:class:`SemiActiveDesign`), which the family's ``finish``
        simulates; None for other designs.
    """

    method: str
    controller: ControllerRecord | None = None
    history_of: str | None = None
    achieved: VerifiedNorm | None = None
    time_response: SampledResponse | None = None
    mu: MuCurve | None = None
    reported: Mapping[str, Any] = field(default_factory=dict)
    own_history: tuple[tuple[float, float], ...] = ()
    mpc: MpcDesign | None = None
    semi_active: SemiActiveDesign | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "reported", dict(self.reported))
        object.__setattr__(self, "own_history", tuple((float(a), float(b)) for a, b in self.own_history))

    def summary(self) -> dict[str, Any]:
        """What a report's certificate table shows of the design: method, controller order, the
        claimed norm and how it was verified, then the reported numbers."""
        out: dict[str, Any] = {"design": self.method}
        if self.controller is not None:
            out["controller_order"] = self.controller.order
        if self.achieved is not None:
            out[f"achieved_{self.achieved.norm}"] = self.achieved.value
            out["verified_by"] = self.achieved.verified_by
        return out | dict(self.reported)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Design:
        """The inverse of ``dataclasses.asdict`` (as :meth:`Result.to_dict` writes it)."""
        def part(key: str, make: Any) -> Any:
            return None if data[key] is None else make(data[key])

        def mpc(d: Mapping[str, Any]) -> MpcDesign:
            from workbench.control.mpc import MpcDesign

            return MpcDesign.from_dict(d)

        # results stored before MPC and semi-active designs were typed have no "mpc", "semi_active"
        data = {"mpc": None, "semi_active": None, **data}
        return cls(**{**data, "controller": part("controller", ControllerRecord.from_dict),
                      "mpc": part("mpc", mpc), "semi_active": part("semi_active", SemiActiveDesign.from_dict),
                      "achieved": part("achieved", lambda d: VerifiedNorm(**d)),
                      "time_response": part("time_response", lambda d: SampledResponse(**d)),
                      "mu": part("mu", lambda d: MuCurve(**d))})


@dataclass
class Result:
    """One finished run.

    ``x`` maps variable name to value (SI); ``objectives`` maps objective name to
    its raw value; ``constraints`` maps constraint name to ``{"value", "lower",
    "upper", "equal", "unit", "active"}``; ``outputs`` holds every named model
    output at ``x``. ``history`` is a list of ``[evaluations, best feasible
    objective]`` (raw sense; for several objectives, the hypervolume of the
    feasible front). ``pareto`` lists ``{"x", "objectives"}`` for multi-objective
    runs. ``certificate`` says what can be proved about ``x``. ``design`` is
    the typed record of a controller design (:class:`Design`: the controller,
    the norm it claims, its responses); None for other problems.
    """

    problem: str
    spec_sha256: str
    solver: str
    preset_sha256: str
    seed: int
    status: Status
    x: dict[str, float] = field(default_factory=dict)
    objectives: dict[str, float] = field(default_factory=dict)
    constraints: dict[str, dict[str, Any]] = field(default_factory=dict)
    outputs: dict[str, float] = field(default_factory=dict)
    n_evaluations: int = 0
    wall_time_s: float = 0.0
    history: list[list[float]] = field(default_factory=list)
    certificate: dict[str, Any] = field(default_factory=dict)
    pareto: list[dict[str, dict[str, float]]] = field(default_factory=list)
    design: Design | None = None
    message: str = ""
    workbench_version: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Plain data, strict-JSON ready: a non-finite number (an undefined value) becomes None."""
        return strict(asdict(self))

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False, default=float)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Result:
        """The inverse of :meth:`to_dict`. A run stored before the status ``acceptable`` existed, with
        status ``optimal`` and IPOPT's :data:`IPOPT_ACCEPTABLE` in its certificate, reads back as
        ``acceptable``."""
        design, status = data.get("design"), data["status"]
        ipopt = data.get("certificate", {}).get("ipopt")
        if status == "optimal" and isinstance(ipopt, Mapping) and \
                ipopt.get("return_status") == IPOPT_ACCEPTABLE:
            status = "acceptable"
        return cls(**{**data, "status": status,
                      "design": None if design is None else Design.from_dict(design)})

    @classmethod
    def from_json(cls, text: str) -> Result:
        return cls.from_dict(json.loads(text))

    def _repr_html_(self) -> str:
        """The run as a compact HTML table in Jupyter: variables, objectives, constraints, evaluations
        and time; for a multi-objective run, its front's first :data:`FRONT_ROWS_SHOWN` points."""
        caption = f"{self.problem} — {self.solver}, seed {self.seed}: {self.status}"
        rows: list[tuple[Any, ...]] = [
            *(("variable", k, v, "") for k, v in self.x.items()),
            *(("objective", k, v, "") for k, v in self.objectives.items()),
            *(("constraint", k + (" (active)" if c["active"] else ""), c["value"], c["unit"])
              for k, c in self.constraints.items()),
            ("evaluations", "", self.n_evaluations, ""), ("wall time", "", self.wall_time_s, "s")]
        page = html_table(caption + (f" ({self.message})" if self.message else ""),
                          ("", "name", "value", "unit"), rows)
        if self.pareto:
            xs, fs = list(self.pareto[0]["x"]), list(self.pareto[0]["objectives"])
            shown = self.pareto[:FRONT_ROWS_SHOWN]
            caption = f"Pareto front: {len(self.pareto)} points"
            if len(shown) < len(self.pareto):
                caption += f", first {len(shown)} shown"
            page += html_table(caption, ("point", *xs, *fs),
                               [(i, *(p["x"][n] for n in xs), *(p["objectives"][n] for n in fs))
                                for i, p in enumerate(shown)])
        return page

    @property
    def ok(self) -> bool:
        """True when the run produced a feasible point, or a design measured by its outputs."""
        return self.status in FEASIBLE_STATUSES and bool(self.x or self.pareto or self.design is not None
                                                         or self.outputs)


@dataclass(frozen=True, eq=False)
class ChunkResult:
    """One chunk of a sampling study evaluated (:mod:`workbench.sampling`): points ``start`` …
    ``start + n - 1`` of the sampling ``sampling_sha256``.

    ``points`` is ``(n, n_var)`` in SI; ``outputs`` maps each kept output to its ``(n,)`` values (NaN
    where the model gives none); ``violation`` is each point's constraint and domain violation
    (:meth:`workbench.problems.base.Evaluation.violation`, 0 when feasible) and ``reasons`` why a point
    is outside the model's domain. A ``failed`` chunk (its worker died, the model raised) has no
    points and a ``message``."""

    sampling_sha256: str
    index: int
    start: int
    status: Literal["ok", "failed"]
    points: np.ndarray
    outputs: Mapping[str, np.ndarray]
    violation: np.ndarray
    reasons: Sequence[str | None]
    wall_time_s: float = 0.0
    message: str = ""

    @property
    def n(self) -> int:
        return int(self.points.shape[0])
