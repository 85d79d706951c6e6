"""Training surrogates of every kind (workbench.surrogates.training): accuracy on a smooth tractive-efficiency
-like surface, the reported spreads and the best kind against NumPy, the final refit, the SVR grid choice
against scikit-learn's SVR, determinism in the seed, and refusals."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.metrics import mean_absolute_error, mean_squared_error, r2_score
from sklearn.svm import SVR as SklearnSVR

from workbench.doe import scaled, unit_points
from workbench.surrogates import io
from workbench.surrogates.anfis import fit_anfis
from workbench.surrogates.training import (
    ANFISOptions,
    GPOptions,
    MLPOptions,
    SVROptions,
    TSFuzzyOptions,
    train,
)
from workbench.surrogates.validation import splits

pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")

LOWER, UPPER = [0.05, 2.0, 0.1], [0.5, 5.0, 0.3]
INPUTS = ("slip", "load", "shear_modulus")
N, REPEATS, SEED = 160, 3, 0


def _efficiency(X: np.ndarray) -> np.ndarray:
    """A tractive-efficiency-like surface: the Janosi–Hanamoto build-up of traction ``1 - exp(-s/K)``
    times the speed ratio ``1 - s``, over a load-dependent rolling-resistance factor."""
    s, w, k = X.T
    return (1.0 - s) * (1.0 - np.exp(-s / k)) / (1.0 + 0.1 * w)


@pytest.fixture(scope="module")
def data() -> tuple[np.ndarray, np.ndarray]:
    X = scaled(unit_points("sobol", 3, 256, seed=0)[:N], LOWER, UPPER)
    return X, _efficiency(X)


@pytest.fixture(scope="module")
def training(data):
    X, y = data
    return train(X, y, INPUTS, "tractive_efficiency", repeats=REPEATS, seed=SEED)


# Test R² on 1000 new points (Halton, not the training design). The surface is smooth but has a knee
# (s/K from 0.17 to 5); measured: GP 0.99999, MLP 0.9999, ANFIS 0.9995, SVR 0.999, TS fuzzy (3 rules,
# the coarsest model) 0.997. Every kind must reach 0.99, i.e. explain all but 1 % of the variance.
R2_REQUIRED = 0.99


@pytest.mark.parametrize("kind", io.KINDS)
def test_every_kind_reaches_the_stated_test_r2(kind, training, data):
    X_new = scaled(unit_points("halton", 3, 1000, seed=5), LOWER, UPPER)
    r = training.result(kind)
    assert r2_score(_efficiency(X_new), r.model.predict(X_new)) > R2_REQUIRED
    assert r.final.test.r2 > R2_REQUIRED and r.validation.test_spread.r2.mean > R2_REQUIRED
    assert r.wall_time > 0.0


@pytest.mark.parametrize("kind", io.KINDS)
def test_the_final_test_scores_are_scikit_learns_on_the_final_splits_test_rows(kind, training, data):
    """The final split is the (repeats + 1)-th of the seed's splits, and the final model's test scores are
    sklearn.metrics of its predictions on those rows (rtol 1e-12: sums of ~25 squares, reordered)."""
    X, y = data
    final = splits(N, (0.7, 0.15, 0.15), REPEATS + 1, SEED)[-1]
    for part in ("train", "val", "test"):
        np.testing.assert_array_equal(getattr(training.final_split, part), getattr(final, part))
    r = training.result(kind)
    y_hat = r.model.predict(X[final.test])
    got = r.final.test
    assert got.n == final.test.size
    np.testing.assert_allclose([got.mse, got.rmse, got.mae, got.r2],
                               [mean_squared_error(y[final.test], y_hat),
                                np.sqrt(mean_squared_error(y[final.test], y_hat)),
                                mean_absolute_error(y[final.test], y_hat), r2_score(y[final.test], y_hat)],
                               rtol=1e-12)


@pytest.mark.parametrize("kind", io.KINDS)
def test_the_reported_spreads_are_numpys_over_the_per_repeat_scores(kind, training):
    v = training.result(kind).validation
    assert len(v.train) == len(v.val) == len(v.test) == REPEATS
    for runs, spread in ((v.train, v.train_spread), (v.val, v.val_spread), (v.test, v.test_spread)):
        for figure in ("mse", "rmse", "mae", "r2"):
            values = np.array([getattr(s, figure) for s in runs])
            got = getattr(spread, figure)
            # the same sums in another order: round-off of a few ulp
            np.testing.assert_allclose([got.mean, got.sd, got.min, got.max],
                                       [values.mean(), values.std(ddof=1), values.min(), values.max()],
                                       rtol=1e-12)


def test_the_best_kind_has_the_lowest_mean_validation_rmse(training):
    kinds = [r.kind for r in training.results]
    assert kinds == list(io.KINDS)
    means = [np.mean([s.rmse for s in r.validation.val]) for r in training.results]
    assert training.best == kinds[int(np.argmin(means))]
    assert training.trained().kind == training.best


def test_the_final_models_are_refitted_on_training_and_validation_rows(training, data):
    """ANFIS and the GP: the final model is what fitting the final split's training and validation rows
    together gives (ANFIS's hybrid learning is deterministic: equal bit for bit); the GP holds those rows."""
    X, y = data
    rows = np.sort(np.r_[training.final_split.train, training.final_split.val])
    by_hand = fit_anfis(X[rows], y[rows], 2, ANFISOptions().epochs)
    np.testing.assert_array_equal(training.result("anfis").model.predict(X), by_hand.predict(X))
    gp = training.result("gp").model
    np.testing.assert_array_equal(gp.regressor.X_train_, gp.x_scaling.forward(X[rows]))


def test_the_svr_sweeps_its_grids_as_scikit_learns_svr_would(training, data):
    """On the final split, the sweep of the module docstring (C, then ε, then γ, each over its default grid
    at the best values so far) redone with scikit-learn's SVR (LIBSVM) on the same normalised inputs ends
    at the (C, ε, γ) the refitted model carries. LIBSVM and our OSQP dual agree to ~1e-5 in the
    predictions; at every step the best value's validation RMSE is more than 1 % below the next (checked),
    so both make the same choices."""
    X, y = data
    tr, va = training.final_split.train, training.final_split.val
    lo, hi = X[tr].min(axis=0), X[tr].max(axis=0)

    def normalised(A):
        return 2.0 * (A - lo) / (hi - lo) - 1.0

    sd, scale = y[tr].std(), 1.0 / (3 * normalised(X[tr]).var())

    def rmse(point):
        C, eps, g = point
        model = SklearnSVR(kernel="rbf", C=C * sd, epsilon=eps * sd, gamma=g * scale, tol=1e-10,
                           shrinking=False).fit(normalised(X[tr]), y[tr])
        return np.sqrt(mean_squared_error(y[va], model.predict(normalised(X[va]))))

    grid = SVROptions()
    best = (grid.C[0], grid.epsilon[0], grid.gamma[0])
    for axis, values in enumerate((grid.C, grid.epsilon, grid.gamma)):
        table = sorted((rmse(p), p) for p in (best[:axis] + (v,) + best[axis + 1:] for v in values))
        assert table[1][0] > 1.01 * table[0][0], table
        best = table[0][1]
    ours = training.result("svr").model
    np.testing.assert_allclose([ours.C, ours.epsilon, ours.kernel.gamma],
                               [best[0] * sd, best[1] * sd, best[2] * scale], rtol=1e-12)


def test_a_trained_surrogate_carries_the_final_scores_and_round_trips(training, data):
    X, _ = data
    t = training.trained("ts_fuzzy")
    assert (t.kind, t.output, t.inputs) == ("ts_fuzzy", "tractive_efficiency", INPUTS)
    assert t.scores == training.result("ts_fuzzy").final
    back = io.loads(io.dumps({t.output: t}))[t.output]
    np.testing.assert_array_equal(back.model.predict(X), t.model.predict(X))
    with pytest.raises(ValueError, match="kind 'knn' was not trained"):
        training.trained("knn")


FAST = {"mlp": MLPOptions(candidates=((3,),), inits=1, epochs=50), "ts_fuzzy": TSFuzzyOptions(maxiter=10),
        "anfis": ANFISOptions(epochs=10)}


def test_the_same_seed_gives_the_same_training_and_another_seed_another(data):
    X, y = data
    kinds = tuple(FAST)

    def run(seed):
        return train(X[:80], y[:80], INPUTS, "eta", kinds=kinds, repeats=2, seed=seed, options=FAST)

    a, b, c = run(3), run(3), run(4)
    for kind in kinds:
        assert a.result(kind).validation.val == b.result(kind).validation.val
        np.testing.assert_array_equal(a.result(kind).model.predict(X), b.result(kind).model.predict(X))
        assert a.result(kind).validation.val != c.result(kind).validation.val
    assert not np.array_equal(a.final_split.test, c.final_split.test)


@pytest.mark.parametrize(("change", "message"), [
    ({"kinds": ("mlp", "knn")}, r"kinds \['mlp', 'knn'\]: allowed one or more distinct of mlp, svr"),
    ({"kinds": ("gp", "gp")}, "allowed one or more distinct"),
    ({"kinds": ()}, "allowed one or more distinct"),
    ({"n": 5}, "5 points leave 1 for training after 2 validation and 2 test points"),
    ({"nan": True}, r"y has shape \(80,\): allowed finite"),
    ({"inputs": ("slip", "load")}, "allowed 3 distinct names, one per column of X"),
    ({"inputs": ("slip", "slip", "k")}, "allowed 3 distinct names"),
    ({"output": ""}, "output '': allowed a non-empty name"),
    ({"options": {"anfis": GPOptions()}}, r"options\['anfis'\] is a GPOptions: allowed a ANFISOptions"),
    ({"options": {"svr": SVROptions()}}, "options for 'svr': allowed options of the kinds trained"),
    ({"repeats": 1}, r"repeats = 1: allowed an integer ≥ 2"),
    ({"fractions": (0.5, 0.3, 0.3)}, "summing to 1"),
])
def test_bad_input_is_refused_with_one_line(change, message, data):
    X, y = data[0][:80], data[1][:80].copy()
    n = change.pop("n", 80)
    if change.pop("nan", False):
        y[7] = np.nan
    arguments = {"inputs": INPUTS, "output": "eta", "kinds": ("anfis",), "repeats": 2} | change
    with pytest.raises(ValueError, match=message) as exc:
        train(X[:n], y[:n], **arguments)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(("make", "message"), [
    (lambda: MLPOptions(candidates=()), "candidates = \\(\\): allowed a non-empty tuple"),
    (lambda: MLPOptions(activation="relu"), "activation 'relu'"),
    (lambda: SVROptions(C=(1.0, -1.0)), "C = \\(1.0, -1.0\\): allowed a non-empty tuple of finite numbers"),
    (lambda: ANFISOptions(mfs_per_input=0), "mfs_per_input = 0: allowed an integer ≥ 1"),
    (lambda: TSFuzzyOptions(rules=2.5), "rules = 2.5"),
    (lambda: GPOptions(restarts=-1), "restarts = -1: allowed an integer ≥ 0"),
])
def test_bad_options_are_refused_with_one_line(make, message):
    with pytest.raises(ValueError, match=message):
        make()
