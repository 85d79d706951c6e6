"""Controller designs as solvers: H∞, μ (D–K), LQG, MPC and the passive baseline.

A design solver does not tune decision variables: it builds a controller for
the spec's plant (``ActiveSuspension.setup``) and returns a Result whose
``controller`` holds it; the family's ``finish`` then measures it with the same
metrics as every fixed-structure design (``docs/control.md``). Designs are
deterministic, so a study runs each once (the first seed).
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np

from workbench import __version__
from workbench.control import loop
from workbench.problems.base import Problem
from workbench.result import Result
from workbench.solvers.base import Option, SolverPreset, register, resolve_options

__all__ = ["design_result"]


def _setup(problem: Problem, algorithm: str) -> Any:
    if not hasattr(problem.family, "setup"):
        raise ValueError(f"{algorithm} designs controllers; problem family {problem.family.name!r} has no "
                         "plant (use it with active_suspension)")
    return problem.family.setup(problem)


def design_result(problem: Problem, preset: SolverPreset, seed: int, controller: control.LTI | None, *,
                  n_evaluations: int, history: list[list[float]], certificate: dict[str, Any],
                  message: str = "", outputs: dict[str, float] | None = None) -> Result:
    """A Result carrying ``controller`` (None for a design that is not LTI, e.g. MPC, with ``outputs``)."""
    return Result(problem=problem.name, spec_sha256=problem.spec_sha256, solver=preset.name,
                  preset_sha256=preset.sha256, seed=int(seed), status="feasible",
                  n_evaluations=int(n_evaluations), history=[[float(a), float(b)] for a, b in history],
                  certificate=certificate, message=message, outputs=dict(outputs or {}),
                  controller=loop.controller_record(controller) if controller is not None else {},
                  workbench_version=__version__)


# ----------------------------------------------------------------- passive
@register("passive", "The passive suspension (no actuator force): the baseline every design is judged "
          "against", design=True)
def run_passive(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    _setup(problem, "passive")
    zero = control.ss([], [], [], np.zeros((1, len(loop.MEASUREMENTS))))
    return design_result(problem, preset, seed, zero, n_evaluations=0, history=[],
                         certificate={"design": "passive"})


# ---------------------------------------------------------------------- H∞
HINF_OPTIONS = {
    "beta": Option(0.5, "blend of the design weights: Wsd = β/HandlingTarget, Wab = (1 − β)/ComfortTarget "
                   "(0.01 comfort, 0.5 balanced, 0.99 handling)", minimum=0.0, maximum=1.0),
    "gamma_max": Option(1000.0, "largest closed-loop H∞ norm accepted; a plant on which no controller "
                        "achieves it is refused before the study runs", minimum=1e-9),
    "rtol": Option(1e-3, "relative width of the final γ bracket", minimum=1e-9, maximum=0.5),
}


def _hinf(problem: Problem, options: dict[str, Any]):
    from workbench.control.hinf import hinf_synthesis

    setup = _setup(problem, "hinf")
    return hinf_synthesis(setup.plant(options["beta"]), len(loop.MEASUREMENTS), 1,
                          gamma_start=min(1.0, options["gamma_max"]), rtol=options["rtol"])


def check_hinf(problem: Problem, options: dict[str, Any]) -> None:
    """Refuse a γ range no controller meets (raises ValueError naming the best achievable γ)."""
    achieved = _hinf(problem, options).achieved
    if achieved > options["gamma_max"]:
        raise ValueError(f"gamma_max = {options['gamma_max']:g} is infeasible: no stabilising controller "
                         f"achieves it on this plant (smallest verified γ {achieved:.4g})")


@register("hinf", "H∞ output feedback by a γ-bisection verified with an independent H∞ norm "
          "(SLICOT sb10ad central controllers)", options=HINF_OPTIONS, design=True, precheck=check_hinf)
def run_hinf(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    options = resolve_options(preset)
    res = _hinf(problem, options)
    if res.achieved > options["gamma_max"]:
        raise RuntimeError(f"no controller achieves γ ≤ {options['gamma_max']:g} (best {res.achieved:.4g})")
    cert = {"design": "hinf", "beta": options["beta"], "achieved_hinf": res.achieved,
            "gamma_claimed": res.gamma, "verified_by": "Bruinsma–Steinbuch H∞ norm of F_l(P, K)",
            "controller_order": int(res.controller.nstates)}
    return design_result(problem, preset, seed, res.controller, n_evaluations=1,
                         history=[[1, res.achieved]], certificate=cert)
