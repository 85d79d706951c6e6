"""The parts of a control family's design section that know no vehicle.

A control family (:class:`workbench.problems.base.ControlFamily`) puts its designs side by side in
:meth:`~workbench.problems.base.ControlFamily.design_section`: a table of metrics, time responses and
μ over frequency. These build them from the best run of each solver
(:meth:`~workbench.problems.base.ControlFamily.best_designs`), one colour per design across the figures,
pick the designs with a stable LTI loop for the frequency-domain views (:func:`lti_designs`, the others
named in the captions: :func:`ride_plots`), and measure the per-design μ curve
(:func:`workbench.control.robust.loop_mu_upper`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench.figures import Column, Curve, DesignRow, LinePlot
from workbench.result import ControllerRecord, MuCurve, Result

if TYPE_CHECKING:
    import control

    from workbench.control.uncertainty import UncertainPlant
    from workbench.problems.ride_views import RideViews

__all__ = ["design_colors", "design_rows", "lti_designs", "mu_metrics", "mu_plot", "response_plots",
           "ride_plots"]
#: How a caption names a design method that has no LTI controller.
_METHODS = {"mpc": "MPC", "semi_active": "semi-active dampers"}


def design_colors(best: Mapping[str, Result]) -> dict[str, str]:
    """One colour of the report's cycle per design, in the order of ``best``."""
    return {s: f"C{i % 10}" for i, s in enumerate(best)}


def design_rows(best: Mapping[str, Result], columns: Sequence[Column]) -> tuple[DesignRow, ...]:
    """One table row per design: each column's output (None where the design has none)."""
    return tuple(DesignRow(solver, {c.key: r.outputs.get(c.key) for c in columns})
                 for solver, r in best.items())


def lti_designs(best: Mapping[str, Result],
                abscissa: str) -> tuple[dict[str, ControllerRecord], dict[str, str]]:
    """The controller of each design whose loop is LTI and stable (the output ``abscissa``, its spectral
    abscissa, < 0), and why each other design has none: ``"<method>, not LTI"`` (no controller: MPC,
    semi-active dampers) or ``"unstable loop"``."""
    drawn, skipped = {}, {}
    for solver, r in best.items():
        if r.design is None or r.design.controller is None:
            method = r.design.method if r.design is not None else "no design"
            skipped[solver] = f"{_METHODS.get(method, method)}, not LTI"
        elif (value := r.outputs.get(abscissa)) is None or not value < 0:
            skipped[solver] = "unstable loop"
        else:
            drawn[solver] = r.design.controller
    return drawn, skipped


def ride_plots(best: Mapping[str, Result], abscissa: str, views: Callable[[ControllerRecord], RideViews],
               road: str, colors: Mapping[str, str]) -> list[LinePlot]:
    """The ride views (:func:`workbench.problems.ride_views.plots`: seat PSD Wk-weighted and unweighted on
    ``road``, transmissibilities) of each design with a stable LTI loop (:func:`lti_designs`), ``views``
    of its controller; the captions name the designs left out and why. None when no design is LTI."""
    from workbench.problems import ride_views

    drawn, skipped = lti_designs(best, abscissa)
    if not drawn:
        return []
    note = "; each LTI design's closed loop"
    if skipped:
        note += "; not drawn: " + ", ".join(f"{s} ({why})" for s, why in skipped.items())
    return ride_views.plots({s: views(k) for s, k in drawn.items()}, road, note=note, colors=colors)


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
