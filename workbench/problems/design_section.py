"""The parts of a control family's design section that know no vehicle.

A control family (:class:`workbench.problems.base.ControlFamily`) puts its designs side by side in
:meth:`~workbench.problems.base.ControlFamily.design_section`: a table of metrics, time responses and
μ over frequency. These build them from the best run of each solver
(:meth:`~workbench.problems.base.ControlFamily.best_designs`), one colour per design across the figures,
and measure the per-design μ curve (:func:`workbench.control.robust.loop_mu_upper`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench.figures import Column, Curve, DesignRow, LinePlot
from workbench.result import MuCurve, Result

if TYPE_CHECKING:
    import control

    from workbench.control.uncertainty import UncertainPlant

__all__ = ["design_colors", "design_rows", "mu_metrics", "mu_plot", "response_plots"]


def design_colors(best: Mapping[str, Result]) -> dict[str, str]:
    """One colour of the report's cycle per design, in the order of ``best``."""
    return {s: f"C{i % 10}" for i, s in enumerate(best)}


def design_rows(best: Mapping[str, Result], columns: Sequence[Column]) -> tuple[DesignRow, ...]:
    """One table row per design: each column's output (None where the design has none)."""
    return tuple(DesignRow(solver, {c.key: r.outputs.get(c.key) for c in columns})
                 for solver, r in best.items())


def response_plots(best: Mapping[str, Result], signals: Sequence[tuple[str, str]], caption: str,
                   colors: Mapping[str, str]) -> list[LinePlot]:
    """One plot per ``(signal, unit)`` of the designs' time responses (``Design.time_response``), captioned
    ``caption.format(signal=...)``; none when no design has a response."""
    responses = {s: r.design.time_response for s, r in best.items()
                 if r.design is not None and r.design.time_response is not None}
    if not responses:
        return []
    return [LinePlot(caption.format(signal=signal.replace("_", " ")),
                     {s: Curve(r.t, r.signals[signal]) for s, r in responses.items()},
                     xlabel="time (s)", ylabel=f"{signal} ({unit})", xscale="linear", yscale="linear",
                     colors=colors)
            for signal, unit in signals]


def mu_plot(best: Mapping[str, Result], caption: str, colors: Mapping[str, str]) -> LinePlot | None:
    """The designs' robust-performance μ upper bounds over frequency (``Design.mu``), or None."""
    curves = {s: Curve(r.design.mu.omega, r.design.mu.rp_upper)
              for s, r in best.items() if r.design is not None and r.design.mu is not None}
    if not curves:
        return None
    return LinePlot(caption, curves, xlabel="frequency (rad/s)", ylabel="μ (RP)", yscale="linear",
                    colors=colors)


def mu_metrics(uncertain: UncertainPlant, controller: control.LTI, omega: np.ndarray,
               upper: Any = "balanced") -> tuple[dict[str, float], MuCurve | None]:
    """``mu_rs_peak`` and ``mu_rp_peak`` of ``u = K y`` on ``uncertain`` over ``omega`` (∞ when the nominal
    loop is unstable) and the curve (None then)."""
    from workbench.control.robust import loop_mu_upper

    curves = loop_mu_upper(controller, uncertain, omega, upper)
    if curves is None:
        return {"mu_rs_peak": math.inf, "mu_rp_peak": math.inf}, None
    rs, rp = curves
    return {"mu_rs_peak": float(np.max(rs)), "mu_rp_peak": float(np.max(rp))}, MuCurve(omega, rs_upper=rs,
                                                                                     rp_upper=rp)
