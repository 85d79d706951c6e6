"""The parts of a control family's design section that know no vehicle.

A control family (:class:`workbench.problems.base.ControlFamily`) puts its designs side by side in
:meth:`~workbench.problems.base.ControlFamily.design_section`: a table of metrics, time responses and
μ over frequency. These build them from the best run of each solver
(:meth:`~workbench.problems.base.ControlFamily.best_designs`), one colour per design across the figures,
pick the designs with a stable LTI loop for the frequency-domain views (:func:`lti_designs`, the others
named in the captions: :func:`ride_plots`, :func:`sigma_plot`), and measure the per-design μ curve
(:func:`workbench.control.robust.loop_mu`: upper bounds and the robust-performance lower bound) that
:func:`mu_plot` draws with the line μ = 1.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench.figures import Column, Curve, DesignRow, Figure, LinePlot, series_style
from workbench.result import ControllerRecord, MuCurve, Result

if TYPE_CHECKING:
    import control

    from workbench.control.uncertainty import UncertainPlant
    from workbench.problems.base import ControlSetup
    from workbench.problems.ride_views import RideViews

__all__ = ["SIGMA_FLOOR", "SIGMA_OMEGA", "design_colors", "design_rows", "lti_designs", "mu_metrics",
           "mu_plot", "response_plots", "ride_plots", "sigma_plot", "smallest_nonzero"]
#: How a caption names a design method that has no LTI controller.
_METHODS = {"mpc": "MPC", "semi_active": "semi-active dampers"}


#: The singular-value plots' frequency grid (rad/s): 400 points, log-spaced over 0.1–1000 rad/s.
SIGMA_OMEGA = np.logspace(-1, 3, 400)
SIGMA_OMEGA.setflags(write=False)
#: A singular value below this fraction of σ_max (−200 dB) is zero to rounding (the frequency response's
#: relative error, eps times the pencil's condition number, is ≲ 1e-11 on the control loops).
SIGMA_FLOOR = 1e-10


def design_colors(designs: Iterable[str]) -> dict[str, str]:
    """Each design's own colour (:func:`workbench.figures.series_style`: the same in every report,
    whoever else is on the page)."""
    return {s: series_style(s).color for s in designs}


def _not_drawn(skipped: Mapping[str, str]) -> str:
    """A caption's note naming the designs a frequency-domain view leaves out, and why."""
    return "; not drawn: " + ", ".join(f"{s} ({why})" for s, why in skipped.items()) if skipped else ""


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
               road: str, colors: Mapping[str, str]) -> list[Figure]:
    """The ride views (:func:`workbench.problems.ride_views.plots`: seat PSD Wk-weighted and unweighted on
    ``road``, transmissibilities) of each design with a stable LTI loop (:func:`lti_designs`), ``views``
    of its controller; the captions name the designs left out and why. None when no design is LTI."""
    from workbench.problems import ride_views

    drawn, skipped = lti_designs(best, abscissa)
    if not drawn:
        return []
    note = "; each LTI design's closed loop" + _not_drawn(skipped)
    return ride_views.plots({s: views(k) for s, k in drawn.items()}, road, note=note, colors=colors)


def response_plots(best: Mapping[str, Result], signals: Sequence[tuple[str, str]], caption: str,
                   colors: Mapping[str, str]) -> list[LinePlot]:
    """One plot per ``(signal, unit)`` of the designs' time responses (``Design.time_response``), captioned
    ``caption.format(signal=...)``; none when no design has a response."""
    responses = {s: r.design.time_response for s, r in best.items()
                 if r.design is not None and r.design.time_response is not None}
    if not responses:
        return []
    return [LinePlot(_sentence(caption.format(signal=signal.replace("_", " "))),
                     {s: Curve(r.t, r.signals[signal]) for s, r in responses.items()},
                     xlabel="time (s)", ylabel=f"{signal.replace('_', ' ')} ({unit})", xscale="linear",
                     yscale="linear",
                     colors=colors)
            for signal, unit in signals]


def _sentence(text: str) -> str:
    """``text`` with its first letter capitalised (a caption that starts with a signal's name)."""
    return text[:1].upper() + text[1:]


def mu_plot(best: Mapping[str, Result], analysis: str, colors: Mapping[str, str]) -> LinePlot | None:
    """The designs' robust-performance μ over frequency (``Design.mu``): the upper bound solid, the lower
    bound dashed in the design's colour where it was computed, and the line μ = 1 (below it at every
    frequency the performance holds for the whole uncertainty set), captioned with ``analysis`` (the
    uncertainty and the upper bound's method); None when no design has a curve."""
    mus = {s: r.design.mu for s, r in best.items() if r.design is not None and r.design.mu is not None}
    if not mus:
        return None
    curves, cmap = {}, {}
    for s, mu in mus.items():
        curves[f"{s} upper"] = Curve(mu.omega, mu.rp_upper)
        cmap[f"{s} upper"] = cmap[f"{s} lower"] = colors.get(s, series_style(s).color)
        if mu.rp_lower is not None:
            curves[f"{s} lower"] = Curve(mu.omega, mu.rp_lower, "dashed")
    omega = np.concatenate([mu.omega for mu in mus.values()])
    curves["μ = 1"] = Curve([omega.min(), omega.max()], [1.0, 1.0], "reference")
    caption = (f"Robust performance μ over frequency ({analysis}): upper bound solid, lower bound dashed "
               "(certified by an explicit Δ at each frequency: μ lies between them); a design whose upper "
               "bound stays below μ = 1 at every frequency keeps its performance for every plant of the set.")
    return LinePlot(caption, curves, xlabel="frequency (rad/s)", ylabel="μ (RP)", yscale="linear",
                    colors=cmap)


def sigma_plot(best: Mapping[str, Result], abscissa: str, setup: ControlSetup, colors: Mapping[str, str],
               omega: np.ndarray = SIGMA_OMEGA) -> LinePlot | None:
    """The largest and the smallest non-zero singular value (dB) over ``omega`` of the weighted closed loop
    ``F_l(P, K)`` (``P = setup.plant``: the design plant's disturbances to its weighted performance outputs;
    the σ_max peak is the loop's H∞ norm) of each design with a stable LTI loop (:func:`lti_designs`, the
    others named in the caption), in the design's colour: σ_max solid, σ_min dashed
    (:func:`workbench.control.robust.singular_values`; :func:`smallest_nonzero`: the loops have fewer
    independent channels than disturbances). None when no design is LTI."""
    import control

    from workbench.control.hinf import lower_lft
    from workbench.control.robust import singular_values

    drawn, skipped = lti_designs(best, abscissa)
    if not drawn:
        return None
    curves, cmap = {}, {}
    for s, k in drawn.items():
        sv = singular_values(lower_lft(setup.plant, control.ss(k.system()), setup.nmeas, setup.ncon), omega)
        curves[f"{s} σ_max"] = Curve(omega, 20 * np.log10(sv[:, 0]))
        smallest, rank = smallest_nonzero(sv)
        if (rank > 1).any():  # of a rank-one loop σ_min is σ_max
            curves[f"{s} σ_min"] = Curve(omega, 20 * np.log10(np.where(rank > 1, smallest, np.nan)), "dashed")
        cmap[f"{s} σ_max"] = cmap[f"{s} σ_min"] = colors.get(s, series_style(s).color)
    inputs, outputs = setup.plant.ninputs - setup.ncon, setup.plant.noutputs - setup.nmeas
    caption = (f"Singular values of each design's weighted closed loop F_l(P, K): the H∞ design plant's "
               f"{inputs} disturbances to its {outputs} weighted performance outputs; σ_max solid, σ_min "
               "dashed (the smallest not zero to rounding, above −200 dB re σ_max: the loops have fewer "
               "independent channels than disturbances); the peak of σ_max is the design's nominal weighted "
               "H∞ norm on the spec's weights (0 dB = 1)")
    return LinePlot(caption + _not_drawn(skipped) + ".", curves, xlabel="frequency (rad/s)",
                    ylabel="singular value (dB)", yscale="linear", colors=cmap)


def smallest_nonzero(sv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row of singular values ``sv`` (``(n_ω, k)``, largest first): the smallest above
    :data:`SIGMA_FLOOR` σ_max, and how many are (the numerical rank)."""
    rank = np.count_nonzero(sv > SIGMA_FLOOR * sv[:, :1], axis=1)
    return sv[np.arange(sv.shape[0]), np.maximum(rank, 1) - 1], rank


def mu_metrics(uncertain: UncertainPlant, controller: control.LTI, omega: np.ndarray,
               upper: Any = "balanced") -> tuple[dict[str, float], MuCurve | None]:
    """``mu_rs_peak`` and ``mu_rp_peak`` of ``u = K y`` on ``uncertain`` over ``omega`` (∞ when the nominal
    loop is unstable) and the curve with its robust-performance lower bound (None then):
    :func:`workbench.control.robust.loop_mu`."""
    from workbench.control.robust import loop_mu

    curves = loop_mu(controller, uncertain, omega, upper)
    if curves is None:
        return {"mu_rs_peak": math.inf, "mu_rp_peak": math.inf}, None
    return ({"mu_rs_peak": float(np.max(curves.rs_upper)), "mu_rp_peak": float(np.max(curves.rp_upper))},
            MuCurve(omega, rs_upper=curves.rs_upper, rp_upper=curves.rp_upper, rp_lower=curves.rp_lower))
