"""Controller designs as solvers: H∞, μ (D–K), LQG, MPC, semi-active dampers and the passive baseline.

A design solver does not tune decision variables: it builds a controller for
whatever control problem it is given, from what the family declares in its
:class:`~workbench.problems.base.ControlSetup` (the generalised plant ``P`` with
``nmeas`` and ``ncon``, the names of the measurements and controls), and returns
a Result whose :class:`~workbench.result.Design` holds it; the family's
``finish`` then measures it with the same metrics as every fixed-structure
design (``docs/control.md``). Designs are deterministic, so a study runs each
once (the first seed). LQG uses the family's white-noise-driven plant
(:meth:`ControlSetup.stochastic_plant`) and MPC its prediction model
(:meth:`ControlSetup.mpc_model`); their presets weight and constrain those
plants' outputs by name (table options), checked against the family before the
study runs. An MPC is not LTI: its Design carries the set-up
(:class:`~workbench.control.mpc.MpcDesign`) and the family simulates it. Nor is a
semi-active damper: ``semi_active`` reads the family's car
(:meth:`ControlSetup.semi_active_model`), its Design carries the law, the damper
range and the Monte-Carlo seeds (:class:`~workbench.result.SemiActiveDesign`), and
the family simulates it (``measure_semi_active``). Its clipped-optimal law clips the
LQR force of the model's stochastic plant restricted to the car's states: the
plant's other states (a road delay) are driven by the road alone, so the block of
the LQR gain on the car's states is the LQR of the car alone (the Riccati equation
is block triangular); the rest would be a preview of the road the damper cannot use.
A model whose plant carries the car in other coordinates (``plant_states``: ``T x``,
e.g. the full car without its road-warp mode) gets the gain ``K T`` on the car.

A family may let a design preset choose some of its parameters for the design
(:attr:`ControlFamily.design_parameters`: the suspension's blend ``beta``, so
``hinf_comfort`` designs at ``beta = 0.01``). Those are options of the design
solvers that use the generalised plant (:data:`DESIGN_PARAMETER_OPTIONS`, built
from the families' declarations, so a solver never names one), checked when the
preset loads and again against the family's domain when the design is set up.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench import __version__
from workbench.models.semi_active import LAW_NAMES
from workbench.problems.base import ControlFamily, ControlSetup, Problem
from workbench.result import Design, Result, SemiActiveDesign, VerifiedNorm
from workbench.solvers.base import Option, SolverPreset, TableOption, register, resolve_options

if TYPE_CHECKING:  # python-control is imported when a design runs, not when the CLI starts
    from workbench.control.hinf import HinfResult
    from workbench.control.mpc import DiscreteModel, MpcDesign, OutputConstraint
    from workbench.control.stationary import LinearPlant

__all__ = ["DESIGN_PARAMETER_OPTIONS", "design_overrides", "design_result"]


def _design_parameter_options() -> dict[str, Option]:
    """One option per parameter a control family lets a design preset set, with the family's default,
    description and (closed) bounds; a name two families declare is a programming error."""
    import math

    from workbench.problems import FAMILIES

    options: dict[str, Option] = {}
    owner: dict[str, str] = {}
    for family in FAMILIES.values():
        for name in family.design_parameters if issubclass(family, ControlFamily) else ():
            if name in options:
                raise RuntimeError(f"design parameter {name!r} is declared by both {owner[name]} and "
                                   f"{family.name}")
            p, domain = family.parameter(name), family.parameter(name).domain
            options[name] = Option(None, f"{p.description} ({family.name}: the design is made at this "
                                   "value, by default the spec's; the spec's value judges it)", kind=float,
                                   minimum=domain.lower if math.isfinite(domain.lower) else None,
                                   maximum=domain.upper if math.isfinite(domain.upper) else None)
            owner[name] = family.name
    return options


#: Options of the plant-based design solvers that set a family's design parameters (``beta``).
DESIGN_PARAMETER_OPTIONS = _design_parameter_options()


def design_overrides(problem: Problem, options: Mapping[str, Any]) -> dict[str, Any]:
    """The design parameters of ``problem``'s family that the resolved ``options`` set (none for a family
    that is not a :class:`ControlFamily`); ``ValueError`` (one line) for a design parameter that belongs
    to another family: a preset may not set what this problem does not have."""
    names = problem.family.design_parameters if isinstance(problem.family, ControlFamily) else ()
    foreign = [n for n in DESIGN_PARAMETER_OPTIONS if options.get(n) is not None and n not in names]
    if foreign:
        raise ValueError(f"option {', '.join(map(repr, foreign))} is a design parameter of another problem "
                         f"family; {problem.family.name} declares " + (", ".join(names) or "none"))
    return {name: options[name] for name in names if options.get(name) is not None}


def _setup(problem: Problem, algorithm: str, options: Mapping[str, Any] | None = None) -> ControlSetup:
    """The family's setup at the design parameters ``options`` set (ValueError for a family that
    designs no controllers)."""
    if not isinstance(problem.family, ControlFamily):
        from workbench.problems import FAMILIES

        control_families = sorted(n for n, f in FAMILIES.items() if issubclass(f, ControlFamily))
        raise ValueError(f"{algorithm} designs controllers; problem family {problem.family.name!r} has no "
                         f"plant (control families: {', '.join(control_families)})")
    return problem.family.setup(problem, design_overrides(problem, options or {}))


def _history_of(problem: Problem, setup: ControlSetup, output: str | None) -> str | None:
    """``output`` if the design was made at the spec's design parameters (then its own norm is that
    output's value), else None."""
    return output if setup.design_values == problem.family.design_values(problem) else None


def design_result(problem: Problem, preset: SolverPreset, seed: int, design: Design, *, n_evaluations: int,
                  history: Sequence[Sequence[float]] = (), message: str = "",
                  outputs: Mapping[str, float] | None = None) -> Result:
    """A feasible Result carrying ``design`` (with ``outputs`` for a design measured by simulation, e.g.
    MPC); the family's ``finish`` measures and judges it."""
    return Result(problem=problem.name, spec_sha256=problem.spec_sha256, solver=preset.name,
                  preset_sha256=preset.sha256, seed=int(seed), status="feasible",
                  n_evaluations=int(n_evaluations), history=[[float(a), float(b)] for a, b in history],
                  message=message, outputs=dict(outputs or {}), design=design, workbench_version=__version__)


# ----------------------------------------------------------------- passive
@register("passive", "The passive system (zero control, u = 0): the baseline every design is judged "
          "against", kind="design")
def run_passive(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    setup = _setup(problem, "passive")
    zero = setup.controller_record(setup.zero_controller())
    return design_result(problem, preset, seed, Design("passive", zero), n_evaluations=0)


# ---------------------------------------------------------------------- H∞
HINF_OPTIONS = {
    "gamma_max": Option(1000.0, "largest closed-loop H∞ norm accepted; a plant on which no controller "
                        "achieves it is refused before the study runs", minimum=1e-9),
    "rtol": Option(1e-3, "relative width of the final γ bracket", minimum=1e-9, maximum=0.5),
}


def _hinf(setup: ControlSetup, options: Mapping[str, Any]) -> HinfResult:
    """The verified γ-bisection; if its best controller misses ``gamma_max``, the central controller at
    ``gamma_max`` when that level is verified (the precheck's test), so a spec the precheck accepts runs."""
    from workbench.control.hinf import hinf_synthesis, verified_level

    P, nmeas, ncon = setup.plant, setup.nmeas, setup.ncon
    res = hinf_synthesis(P, nmeas, ncon, gamma_start=min(1.0, options["gamma_max"]), rtol=options["rtol"])
    if res.achieved > options["gamma_max"]:
        return verified_level(P, nmeas, ncon, options["gamma_max"]) or res
    return res


def check_hinf(problem: Problem, options: dict[str, Any]) -> None:
    """Refuse a γ range no controller meets, or a plant the synthesis cannot handle (ValueError, one line).

    Cheap when ``gamma_max`` is met: one central controller at ``gamma_max``, verified by the H∞ norm.
    Only otherwise does the full synthesis run, to name the best achievable γ.
    """
    from workbench.control.hinf import verified_level

    setup = _setup(problem, "hinf", options)
    try:
        if verified_level(setup.plant, setup.nmeas, setup.ncon, options["gamma_max"]) is not None:
            return
        achieved = _hinf(setup, options).achieved
    except RuntimeError as exc:  # no stabilising controller at any level
        raise ValueError(str(exc)) from None
    raise ValueError(f"gamma_max = {options['gamma_max']:g} is infeasible: no stabilising controller "
                     f"achieves it on this plant (smallest verified γ {achieved:.4g})")


@register("hinf", "H∞ output feedback by a γ-bisection verified with an independent H∞ norm "
          "(SLICOT sb10ad central controllers)", options={**HINF_OPTIONS, **DESIGN_PARAMETER_OPTIONS},
          kind="design", precheck=check_hinf)
def run_hinf(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    options = resolve_options(preset)
    setup = _setup(problem, "hinf", options)
    res = _hinf(setup, options)
    if res.achieved > options["gamma_max"]:
        raise RuntimeError(f"no controller achieves γ ≤ {options['gamma_max']:g} (best {res.achieved:.4g})")
    design = Design("hinf", setup.controller_record(res.controller),
                    history_of=_history_of(problem, setup, setup.hinf_output),  # what `history` measures
                    achieved=VerifiedNorm("hinf", res.achieved, "Bruinsma–Steinbuch H∞ norm of F_l(P, K)"),
                    reported={**setup.design_values, "gamma_claimed": float(res.gamma)})
    return design_result(problem, preset, seed, design, n_evaluations=1, history=[[1, res.achieved]])


# ------------------------------------------------------------------ μ (D–K)
MUSYN_OPTIONS = {
    "iterations": Option(8, "maximum D–K iterations after the first K step", minimum=1, maximum=50),
    "order": Option(4, "order of the fitted rational D-scales", minimum=0, maximum=12),
    "auto_order": Option(False, "per block, the lowest D-scale order (≤ 8) whose log-magnitude fit error is "
                         "at most fit_tolerance (overrides order)"),
    "fit_tolerance": Option(0.05, "auto_order: largest accepted fit error max|ln(|D(jω)|/d(ω))|",
                            minimum=1e-6, maximum=2.0),
    "tol": Option(1e-3, "stop when an iteration lowers the best peak μ by less than this (relative)",
                  minimum=0.0, maximum=0.5),
    "reduce_to": Option(0, "if > 0, the design is the D–K controller reduced to this many states by "
                        "balanced truncation, its μ re-verified on the uncertain loop (0: full order)",
                        minimum=0, maximum=200),
}


def _uncertain_plant(problem: Problem, options: Mapping[str, Any]) -> tuple[ControlSetup, Any]:
    """The setup at the design parameters ``options`` set and its uncertain plant
    (:meth:`ControlSetup.uncertain_plant`), refused (ValueError) if the family models no uncertainty."""
    setup = _setup(problem, "musyn", options)
    uncertain = setup.uncertain_plant()
    if uncertain is None or not uncertain.structure.blocks:
        raise ValueError(f"musyn needs an uncertainty model; problem family {problem.family.name!r} "
                         "declares no uncertain plant for this spec")
    return setup, uncertain


def check_musyn(problem: Problem, options: dict[str, Any]) -> None:
    """Refuse a spec whose uncertain plant D–K cannot run on (ValueError, one line), before the study.

    Cheap: builds the spec's uncertain plant and checks that its H∞ problem is
    regular (``D12``, ``D21`` of full rank), which the K steps need.
    """
    from workbench.control.hinf import check_regular

    _, uncertain = _uncertain_plant(problem, options)
    check_regular(uncertain.plant, uncertain.nmeas, uncertain.ncon)


@register("musyn", "μ-synthesis by D–K iteration on the spec's uncertain plant: rational D-scales, verified "
          "H∞ K steps, peak μ_RP per iteration as the history, optional balanced-truncation reduction",
          options={**MUSYN_OPTIONS, **DESIGN_PARAMETER_OPTIONS}, kind="design", precheck=check_musyn)
def run_musyn(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    from workbench.control.dk import musyn

    options = resolve_options(preset)
    setup, uncertain = _uncertain_plant(problem, options)
    res = musyn(uncertain, iterations=options["iterations"],
                order="auto" if options["auto_order"] else options["order"],
                fit_tolerance=options["fit_tolerance"], tol=options["tol"],
                reduce_to=options["reduce_to"] or None)
    controller, mu_upper, mu_lower, analysis = res.controller, res.mu_peak, res.mu_lower, res.analysis
    if res.reduced is not None:
        if res.reduced.analysis is None:
            raise RuntimeError(f"the D–K controller reduced to {options['reduce_to']} states does not "
                               "stabilise the nominal loop; use a larger reduce_to")
        controller, mu_upper, mu_lower = res.reduced.controller, res.reduced.mu_peak, res.reduced.mu_lower
        analysis = res.reduced.analysis
    history = [[step.iteration, step.best_mu] for step in res.history]
    history_of = _history_of(problem, setup, "mu_rp_peak") if res.reduced is None else None
    cert = {**setup.design_values, "mu_rp_upper": mu_upper, "mu_rp_lower": mu_lower,
            "iterations": [{"iteration": s.iteration, "d_order": s.order, "fit_error": s.fit_error,
                            "gamma": s.gamma, "mu_upper": s.mu_upper, "mu_lower": s.mu_lower,
                            "controller_order": s.controller_order} for s in res.history],
            "full_order": {"controller_order": int(res.controller.nstates), "mu_rp_upper": res.mu_peak,
                           "mu_rp_lower": res.mu_lower},
            "mu_verified_by": "μ bounds of the unscaled uncertain loop (D-scaling upper, power-iteration "
                              "lower)"}
    design = Design("musyn", setup.controller_record(controller), history_of=history_of,
                    achieved=VerifiedNorm("hinf", analysis.nominal.norm, "Bruinsma–Steinbuch H∞ norm of the "
                                          "nominal loop"), reported=cert)
    return design_result(problem, preset, seed, design, n_evaluations=len(res.history),
                         history=history, message=res.message)


# --------------------------------------------------------------------- LQG
#: A weight of one name's mean square (an output's, a control's): finite and non-negative.
WEIGHT = Option(0.0, "weight", minimum=0.0)

LQG_OPTIONS = {
    "output_weights": TableOption("weights m_i of the cost J = Σ m_i E[z_i²], by performance output of the "
                                  "family's stochastic plant (unnamed: 0); weight an output the control "
                                  "enters directly (R > 0)", WEIGHT),
}


def _names(algorithm: str, option: str, given: Mapping[str, Any], allowed: Sequence[str], what: str) -> None:
    """Refuse (ValueError, one line) a name in the table option ``option`` that is not in ``allowed``."""
    for name in given:
        if name not in allowed:
            raise ValueError(f"{algorithm} option '{option}.{name}': {name!r} is not {what}; allowed: "
                             + ", ".join(allowed))


def _stochastic_plant(problem: Problem) -> tuple[ControlSetup, LinearPlant]:
    """The setup and its white-noise-driven plant (:meth:`ControlSetup.stochastic_plant`), refused
    (ValueError, one line) if the family offers none."""
    setup = _setup(problem, "lqg")
    plant = setup.stochastic_plant()
    if plant is None:
        raise ValueError(f"lqg needs a white-noise-driven plant; problem family {problem.family.name!r} "
                         "declares no stochastic plant")
    if (plant.measurements, plant.controls) != (setup.measurements, setup.controls):
        raise ValueError(f"{problem.family.name}: the stochastic plant measures {plant.measurements} and "
                         f"controls {plant.controls}, the setup {setup.measurements} and {setup.controls}")
    return setup, plant


def check_lqg(problem: Problem, options: dict[str, Any]) -> None:
    """Refuse, before the study runs, weights on names that are not outputs of the family's stochastic
    plant, or weights with no LQG controller (ValueError, one line). Cheap: two Riccati equations."""
    from workbench.control.lqg import lqg_design

    _, plant = _stochastic_plant(problem)
    _names("lqg", "output_weights", options["output_weights"], plant.outputs,
           f"an output of {problem.family.name}'s stochastic plant")
    lqg_design(plant, options["output_weights"])


@register("lqg", "LQG (H2 output feedback): LQR on the family's white-noise-driven plant, cost on its named "
          "performance outputs, plus a Kalman filter with its sensor noise", options=LQG_OPTIONS,
          kind="design", precheck=check_lqg)
def run_lqg(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    from workbench.control.lqg import lqg_design

    options = resolve_options(preset)
    setup, plant = _stochastic_plant(problem)
    design = lqg_design(plant, options["output_weights"])
    return design_result(problem, preset, seed, Design("lqg", setup.controller_record(design.controller),
                                                       reported={"cost": design.cost}), n_evaluations=1)


# --------------------------------------------------------------------- MPC
#: Fields of one output constraint of an ``mpc`` preset (``[options.constraints.<output>]``).
CONSTRAINT_FIELDS = {
    "limit": Option(math.inf, "|z| ≤ limit (both sides)", minimum=0.0),
    "lower": Option(-math.inf, "z ≥ lower"),
    "upper": Option(math.inf, "z ≤ upper"),
    "soft": Option(False, "soft: a penalised slack relaxes the bounds, so the QP is always feasible"),
    "slack_weight": Option(1e6, "quadratic slack penalty ρ (per unit² of the output)", minimum=1e-12),
    "slack_linear": Option(1e4, "linear (exact) slack penalty λ (per unit of the output)", minimum=1e-12),
}
MPC_OPTIONS = {
    "horizon": Option(20, "prediction horizon N (steps of dt)", minimum=1, maximum=500),
    "dt": Option(0.005, "MPC interval, s", minimum=1e-4, maximum=0.1),
    "preview": Option(False, "use the family's measured disturbance ahead (the road) over the horizon; "
                      "otherwise it is predicted as zero"),
    "terminal": Option("lqr", "cost at step N: the unconstrained LQR cost-to-go, or the stage cost",
                       choices=("lqr", "stage")),
    "output_weights": TableOption("weight of z_i² at each step, by output of the family's prediction "
                                  "model (unnamed: 0)", WEIGHT),
    "input_weights": TableOption("weight of u² at each step, by control, in the controls' units (unnamed: "
                                 "0)", WEIGHT),
    "rate_weights": TableOption("weight of (u_j − u_{j−1})² at each step, by control (unnamed: 0); "
                                "input + rate weight must be positive for every control", WEIGHT),
    "input_limits": TableOption("hard limit |u| ≤ limit, by control (unnamed: none)",
                                Option(1.0, "limit", minimum=0.0)),
    "constraints": TableOption("output constraints, by output of the prediction model: limit, lower, "
                               "upper, soft (false), slack_weight (1e6), slack_linear (1e4)",
                               CONSTRAINT_FIELDS),
}


def _constraints(options: Mapping[str, Any]) -> tuple[OutputConstraint, ...]:
    """The preset's output constraints (ValueError, one line, for bounds that leave nothing or bound
    nothing)."""
    from workbench.control.mpc import OutputConstraint

    out = []
    for name, c in options["constraints"].items():
        try:
            out.append(OutputConstraint(name, max(c["lower"], -c["limit"]), min(c["upper"], c["limit"]),
                                        soft=c["soft"], slack_weight=c["slack_weight"],
                                        slack_linear=c["slack_linear"]))
        except ValueError as exc:
            raise ValueError(f"mpc option 'constraints.{name}': {exc}") from None
    return tuple(out)


def check_mpc_options(options: dict[str, Any], budget: int) -> None:
    """The rules between fields of one constraint (``lower < upper``, some bound), when the preset loads."""
    _constraints(options)


def _mpc_model(problem: Problem, options: Mapping[str, Any]) -> tuple[ControlSetup, DiscreteModel]:
    """The setup and its prediction model at the preset's ``dt`` (:meth:`ControlSetup.mpc_model`),
    refused (ValueError, one line) if the family offers none."""
    setup = _setup(problem, "mpc")
    model = setup.mpc_model(options["dt"])
    if model is None:
        raise ValueError(f"mpc needs a prediction model; problem family {problem.family.name!r} declares "
                         "none")
    if model.sizes[1] != setup.ncon:
        raise ValueError(f"{problem.family.name}: the prediction model has {model.sizes[1]} inputs, the "
                         f"setup {setup.ncon} controls")
    return setup, model


def _mpc_design(problem: Problem, setup: ControlSetup, model: DiscreteModel,
                options: Mapping[str, Any]) -> MpcDesign:
    """The preset as a generic :class:`~workbench.control.mpc.MpcDesign`, every name checked against
    the model's outputs and the setup's controls (ValueError, one line)."""
    from workbench.control.mpc import MpcDesign, MpcOptions

    model_outputs = f"an output of {problem.family.name}'s prediction model"
    for option in ("output_weights", "constraints"):
        _names("mpc", option, options[option], model.outputs, model_outputs)
    for option in ("input_weights", "rate_weights", "input_limits"):
        _names("mpc", option, options[option], setup.controls, f"a control of {problem.family.name}")

    def per_control(option: str, missing: float) -> np.ndarray:
        return np.array([float(options[option].get(name, missing)) for name in setup.controls])

    limits = per_control("input_limits", math.inf)
    mpc = MpcOptions(horizon=options["horizon"], output_weights=dict(options["output_weights"]),
                     input_weight=per_control("input_weights", 0.0),
                     rate_weight=per_control("rate_weights", 0.0), u_min=-limits, u_max=limits,
                     constraints=_constraints(options), terminal=options["terminal"])
    return MpcDesign(options["dt"], mpc, options["preview"])


def check_mpc(problem: Problem, options: dict[str, Any]) -> None:
    """Refuse, before the study runs, names that are not outputs of the family's prediction model or
    its controls, and weights or limits with no well-posed QP (ValueError, one line). Cheap: the QP
    is set up once (one Riccati equation, one factorisation)."""
    from workbench.control.mpc import LinearMpc

    setup, model = _mpc_model(problem, options)
    if options["preview"] and not setup.mpc_preview:
        raise ValueError(f"mpc option 'preview' = true: {problem.family.name} measures its MPC designs "
                         "without preview; allowed: false")
    LinearMpc(model, _mpc_design(problem, setup, model, options).options)


@register("mpc", "Constrained linear MPC (OSQP, set up once, warm-started) on the family's prediction "
          "model: weights and hard or soft limits on its named outputs, optional disturbance preview; "
          "measured by the family's simulation", options=MPC_OPTIONS, kind="design",
          consistent=check_mpc_options, precheck=check_mpc)
def run_mpc(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    options = resolve_options(preset)
    setup, model = _mpc_model(problem, options)
    design = _mpc_design(problem, setup, model, options)
    return design_result(problem, preset, seed, Design("mpc", mpc=design), n_evaluations=1)


# ------------------------------------------------------------- semi-active
SEMI_ACTIVE_OPTIONS = {
    "law": Option("skyhook", "the law at every corner", choices=LAW_NAMES),
    "gain": Option(None, "the law's coefficient at every corner, N·s/m: c_sky (skyhook), c_ground "
                   "(groundhook), the gain of hybrid, c of passive (passive: by default the family's "
                   "damping)", kind=float, minimum=0.0),
    "alpha": Option(None, "hybrid: the skyhook share α (1: skyhook, 0: groundhook)", kind=float, minimum=0.0,
                    maximum=1.0),
    "c_min": Option(None, "smallest damper coefficient at every corner, N·s/m (default: the family's damping "
                    "at each corner)", kind=float, minimum=0.0),
    "c_max": Option(None, "largest damper coefficient at every corner, N·s/m (default: the family's damping "
                    "at each corner)", kind=float, minimum=0.0),
    "output_weights": TableOption("clipped_optimal: weights m_i of the LQR cost J = Σ m_i E[z_i²] whose "
                                  "full-state force the damper clips, by output of the family's semi-active "
                                  "plant (unnamed: 0)", WEIGHT),
    "duration": Option(30.0, "period of each synthesised ISO 8608 road, over which the statistics are "
                       "taken, s", minimum=1.0, maximum=600.0),
    "settle": Option(5.0, "time run before the measured period, s", minimum=0.0, maximum=60.0),
    "dt": Option(1e-3, "simulation step, s (the held damper force: first-order error; it must divide the "
                 "family's road delays)", minimum=1e-5, maximum=0.01),
    "n_seeds": Option(8, "number of synthesised roads (Monte Carlo), their seeds derived from the run's seed "
                      "and stored in the design", minimum=2, maximum=256),
}
_GAIN_LAWS = ("passive", "skyhook", "groundhook", "hybrid")


def check_semi_active_options(options: dict[str, Any], budget: int) -> None:
    """The rules between options (ValueError, one line): each law's own parameters and no others,
    ``c_min <= c_max``."""
    law = options["law"]
    needs = {"gain": law in ("skyhook", "groundhook", "hybrid"), "alpha": law == "hybrid",
             "output_weights": law == "clipped_optimal"}
    allowed = {**needs, "gain": law in _GAIN_LAWS}
    given = {"gain": options["gain"] is not None, "alpha": options["alpha"] is not None,
             "output_weights": bool(options["output_weights"])}
    for name in needs:
        if needs[name] and not given[name]:
            raise ValueError(f"semi_active option {name!r} is needed by law = {law!r}")
        if given[name] and not allowed[name]:
            raise ValueError(f"semi_active option {name!r} is not used by law = {law!r}; leave it out")
    if None not in (options["c_min"], options["c_max"]) and options["c_min"] > options["c_max"]:
        raise ValueError(f"semi_active options c_min = {options['c_min']:g} > c_max = {options['c_max']:g}; "
                         "need c_min <= c_max")


def _semi_active(problem: Problem, options: Mapping[str, Any],
                 seed: int) -> tuple[SemiActiveDesign, dict[str, Any]]:
    """The preset's design on the family's :meth:`ControlSetup.semi_active_model` (refused, ValueError
    one line, if it offers none), and what it reports. Clipped optimal: the LQR of the model's optimal
    plant, restricted to the car's states (this module's docstring)."""
    from workbench.models.semi_active import check_step, delay_steps, road_seeds

    setup = _setup(problem, "semi_active")
    model = setup.semi_active_model()
    if model is None:
        raise ValueError(f"semi_active needs a car with semi-active corners; problem family "
                         f"{problem.family.name!r} declares none")
    k, law = len(model.car.corners), options["law"]

    def every(option: str) -> tuple[float, ...]:
        value = options[option]
        return model.damping if value is None else (float(value),) * k

    gains = every("gain") if law in _GAIN_LAWS else ()
    state_gain, reported = (), {}
    if law == "clipped_optimal":
        from workbench.control.lqg import lqr_design

        plant = model.optimal_plant
        _names("semi_active", "output_weights", options["output_weights"], plant.outputs,
               f"an output of {problem.family.name}'s semi-active plant")
        lqr = lqr_design(plant, options["output_weights"])
        T = model.plant_states  # the plant's first states are T x of the car's (the identity by default)
        state_gain = tuple(map(tuple, lqr.gain[:, :T.shape[0]] @ T))
        reported = {"lqr_cost": lqr.cost, "lqr_states_dropped": plant.n_states - T.shape[0]}
    c_min, c_max = every("c_min"), every("c_max")
    bad = [c for c, lo, hi in zip(model.car.corners, c_min, c_max, strict=True) if lo > hi]
    if bad:
        raise ValueError(f"semi_active: c_min > c_max at corner {', '.join(bad)} (the unset bound is the "
                         "family's damping there); set both c_min and c_max")
    design = SemiActiveDesign(law, model.car.corners, c_min, c_max, gains, options["alpha"], state_gain,
                              options["dt"], options["duration"], options["settle"],
                              road_seeds(seed, options["n_seeds"]))
    delay_steps(model.delays, design.dt)
    check_step(model.car, design.dampers(), design.dt)
    return design, reported


def check_semi_active(problem: Problem, options: dict[str, Any]) -> None:
    """Refuse, before the study runs, a family with no semi-active model, weights on names that are not
    outputs of its plant, a damper range that is empty at some corner, or a step that does not divide
    the road delays or makes the stiffest held damper force unstable (ValueError, one line). Cheap: one
    Riccati equation (clipped optimal) and one matrix exponential."""
    _semi_active(problem, options, 0)


@register("semi_active", "Semi-active dampers (passive, skyhook, on-off skyhook, groundhook, hybrid, clipped "
          "optimal) at every corner of the family's car, measured by the family's simulation: Monte Carlo "
          "on synthesised roads (seeds stored) and the bump", options=SEMI_ACTIVE_OPTIONS, kind="design",
          consistent=check_semi_active_options, precheck=check_semi_active)
def run_semi_active(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    options = resolve_options(preset)
    design, reported = _semi_active(problem, options, seed)
    return design_result(problem, preset, seed, Design("semi_active", semi_active=design, reported=reported),
                         n_evaluations=1)
