"""The page of a surrogate study: how well each kind of model predicts each output on data it was not
fitted on, which kind is kept, and how its predictions lie against the data (:func:`fitting_page`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.figures import Curve, Figure, LinePlot
from workbench.fitting import Fitted
from workbench.report.formatting import display_unit, format_unit


@dataclass(frozen=True)
class KindRow:
    """One kind's scores on one output (display units): the repeats' validation RMSE (mean, sd) and
    R² (mean), the final model's test RMSE and R², and the seconds it took."""

    kind: str
    val_rmse: float
    val_rmse_sd: float
    val_r2: float
    test_rmse: float
    test_r2: float
    seconds: float
    best: bool


@dataclass(frozen=True)
class OutputFit:
    output: str
    unit: str
    best: str
    rows: list[KindRow]


@dataclass(frozen=True)
class FittingPage:
    """What :file:`surrogate.html` shows."""

    fitted: Fitted
    outputs: list[OutputFit]
    repeats: int
    figures: list[Figure]


def fitting_page(fitted: Fitted) -> FittingPage:
    """The page of ``fitted`` (see the module docstring)."""
    family = fitted.spec.build().family
    outputs, figures = [], []
    repeats = 0
    for name, t in fitted.trainings.items():
        unit = family.output(name).unit
        shown, factor = display_unit(unit)
        rows = []
        for r in t.results:
            spread = r.validation.val_spread
            repeats = len(r.validation.val)
            rows.append(KindRow(r.kind, spread.rmse.mean * factor, spread.rmse.sd * factor, spread.r2.mean,
                                r.final.test.rmse * factor, r.final.test.r2, r.wall_time, r.kind == t.best))
        outputs.append(OutputFit(name, shown, t.best, rows))
        best = t.result(t.best)
        y = fitted.Y[name] * factor
        predicted = np.asarray(best.model.predict(fitted.X)) * factor
        test = np.asarray(t.final_split.test)
        label = format_unit(shown) or "1"
        lo, hi = float(min(y.min(), predicted.min())), float(max(y.max(), predicted.max()))
        figures.append(LinePlot(
            f"{name}: the kept {t.best} model's predictions against the data, the final split's test points "
            "(never fitted on) apart; on the diagonal the model is exact.",
            {"fitted on": Curve(np.delete(y, test), np.delete(predicted, test), "markers"),
             "test": Curve(y[test], predicted[test], "markers"),
             "exact": Curve([lo, hi], [lo, hi], "reference")},
            xlabel=f"{name}, data ({label})", ylabel=f"{name}, predicted ({label})", xscale="linear",
            yscale="linear"))
    return FittingPage(fitted, outputs, repeats, figures)
