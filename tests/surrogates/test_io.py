"""Saving and loading fitted surrogates (workbench.surrogates.io): every kind rebuilt exactly from strict
JSON, canonical text, and refusals of non-finite numbers, broken files and inconsistent fields."""

from __future__ import annotations

import dataclasses
import json
import re

import casadi as ca
import numpy as np
import pytest

from workbench.doe import scaled, unit_points
from workbench.surrogates import io
from workbench.surrogates.anfis import fit_anfis
from workbench.surrogates.gp import fit_gp
from workbench.surrogates.metrics import scores
from workbench.surrogates.mlp import fit_mlp
from workbench.surrogates.svr import fit_svr
from workbench.surrogates.ts_fuzzy import fit_ts_fuzzy

pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")

LOWER, UPPER = [0.0, 10.0], [2.0, 30.0]
INPUTS = ("slip", "load")


def _f(X: np.ndarray) -> np.ndarray:
    return np.sin(2.0 * X[:, 0]) * np.exp(-X[:, 1] / 30.0) + 0.01 * X[:, 1]


@pytest.fixture(scope="module")
def models() -> dict[str, io.TrainedSurrogate]:
    X = scaled(unit_points("sobol", 2, 64, seed=0), LOWER, UPPER)
    y = _f(X)
    X_val = scaled(unit_points("halton", 2, 40, seed=1), LOWER, UPPER)
    y_val = _f(X_val)
    noisy = y + 0.01 * np.random.default_rng(2).normal(size=y.size)  # a GP with a noise level well above 0
    fits = {"mlp": fit_mlp(X, y, (4,), X_val, y_val, inits=1), "svr": fit_svr(X, y, C=10.0, epsilon=0.01),
            "anfis": fit_anfis(X, y, 2, epochs=20, X_val=X_val, y_val=y_val),
            "ts_fuzzy": fit_ts_fuzzy(X, y, 2, maxiter=10, popsize=5), "gp": fit_gp(X, noisy, restarts=0)}
    out = {}
    for kind, model in fits.items():
        s = scores(y_val, model.predict(X_val))
        out[f"out_{kind}"] = io.TrainedSurrogate(f"out_{kind}", INPUTS, model, io.Assessment(s, s), kind)
    return out


@pytest.fixture(scope="module")
def text(models) -> str:
    return io.dumps(models)


@pytest.fixture(scope="module")
def loaded(models, tmp_path_factory) -> dict[str, io.TrainedSurrogate]:
    path = io.save(tmp_path_factory.mktemp("io") / "surrogates.json", models)
    return io.load(path)


@pytest.fixture(scope="module")
def new_points() -> np.ndarray:
    # inside the training box and a margin outside it (extrapolation uses the same stored numbers)
    return scaled(unit_points("halton", 2, 200, seed=3), [-0.5, 5.0], [2.5, 35.0])


def _one_line(exc: pytest.ExceptionInfo) -> str:
    message = str(exc.value)
    assert "\n" not in message
    return message


@pytest.mark.parametrize("kind", io.KINDS)
def test_a_loaded_model_predicts_bit_for_bit_as_the_fitted_one(kind, models, loaded, new_points):
    """Every number is written as the shortest decimal that reads back as the same double, and the
    rebuilt model runs the same operations on the same numbers (the GP with its saved α, not a
    recomputed one), so predictions are equal exactly, inside and outside the training box."""
    a, b = models[f"out_{kind}"], loaded[f"out_{kind}"]
    assert type(b.model) is type(a.model) and b.model.name == a.model.name
    assert (b.output, b.inputs, b.kind, b.scores) == (a.output, a.inputs, a.kind, a.scores)
    np.testing.assert_array_equal(b.model.predict(new_points), a.model.predict(new_points))


@pytest.mark.parametrize("kind", io.KINDS)
def test_a_loaded_models_casadi_expression_equals_the_fitted_ones(kind, models, loaded, new_points):
    """The CasADi expression is built from the same numbers in the same order: exactly equal values and
    gradients."""
    x = ca.SX.sym("x", 2)

    def function(model):
        e = model.expression([x[0], x[1]])
        return ca.Function("f", [x], [e, ca.gradient(e, x)])

    fa, fb = function(models[f"out_{kind}"].model), function(loaded[f"out_{kind}"].model)
    for va, vb in zip(fa(new_points.T), fb(new_points.T)):
        np.testing.assert_array_equal(np.array(vb), np.array(va))


@pytest.mark.parametrize("kind", ["mlp", "svr", "anfis", "ts_fuzzy"])
def test_every_field_of_a_loaded_model_is_the_fitted_ones(kind, models, loaded):
    """Diagnostics too (training histories, multipliers, MF grids): the whole dataclass round-trips."""
    def flat(value, prefix=""):
        if dataclasses.is_dataclass(value):
            for f in dataclasses.fields(value):
                yield from flat(getattr(value, f.name), f"{prefix}.{f.name}")
        else:
            yield prefix, value

    a, b = dict(flat(models[f"out_{kind}"].model)), dict(flat(loaded[f"out_{kind}"].model))
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], np.ndarray):
            assert b[key].dtype == a[key].dtype, key
            np.testing.assert_array_equal(b[key], a[key], err_msg=key)
        else:
            assert b[key] == a[key] and type(b[key]) is type(a[key]), key


def test_a_loaded_gp_has_the_fitted_hyper_parameters_weights_and_predictive_sd(models, loaded, new_points):
    """θ, the training data and α are the saved numbers. The predictive sd needs the Cholesky factor of K,
    which is recomputed from them: the same LAPACK call on the same numbers, exact on one machine; the
    tolerance allows another blocking of the factorisation, a relative error of order n·eps·cond(K) in
    the variance (Higham 2002, Thm 10.3) — cond(K) is about 1e4 for this noisy fit, so 1e-9."""
    a, b = models["out_gp"].model, loaded["out_gp"].model
    assert (b.amplitude, b.noise) == (a.amplitude, a.noise) and b.noise > 1e-6
    np.testing.assert_array_equal(b.length_scales, a.length_scales)
    for name in ("X_train_", "y_train_", "alpha_"):
        np.testing.assert_array_equal(getattr(b.regressor, name), getattr(a.regressor, name))
    np.testing.assert_allclose(b.predict_sd(new_points), a.predict_sd(new_points), rtol=1e-9)


def test_the_text_is_canonical_strict_json(models, loaded, text, tmp_path):
    """Saving what was loaded gives the same bytes (a file's hash identifies its models); the text parses
    as JSON with NaN and infinities refused, is sorted and compact."""
    assert io.dumps(loaded) == text
    first, second = io.save(tmp_path / "a.json", models), io.save(tmp_path / "b.json", loaded)
    assert first.read_bytes() == second.read_bytes()

    def refuse(constant):
        raise AssertionError(f"non-strict constant {constant}")

    document = json.loads(text, parse_constant=refuse)
    assert (document["format"], document["version"]) == (io.FORMAT, io.VERSION)
    assert sorted(document["surrogates"]) == sorted(models)
    assert text == json.dumps(document, sort_keys=True, separators=(",", ":"), ensure_ascii=False) + "\n"


def test_a_model_holding_a_nan_is_not_saved(models, tmp_path):
    bad = dataclasses.replace(models["out_svr"], model=dataclasses.replace(models["out_svr"].model,
                                                                           bias=float("nan")))
    with pytest.raises(ValueError, match="non-finite") as exc:
        io.save(tmp_path / "bad.json", {"out_svr": bad})
    _one_line(exc)
    assert not (tmp_path / "bad.json").exists()


_DROP = object()


def _with(path: str, value=_DROP):
    """An edit of a saved text: the field at ``path`` (keys joined by "/") set to ``value``, or removed."""
    def edit(text: str) -> str:
        document = json.loads(text)
        *parents, last = path.split("/")
        node = document
        for key in parents:
            node = node[key]
        if value is _DROP:
            del node[last]
        else:
            node[last] = value
        return json.dumps(document)

    return edit


def _bias(replacement: str):
    return lambda t: re.sub(r'"bias":[^,}]+', f'"bias":{replacement}', t, count=1)


S = "surrogates"


@pytest.mark.parametrize(("name", "corrupt", "message"), [
    ("a NaN", _bias("NaN"), "NaN is not a JSON number"),
    ("an infinity", _bias("-Infinity"), "-Infinity is not a JSON number"),
    ("an overflow", _bias("1e999"), "the number 1e999 overflows to inf"),
    ("a truncated file", lambda t: t[:len(t) // 2], "not JSON"),
    ("an empty file", lambda t: "", "not JSON"),
    ("an unknown kind", _with(f"{S}/out_svr/kind", "rbf_net"),
     "unknown kind 'rbf_net': allowed mlp, svr, anfis, ts_fuzzy, gp"),
    ("a missing field", _with(f"{S}/out_svr/model/bias"), "surrogate 'out_svr': model: missing field 'bias'"),
    ("an unknown field", _with(f"{S}/out_mlp/model/training/extra", 1),
     "model: training: unknown field(s) 'extra'"),
    ("a wrong type", _with(f"{S}/out_gp/model/noise", "0.1"), "noise is a string: allowed a number"),
    ("a wrong array size", _with(f"{S}/out_mlp/model/training/weights/data", [1.0, 2.0]),
     "training.weights.data: allowed a flat list of"),
    ("inconsistent shapes", _with(f"{S}/out_anfis/model/widths", {"shape": [2, 4], "data": [1.0] * 8}),
     "widths has shape (2, 4): allowed (4, 2)"),
    ("more input names than inputs", _with(f"{S}/out_ts_fuzzy/inputs", ["a", "b", "c"]),
     "'out_ts_fuzzy': model: centres of shape (2, 2): allowed (R, 3)"),
    ("another version", _with("version", 2), "allowed 'workbench.surrogates' version 1"),
    ("not an object", lambda t: "[1, 2]", "the document is a list: allowed a JSON object"),
])
def test_a_broken_file_is_refused_with_one_line(name, corrupt, message, text, tmp_path):
    path = tmp_path / "broken.json"
    path.write_text(corrupt(text), encoding="utf-8")
    with pytest.raises(ValueError) as exc:
        io.load(path)
    line = _one_line(exc)
    assert line.startswith(str(path)) and message in line, line


def test_a_missing_file_is_one_line(tmp_path):
    with pytest.raises(ValueError, match="cannot be read") as exc:
        io.load(tmp_path / "absent.json")
    _one_line(exc)


def test_a_trained_surrogate_checks_its_fields(models):
    svr = models["out_svr"]
    with pytest.raises(ValueError, match="the mlp surrogate of 'out_svr' is a SVR: allowed a MLP"):
        dataclasses.replace(svr, kind="mlp")
    with pytest.raises(ValueError, match="takes 2 inputs: 1 named"):
        dataclasses.replace(svr, inputs=("slip",))
    with pytest.raises(ValueError, match="distinct non-empty names"):
        dataclasses.replace(svr, inputs=("slip", "slip"))
    with pytest.raises(ValueError, match="unknown surrogate kind 'knn'"):
        dataclasses.replace(svr, kind="knn")
    with pytest.raises(ValueError, match=r"models\['other'\]: allowed the TrainedSurrogate of output"):
        io.dumps({"other": svr})
