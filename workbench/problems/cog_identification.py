"""Centre-of-gravity identification from weighbridge readings (book Sec. 3 intro, Eq. 3.3–3.6).

The readings (a CSV file next to the spec, ``docs/cog.md``) are axle, side or wheel loads
measured level and with one axle or side lifted, each with its standard deviation. Every
reading is linear in the moments ``β = (m, m x_G, m y_G, m z_G)``: ``v = A β``
(:func:`workbench.models.cog.design_matrix`). The unknowns ``(mass, x_G, y_G, z_G)`` are
decision variables and the weighted sum of squared residuals ``χ² = Σ ((A β − v)/σ)²`` is the
objective, so every solver can fit them; the ``cog.wls`` estimator solves the weighted least
squares directly and adds the standard errors, the confidence ellipsoid and the
identifiability check (:func:`workbench.models.cog.estimate_cog`). The report's "Estimate" section
(:meth:`CogIdentification.design_section`) shows that estimate: a table of values, standard errors and
intervals, the fit and identifiability, the correlation matrix, the residual of every reading and each
solver's best fit in standard errors of the estimate.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench.figures import Column, Curve, DesignRow, DesignSection, LinePlot, MatrixTable
from workbench.models import backend as bk
from workbench.models.stability import UNKNOWNS, VehicleGeometry
from workbench.problems.base import (
    FRACTION,
    NON_NEGATIVE,
    OPEN_FRACTION,
    POSITIVE,
    REAL,
    EstimatorFamily,
    Output,
    Parameter,
    Problem,
)

if TYPE_CHECKING:  # SciPy's statistics load when a CoG is estimated, not when the CLI starts
    from workbench.models import cog
    from workbench.result import Result


def _readings_file(text: Any) -> str:
    """Check the readings CSV (every row) at load time; the path is kept."""
    from pathlib import Path

    from workbench.models import cog

    path = Path(str(text))
    if not path.is_file():
        raise ValueError(f"{path}: {'is a directory' if path.is_dir() else 'no such file'}; "
                         "expected a CSV of readings (docs/cog.md)")
    try:
        cog.read_readings(path)
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) else exc
        raise ValueError(f"{path}: cannot read: {why}") from None
    return str(path)


@lru_cache(maxsize=16)
def _readings(path: str, mtime: float) -> cog.Readings:
    from workbench.models import cog

    return cog.read_readings(path)


def readings(values: Mapping[str, Any]) -> cog.Readings:
    """The spec's readings (parsed once per file version)."""
    from pathlib import Path

    path = str(values["readings"])
    return _readings(path, Path(path).stat().st_mtime)


def geometry(values: Mapping[str, Any]) -> VehicleGeometry:
    return VehicleGeometry(wheelbase=float(values["wheelbase"]), track_front=float(values["track_front"]),
                           track_rear=float(values["track_rear"]), radius_front=float(values["radius_front"]),
                           radius_rear=float(values["radius_rear"]),
                           roll_share_front=float(values["roll_share_front"]))


class CogIdentification(EstimatorFamily):
    name = "cog_identification"
    description = "Mass and centre of gravity from weighbridge readings by weighted least squares"
    equations = "Eq. 3.3–3.6 (axle loads level and tilted)"
    parameters = (
        Parameter("readings", "cog_readings.csv", "", "CSV of readings next to the spec: kind, axis, "
                  "angle_deg, value_N, sd_N (docs/cog.md)", parse=_readings_file, file=True),
        Parameter("wheelbase", 2.5, "m", "axle spacing L", domain=POSITIVE),
        Parameter("track_front", 1.6, "m", "front track width", domain=POSITIVE),
        Parameter("track_rear", 1.6, "m", "rear track width", domain=POSITIVE),
        Parameter("radius_front", 0.0, "m", "front loaded wheel radius (axle height; 0: the book's Eq. 3.5)",
                  domain=NON_NEGATIVE),
        Parameter("radius_rear", 0.0, "m", "rear loaded wheel radius", domain=NON_NEGATIVE),
        Parameter("roll_share_front", 0.5, "", "front axle's share of the roll moment (0.5: equal tracks on "
                  "equal tyre springs; 0: a pivoting front axle)", domain=FRACTION),
        Parameter("confidence", 0.95, "", "confidence level of the reported regions", domain=OPEN_FRACTION),
        Parameter("mass", 4000.0, "kg", "total mass m", domain=POSITIVE),
        Parameter("x_G", 1.0, "m", "CoG ahead of the rear axle", domain=REAL),
        Parameter("y_G", 0.0, "m", "CoG left of the centre line", domain=REAL),
        Parameter("z_G", 0.8, "m", "CoG height above the ground", domain=NON_NEGATIVE),
    )
    outputs = (
        Output("chi_square", "", "Σ ((predicted − measured) / σ)² over the readings"),
        Output("reduced_chi_square", "", "χ² / (readings − 4): about 1 when the stated σ are right"),
        Output("max_normalised_residual", "", "largest |predicted − measured| / σ"),
    )

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        from workbench.models import cog

        r = readings(values)
        a = cog.design_matrix(r, geometry(values))
        m, x, y, z = (values[k] for k in UNKNOWNS)
        beta = [m, m * x, m * y, m * z]
        if any(bk.is_symbolic(b) for b in beta):
            import casadi as ca

            residual = (ca.mtimes(ca.DM(a), ca.vertcat(*beta)) - ca.DM(r.value)) / ca.DM(r.sd)
            chi2 = ca.sumsqr(residual)
            worst = ca.mmax(ca.fabs(residual))
        else:
            b = np.column_stack(np.broadcast_arrays(*[np.atleast_1d(np.asarray(v, float)) for v in beta]))
            residual = (b @ a.T - r.value) / r.sd
            chi2 = np.sum(residual ** 2, axis=-1)
            worst = np.max(np.abs(residual), axis=-1)
        return {"chi_square": chi2, "reduced_chi_square": chi2 / max(len(r.value) - 4, 1),
                "max_normalised_residual": worst}

    def estimate(self, problem: Problem) -> cog.CogEstimate:
        """The weighted least-squares estimate with its covariance (raises ValueError if unidentifiable)."""
        from workbench.models import cog

        v = problem.parameters
        return cog.estimate_cog(readings(v), geometry(v), level=float(v["confidence"]))

    def design_section(self, problem: Problem, results: Any) -> DesignSection | None:
        """The estimator's page: the estimate table (value, standard error, confidence interval, relative
        standard error of each unknown), the goodness of fit and identifiability, the correlation
        matrix and the residual of every reading (normalised and in N, ±3σ lines, suspects marked)."""
        from workbench.models import cog

        try:
            est = self.estimate(problem)
        except cog.UnidentifiableDesign as exc:
            level = float(problem.parameters["confidence"])
            return DesignSection(f"No estimate: {exc}", estimate_columns(level), (), title="Estimate",
                                 row_heading="Unknown", transpose=False)
        r = readings(problem.parameters)
        solvers = solver_table(est, results)
        return DesignSection(estimate_intro(est), estimate_columns(est.level), estimate_rows(est),
                             (fit_table(est), correlation_table(est), *residual_plots(r, est),
                              *([solvers] if solvers else [])), title="Estimate", row_heading="Unknown",
                             transpose=False)

    def figures(self, problem: Problem, x_best: Mapping[str, float]) -> list[LinePlot]:
        """Side and plan views with the confidence ellipse and their close-ups in mm (equal aspect,
        so an ellipse keeps its shape); the estimate's own numbers are in :meth:`design_section`."""
        from workbench.models import cog

        v = {**problem.parameters, **x_best}
        g = geometry(v)
        try:
            est = self.estimate(problem)
        except cog.UnidentifiableDesign:  # no ellipse to draw; the estimator's page says why
            return []
        level = f"{100 * est.level:g} %"
        ellipse_label = f"{level} confidence ellipse"
        se = dict(zip(UNKNOWNS, est.std_errors, strict=True))
        out = []
        for names, title in ((("x_G", "z_G"), "Side view"), (("x_G", "y_G"), "Plan view")):
            ell = est.ellipse(names)
            b = ell.boundary(200)
            curves = {ellipse_label: Curve(b[:, 0], b[:, 1])}
            if names[1] == "z_G":
                curves["ground"] = Curve([-0.5, g.wheelbase + 0.5], [0.0, 0.0], "reference")
                marks = {"axle centres": Curve([0.0, g.wheelbase], [g.radius_rear, g.radius_front],
                                               "highlight")}
            else:
                curves["rear axle"] = Curve([0.0, 0.0], np.array([-1, 1]) * g.track_rear / 2)
                curves["front axle"] = Curve([g.wheelbase] * 2, np.array([-1, 1]) * g.track_front / 2)
                marks = {"wheels": Curve([0.0, 0.0, g.wheelbase, g.wheelbase],
                                         [-g.track_rear / 2, g.track_rear / 2, -g.track_front / 2,
                                          g.track_front / 2], "highlight")}
            curves = {**curves, "estimate": Curve([ell.centre[0]], [ell.centre[1]], "highlight"), **marks}
            out.append(LinePlot(
                f"{title} of the vehicle: the estimate ({names[0]} = {ell.centre[0]:.4g} ± "
                f"{se[names[0]]:.2g} m, {names[1]} = {ell.centre[1]:.4g} ± {se[names[1]]:.2g} m, one "
                f"standard error) and its {level} confidence ellipse.",
                curves, xlabel=f"{names[0]} (m)", ylabel=f"{names[1]} (m)", xscale="linear", yscale="linear",
                equal_aspect=True))
            mm = (b - ell.centre) * 1e3
            out.append(LinePlot(
                f"{title}, close-up: the {level} confidence ellipse around the estimate, in mm "
                f"(semi-axes {1e3 * ell.semi_axes[0]:.3g} and {1e3 * ell.semi_axes[1]:.3g} mm).",
                {ellipse_label: Curve(mm[:, 0], mm[:, 1]), "estimate": Curve([0.0], [0.0], "highlight")},
                xlabel=f"{names[0]} − {ell.centre[0]:.4g} m (mm)",
                ylabel=f"{names[1]} − {ell.centre[1]:.4g} m (mm)", xscale="linear", yscale="linear",
                equal_aspect=True))
        return out


# ------------------------------------------------------------------------------ the estimator's page

OUTLIER_SIGMAS = 3.0
"""A reading whose residual exceeds this many of its standard deviations is suspect (|r/σ| > 3 happens
by chance with probability 0.27 % per reading under Gaussian noise)."""
ATTITUDES = {"level": "level", "pitch_front_up": "front lifted", "pitch_rear_up": "rear lifted",
             "roll_left_up": "side lifted", "roll_right_up": "side lifted"}
"""The weighing a reading comes from (a reading's ``axis``), one marker series per kind in the residual
plots, each a fixed colour of the report's cycle (the same in both plots and every report)."""
_ATTITUDE_COLORS = {"level": "C0", "front lifted": "C1", "rear lifted": "C2", "side lifted": "C3"}
_UNITS = {"mass": "kg", "x_G": "m", "y_G": "m", "z_G": "m"}


def estimate_columns(level: float) -> tuple[Column, ...]:
    """The estimate table's columns: value, standard error, the ``level`` interval and the relative
    standard error (the unknowns' units are in the row names)."""
    pct = f"{100 * level:g} %"
    return (Column("estimate", "Estimate"), Column("std_error", "Standard error"),
            Column("lower", f"{pct} interval, lower"), Column("upper", f"{pct} interval, upper"),
            Column("relative", "Relative standard error", "%"))


def estimate_rows(est: cog.CogEstimate) -> tuple[DesignRow, ...]:
    """One row per unknown, ``"mass (kg)"``, ``"x_G (m)"``, …: estimate, standard error, the interval
    of :meth:`~workbench.models.cog.CogEstimate.intervals` and ``100 se / |estimate|``."""
    ci = est.intervals()
    with np.errstate(divide="ignore"):
        relative = 100 * est.std_errors / np.abs(est.values)
    return tuple(DesignRow(f"{name} ({_UNITS[name]})",
                           {"estimate": est.values[i], "std_error": est.std_errors[i], "lower": ci[i, 0],
                            "upper": ci[i, 1], "relative": relative[i]})
                 for i, name in enumerate(UNKNOWNS))


def _suspects(est: cog.CogEstimate) -> np.ndarray:
    """Indices of the readings whose normalised residual exceeds :data:`OUTLIER_SIGMAS`."""
    return np.flatnonzero(np.abs(est.normalised) > OUTLIER_SIGMAS)


def estimate_intro(est: cog.CogEstimate) -> str:
    """What the estimate is, how its uncertainty was found, and the verdict on the fit."""
    from scipy import stats

    n, level = len(est.normalised), f"{100 * est.level:g} %"
    z = stats.norm.ppf((1 + est.level) / 2)
    if not np.isfinite(est.p_value):
        fit = f"no goodness-of-fit test with {n} readings for 4 unknowns"
    elif est.p_value < 1e-3:
        fit = "the residuals are too large for the stated σ (p < 0.001): a σ is too small or a reading is bad"
    elif est.p_value > 1 - 1e-3:
        fit = "the residuals are too small for the stated σ (p > 0.999): the σ are overstated"
    else:
        fit = "the stated σ and the model are consistent with the residuals"
    suspects = len(_suspects(est))
    ident = est.identifiability
    identified = (f"All unknowns identifiable: condition number κ = {ident.condition_number:.3g} ≤ "
                  f"{ident.threshold:g}." if ident.ok else f"Warning: {ident.message}.")
    return (f"The estimate of the cog.wls estimator, whichever solvers ran: weighted least squares on {n} "
            "weighbridge readings (linear WLS in the moments, then "
            f"Levenberg–Marquardt on (m, x_G, y_G, z_G)). Standard errors from the Gauss–Newton covariance "
            f"(JᵀWJ)⁻¹ with the stated σ, not rescaled by χ²/dof, so the {level} intervals are normal, "
            f"θ̂ ± {z:.3g} se (Student's t would apply to σ estimated from the residuals). "
            f"χ² = {est.chi2:.4g} on {est.dof} degrees of freedom, p = {est.p_value:.2g}: {fit}; "
            f"{suspects or 'no'} reading{'' if suspects == 1 else 's'} beyond ±{OUTLIER_SIGMAS:g}σ. "
            f"{identified}")


def fit_table(est: cog.CogEstimate) -> MatrixTable:
    """χ², its degrees of freedom, χ²/dof, the p-value, the identifiability condition number and the
    number of readings beyond ±3σ, as a one-column table."""
    ident = est.identifiability
    rows = {"χ² = Σ ((measured − fitted)/σ)²": est.chi2, "degrees of freedom (readings − 4)": est.dof,
            "reduced χ² = χ²/dof": est.chi2 / est.dof if est.dof > 0 else None,
            "p-value, P(χ²_dof ≥ χ²)": est.p_value if np.isfinite(est.p_value) else None,
            f"condition number κ of the weighted Jacobian (threshold {ident.threshold:g})":
                ident.condition_number,
            f"readings beyond ±{OUTLIER_SIGMAS:g}σ": len(_suspects(est))}
    return MatrixTable("Goodness of fit and identifiability of the estimate: χ²/dof about 1 and p neither "
                       "tiny nor near 1 when the stated σ are right; κ is the ratio of the standard errors "
                       "of the worst- and best-determined dimensionless combinations of the unknowns "
                       "(docs/cog.md).", tuple(rows), ("value",), tuple((v,) for v in rows.values()))


def correlation_table(est: cog.CogEstimate) -> MatrixTable:
    """The estimate's correlation matrix (:attr:`~workbench.models.cog.CogEstimate.correlation`)."""
    corr = est.correlation
    i, j = np.unravel_index(np.argmax(np.abs(corr - np.eye(4))), corr.shape)
    return MatrixTable(f"Correlation of the estimated unknowns, D⁻¹CD⁻¹ of the Gauss–Newton covariance C "
                       f"(D: the standard errors); the strongest pair is {UNKNOWNS[i]}–{UNKNOWNS[j]}, "
                       f"{corr[i, j]:+.2f} (their errors go together).",
                       UNKNOWNS, UNKNOWNS, tuple(map(tuple, corr)))


def solver_table(est: cog.CogEstimate, results: Sequence[Result]) -> MatrixTable | None:
    """Each solver's best fit (least χ²) against the estimate: its distance from the estimate in
    standard errors per unknown and ``Δχ² = χ²(x) − χ²(θ̂)``; None without a run that has a fit."""
    best: dict[str, Result] = {}
    for r in results:
        if r.ok and set(UNKNOWNS) <= set(r.x) and "chi_square" in r.outputs and \
                (r.solver not in best or r.outputs["chi_square"] < best[r.solver].outputs["chi_square"]):
            best[r.solver] = r
    if not best:
        return None
    from scipy import stats

    rows = tuple((*((r.x[k] - v) / s for k, v, s in zip(UNKNOWNS, est.values, est.std_errors)),
                  r.outputs["chi_square"] - est.chi2) for r in best.values())
    return MatrixTable(f"Each solver's best fit against the estimate: (x − θ̂)/se per unknown and "
                       f"Δχ² = χ²(x) − χ²(θ̂); Δχ² below χ²₄({est.level:g}) = "
                       f"{stats.chi2.ppf(est.level, 4):.3g} puts the point inside the joint "
                       f"{100 * est.level:g} % confidence region: the readings cannot tell it from the "
                       "estimate, even where the optimiser stopped short of the least χ².",
                       tuple(best), (*(f"{k} (se)" for k in UNKNOWNS), "Δχ²"), rows)


def residual_plots(r: cog.Readings, est: cog.CogEstimate) -> list[LinePlot]:
    """The residual of every reading against its CSV row, normalised by its σ and in N: one marker
    series per weighing (:data:`ATTITUDES`), never joined; ``±3σ`` reference lines and the readings
    beyond them marked ``beyond ±3σ``, so a bad reading is traced to its row and weighing."""
    group = np.array([ATTITUDES[a] for a in r.axis])
    suspect = _suspects(est)
    k = f"±{OUTLIER_SIGMAS:g}σ"
    named = ", ".join(f"row {r.row[i]} ({r.kind[i]}, {group[i]}, {est.normalised[i]:+.2g}σ)" for i in suspect)
    beyond = f"beyond {k}: {named}" if named else f"none beyond {k}"
    lo, hi = r.row.min() - 0.5, r.row.max() + 0.5
    order = np.argsort(r.row)
    # ±3σ_i as a step over the readings (a straight line when every σ is the same)
    step_x = np.column_stack([r.row[order] - 0.5, r.row[order] + 0.5]).ravel()
    step_y = np.repeat(OUTLIER_SIGMAS * r.sd[order], 2)
    plots = []
    for values, ylabel, band, what in (
            (est.normalised, "(measured − fitted) / σ",
             Curve([lo, hi, np.nan, hi, lo], OUTLIER_SIGMAS * np.array([1, 1, np.nan, -1, -1]), "reference"),
             "in units of its stated σ"),
            (est.residuals, "measured − fitted (N)", Curve(np.concatenate([step_x, [np.nan], step_x[::-1]]),
                                                           np.concatenate([step_y, [np.nan], -step_y[::-1]]),
                                                           "reference"), "in N, with ±3 of its σ")):
        curves = {g: Curve(r.row[group == g], values[group == g], "markers")
                  for g in _ATTITUDE_COLORS if (group == g).any()}
        curves[k] = band
        if len(suspect):
            curves[f"beyond {k}"] = Curve(r.row[suspect], values[suspect], "highlight")
        plots.append(LinePlot(
            f"Residual of each reading at the estimate, {what}, by the weighing it comes from; {beyond}. "
            f"χ² = {est.chi2:.3g} on {est.dof} degrees of freedom, p = {est.p_value:.2g}.",
            curves, xlabel="reading (row of the readings CSV)", ylabel=ylabel, xscale="linear",
            yscale="linear", colors=_ATTITUDE_COLORS))
    return plots
