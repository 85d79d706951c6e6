"""Fitted surrogates saved as strict JSON and loaded back exactly.

A file holds one :class:`TrainedSurrogate` per modelled output: the output's name, the names of the
model's inputs in column order, the model's kind, its validation and test :class:`Assessment`, and every
field of the fitted model (:data:`KINDS`: the MLP's layout, scalings and weights; the SVR's kernel,
multipliers and support vectors; the Sugeno rule bases of ANFIS and the TS fuzzy model; the Gaussian
process's hyper-parameters, standardised training data and weights ``α``). Arrays are written as their
shape and their values in C order.

Exactness
    Python writes a float as the shortest decimal string that reads back as the same double and reads
    decimals correctly rounded (its ``repr`` and ``float``, by Gay 1990, "Correctly rounded
    binary-decimal and decimal-binary conversions", AT&T Numerical Analysis Manuscript 90-10; the
    shortest-output idea is Steele & White 1990, *Proc. PLDI*), so every number round-trips bit for bit
    and a loaded model computes what the fitted one did, operation for operation. The Gaussian process
    is rebuilt by :func:`~workbench.surrogates.gp.restore_gp` with its saved ``α``, not refitted.
Strictness
    The text is strict JSON (RFC 8259): no ``NaN`` or infinities (refused when saving, by
    ``json.dumps(..., allow_nan=False)``, and when loading, including numbers such as ``1e999`` that
    overflow), keys sorted and no optional whitespace, so equal models give equal bytes and a file's hash
    identifies the models it holds. A file that is not such a document, or whose models miss a field,
    carry an unknown one or have inconsistent shapes, is refused with a one-line ``ValueError``.

The encoders live here, in one registry (:data:`KINDS`), so the model modules know no JSON.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np

from workbench.surrogates.anfis import ANFIS, SugenoModel
from workbench.surrogates.base import Scaling, Surrogate
from workbench.surrogates.gp import GaussianProcess, restore_gp
from workbench.surrogates.metrics import Scores
from workbench.surrogates.mlp import MLP, STOPS, Layout, Training
from workbench.surrogates.svr import SVR, Kernel
from workbench.surrogates.ts_fuzzy import CONSEQUENTS, TSFuzzy

__all__ = ["FORMAT", "KINDS", "VERSION", "Assessment", "Kind", "TrainedSurrogate", "dumps", "load", "loads",
           "save"]

Kind = Literal["mlp", "svr", "anfis", "ts_fuzzy", "gp"]
KINDS: tuple[str, ...] = get_args(Kind)
FORMAT = "workbench.surrogates"
VERSION = 1


@dataclass(frozen=True)
class Assessment:
    """How well a trained surrogate predicts data it was not fitted on."""

    validation: Scores   #: on the validation rows its hyper-parameters were chosen on
    test: Scores         #: on test rows no fit saw


@dataclass(frozen=True)
class TrainedSurrogate:
    """A fitted surrogate of one named output over named inputs, with its scores.

    ``inputs`` name the columns of the ``X`` that ``model.predict`` takes (and the scalars its
    ``expression`` takes), in order; ``kind`` is one of :data:`KINDS` and the model must be of that kind.
    """

    output: str
    inputs: tuple[str, ...]
    model: Surrogate
    scores: Assessment
    kind: Kind

    def __post_init__(self) -> None:
        object.__setattr__(self, "inputs", tuple(self.inputs))
        if not isinstance(self.output, str) or not self.output:
            raise ValueError(f"output {self.output!r}: allowed a non-empty name")
        names = self.inputs
        if not names or not all(isinstance(n, str) and n for n in names) or len(set(names)) != len(names):
            raise ValueError(f"inputs {names!r} of {self.output!r}: allowed one or more distinct non-empty "
                             f"names")
        if self.kind not in KINDS:
            raise ValueError(f"unknown surrogate kind {self.kind!r}: allowed {', '.join(KINDS)}")
        codec = _CODECS[self.kind]
        if type(self.model) is not codec.model_type:
            raise ValueError(f"the {self.kind} surrogate of {self.output!r} is a "
                             f"{type(self.model).__name__}: allowed a {codec.model_type.__name__}")
        if codec.inputs(self.model) != len(names):
            raise ValueError(f"the surrogate of {self.output!r} takes {codec.inputs(self.model)} inputs: "
                             f"{len(names)} named ({', '.join(names)})")
        if not isinstance(self.scores, Assessment):
            raise ValueError(f"scores of {self.output!r}: allowed an Assessment (validation and test Scores)")


# ------------------------------------------------------------------------------------------- writing
def _array(a: np.ndarray) -> dict[str, Any]:
    a = np.asarray(a)
    return {"shape": list(a.shape), "data": a.ravel().tolist()}


def _scaling(s: Scaling) -> dict[str, Any]:
    return {"lower": _array(s.lower), "upper": _array(s.upper)}


def _scores(s: Scores) -> dict[str, Any]:
    return {"mse": float(s.mse), "rmse": float(s.rmse), "mae": float(s.mae), "r2": float(s.r2), "n": int(s.n)}


def _encode_mlp(m: MLP) -> dict[str, Any]:
    t = m.training
    return {"sizes": list(m.layout.sizes), "activation": m.layout.activation,
            "x_scaling": _scaling(m.x_scaling), "y_scaling": _scaling(m.y_scaling),
            "training": {"weights": _array(t.weights), "sse": _array(t.sse),
                         "val_mse": None if t.val_mse is None else _array(t.val_mse), "best": int(t.best),
                         "stop": t.stop}}


def _encode_svr(m: SVR) -> dict[str, Any]:
    k = m.kernel
    return {"scaling": _scaling(m.scaling),
            "kernel": {"name": k.name, "gamma": float(k.gamma), "degree": int(k.degree),
                       "coef0": float(k.coef0)},
            "C": m.C, "epsilon": m.epsilon, "alpha": _array(m.alpha), "alpha_star": _array(m.alpha_star),
            "support_index": _array(m.support_index), "support": _array(m.support),
            "dual_coef": _array(m.dual_coef), "bias": float(m.bias), "bias_from_free": bool(m.bias_from_free),
            "dual_objective": float(m.dual_objective)}


def _encode_sugeno(m: SugenoModel) -> dict[str, Any]:
    return {"name": m.name, "scaling": _scaling(m.scaling), "centres": _array(m.centres),
            "widths": _array(m.widths), "consequents": _array(m.consequents)}


def _encode_anfis(m: ANFIS) -> dict[str, Any]:
    return {**_encode_sugeno(m), "mfs": list(m.mfs), "mf_centres": _array(m.mf_centres),
            "mf_widths": _array(m.mf_widths), "rule_mfs": _array(m.rule_mfs),
            "train_rmse": _array(m.train_rmse), "val_rmse": _array(m.val_rmse),
            "step_sizes": _array(m.step_sizes), "best_epoch": int(m.best_epoch)}


def _encode_ts_fuzzy(m: TSFuzzy) -> dict[str, Any]:
    return {**_encode_sugeno(m), "consequents_by": m.consequents_by, "mse": float(m.mse),
            "initial_mse": float(m.initial_mse), "generations": int(m.generations),
            "evaluations": int(m.evaluations)}


def _encode_gp(m: GaussianProcess) -> dict[str, Any]:
    r = m.regressor
    return {"x_scaling": _scaling(m.x_scaling), "y_mean": float(m.y_mean), "y_sd": float(m.y_sd),
            "amplitude": m.amplitude, "length_scales": _array(m.length_scales), "noise": m.noise,
            "train_inputs": _array(r.X_train_), "train_targets": _array(r.y_train_),
            "alpha": _array(r.alpha_)}


# ------------------------------------------------------------------------------------------- reading
class _Reader:
    """The fields of one JSON object, read by type; every field must be read (:meth:`close`), and a
    missing, mistyped or unknown one is a one-line ``ValueError`` naming its key path ``where`` (empty:
    the object whose fields a message names is the one the caller reads)."""

    def __init__(self, data: Any, where: str = ""):
        if not isinstance(data, dict):
            raise ValueError(f"{where or 'it'} is {_json_type(data)}: allowed a JSON object")
        self.data, self.where, self.read = data, where, set()

    @property
    def at(self) -> str:
        """The prefix of a message about this object."""
        return f"{self.where}: " if self.where else ""

    def path(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def value(self, key: str) -> Any:
        if key not in self.data:
            raise ValueError(f"{self.at}missing field {key!r}")
        self.read.add(key)
        return self.data[key]

    def _wrong(self, key: str, allowed: str) -> ValueError:
        return ValueError(f"{self.path(key)} is {_json_type(self.data[key])}: allowed {allowed}")

    def sub(self, key: str) -> _Reader:
        return _Reader(self.value(key), self.path(key))

    def number(self, key: str) -> float:
        v = self.value(key)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self._wrong(key, "a number")
        return float(v)

    def integer(self, key: str) -> int:
        v = self.value(key)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self._wrong(key, "an integer")
        return v

    def text(self, key: str) -> str:
        v = self.value(key)
        if not isinstance(v, str):
            raise self._wrong(key, "a string")
        return v

    def flag(self, key: str) -> bool:
        v = self.value(key)
        if not isinstance(v, bool):
            raise self._wrong(key, "true or false")
        return v

    def integers(self, key: str) -> tuple[int, ...]:
        v = self.value(key)
        if not isinstance(v, list) or not all(isinstance(k, int) and not isinstance(k, bool) for k in v):
            raise self._wrong(key, "a list of integers")
        return tuple(v)

    def names(self, key: str) -> tuple[str, ...]:
        v = self.value(key)
        if not isinstance(v, list) or not all(isinstance(k, str) for k in v):
            raise self._wrong(key, "a list of names")
        return tuple(v)

    def array(self, key: str, ndim: int, dtype: type = float) -> np.ndarray:
        """An array written as ``{"shape": [...], "data": [...]}`` with ``ndim`` dimensions."""
        r = self.sub(key)
        shape, data = r.integers("shape"), r.value("data")
        r.close()
        where = r.path("data")
        if len(shape) != ndim or any(k < 0 for k in shape):
            raise ValueError(f"{r.path('shape')} is {list(shape)}: allowed {ndim} sizes ≥ 0")
        if not isinstance(data, list) or len(data) != math.prod(shape):
            raise ValueError(f"{where}: allowed a flat list of {math.prod(shape)} numbers (shape "
                             f"{list(shape)})")
        allowed = (int,) if dtype is int else (int, float)  # not bool, a subclass of int
        if not all(type(v) in allowed for v in data):
            raise ValueError(f"{where}: allowed {'integers' if dtype is int else 'numbers'} only")
        return np.array(data, dtype=dtype).reshape(shape)

    def optional_array(self, key: str, ndim: int) -> np.ndarray | None:
        return None if self.value(key) is None else self.array(key, ndim)

    def scaling(self, key: str, d: int) -> Scaling:
        r = self.sub(key)
        s = Scaling(lower=r.array("lower", 1), upper=r.array("upper", 1))
        r.close()
        if s.lower.shape != (d,) or s.upper.shape != (d,):
            raise ValueError(f"{r.at}ranges of {s.lower.size} and {s.upper.size} inputs: allowed {d} each")
        return s

    def scores(self, key: str) -> Scores:
        r = self.sub(key)
        s = Scores(mse=r.number("mse"), rmse=r.number("rmse"), mae=r.number("mae"), r2=r.number("r2"),
                   n=r.integer("n"))
        r.close()
        return s

    def close(self) -> None:
        unknown = sorted(set(self.data) - self.read)
        if unknown:
            raise ValueError(f"{self.at}unknown field(s) {', '.join(map(repr, unknown))}")


def _json_type(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    return {dict: "an object", list: "a list", str: "a string"}.get(type(v), "a number")


def _shape(a: np.ndarray, shape: tuple[int, ...], key: str, r: _Reader) -> np.ndarray:
    if a.shape != shape:
        raise ValueError(f"{r.path(key)} has shape {a.shape}: allowed {shape}")
    return a


def _decode_mlp(r: _Reader, d: int) -> MLP:
    layout = Layout(r.integers("sizes"), r.text("activation"))
    if layout.sizes[0] != d:
        raise ValueError(f"{r.at}a {'-'.join(map(str, layout.sizes))} network: allowed {d} inputs")
    t = r.sub("training")
    weights, sse = t.array("weights", 1), t.array("sse", 1)
    val_mse, best, stop = t.optional_array("val_mse", 1), t.integer("best"), t.text("stop")
    t.close()
    layout.unpack(weights)
    if stop not in STOPS or not 0 <= best < sse.size or (val_mse is not None and val_mse.shape != sse.shape):
        raise ValueError(f"{t.at}stop {stop!r}, best {best} of {sse.size} epochs: allowed a stop in "
                         f"{', '.join(STOPS)}, an epoch index, val_mse as long as sse")
    return MLP(layout=layout, x_scaling=r.scaling("x_scaling", d), y_scaling=r.scaling("y_scaling", 1),
               training=Training(weights=weights, sse=sse, val_mse=val_mse, best=best, stop=stop))


def _decode_svr(r: _Reader, d: int) -> SVR:
    k = r.sub("kernel")
    kernel = Kernel(k.text("name"), k.number("gamma"), k.integer("degree"), k.number("coef0"))
    k.close()
    alpha = r.array("alpha", 1)
    n = alpha.size
    support_index = r.array("support_index", 1, int)
    m = support_index.size
    return SVR(scaling=r.scaling("scaling", d), kernel=kernel, C=r.number("C"), epsilon=r.number("epsilon"),
               alpha=alpha, alpha_star=_shape(r.array("alpha_star", 1), (n,), "alpha_star", r),
               support_index=support_index,
               support=_shape(r.array("support", 2), (m, d), "support", r),
               dual_coef=_shape(r.array("dual_coef", 1), (m,), "dual_coef", r), bias=r.number("bias"),
               bias_from_free=r.flag("bias_from_free"), dual_objective=r.number("dual_objective"))


def _sugeno_fields(r: _Reader, d: int) -> dict[str, Any]:
    centres = r.array("centres", 2)
    R = centres.shape[0]
    if centres.shape != (R, d) or R < 1:
        raise ValueError(f"{r.at}centres of shape {centres.shape}: allowed (R, {d}) with R ≥ 1 rules")
    return {"name": r.text("name"), "scaling": r.scaling("scaling", d), "centres": centres,
            "widths": _shape(r.array("widths", 2), (R, d), "widths", r),
            "consequents": _shape(r.array("consequents", 2), (R, d + 1), "consequents", r)}


def _decode_anfis(r: _Reader, d: int) -> ANFIS:
    base = _sugeno_fields(r, d)
    R = base["centres"].shape[0]
    mfs = r.integers("mfs")
    K = sum(mfs)
    if len(mfs) != d or math.prod(mfs) != R:
        raise ValueError(f"{r.at}mfs {list(mfs)}: allowed {d} counts whose product is the {R} rules")
    rule_mfs = _shape(r.array("rule_mfs", 2, int), (R, d), "rule_mfs", r)
    if np.any((rule_mfs < 0) | (rule_mfs >= K)):
        raise ValueError(f"{r.at}rule_mfs: allowed indices 0 … {K - 1} into the {K} MFs")
    return ANFIS(**base, mfs=mfs, mf_centres=_shape(r.array("mf_centres", 1), (K,), "mf_centres", r),
                 mf_widths=_shape(r.array("mf_widths", 1), (K,), "mf_widths", r), rule_mfs=rule_mfs,
                 train_rmse=r.array("train_rmse", 1), val_rmse=r.array("val_rmse", 1),
                 step_sizes=r.array("step_sizes", 1), best_epoch=r.integer("best_epoch"))


def _decode_ts_fuzzy(r: _Reader, d: int) -> TSFuzzy:
    base = _sugeno_fields(r, d)
    by = r.text("consequents_by")
    if by not in CONSEQUENTS:
        raise ValueError(f"{r.path('consequents_by')} is {by!r}: allowed {', '.join(CONSEQUENTS)}")
    return TSFuzzy(**base, consequents_by=by, mse=r.number("mse"), initial_mse=r.number("initial_mse"),
                   generations=r.integer("generations"), evaluations=r.integer("evaluations"))


def _decode_gp(r: _Reader, d: int) -> GaussianProcess:
    Z = r.array("train_inputs", 2)
    if Z.shape[1:] != (d,):
        raise ValueError(f"{r.at}train_inputs of shape {Z.shape}: allowed (n, {d})")
    return restore_gp(r.scaling("x_scaling", d), r.number("y_mean"), r.number("y_sd"), r.number("amplitude"),
                      r.array("length_scales", 1), r.number("noise"), Z, r.array("train_targets", 1),
                      r.array("alpha", 1))


@dataclass(frozen=True)
class _Codec:
    """How one kind of model is written and read: its class, the number of its inputs, its fields."""

    model_type: type
    inputs: Callable[[Any], int]
    encode: Callable[[Any], dict[str, Any]]
    decode: Callable[[_Reader, int], Any]


_CODECS: dict[str, _Codec] = {
    "mlp": _Codec(MLP, lambda m: m.layout.sizes[0], _encode_mlp, _decode_mlp),
    "svr": _Codec(SVR, lambda m: m.scaling.lower.size, _encode_svr, _decode_svr),
    "anfis": _Codec(ANFIS, lambda m: m.centres.shape[1], _encode_anfis, _decode_anfis),
    "ts_fuzzy": _Codec(TSFuzzy, lambda m: m.centres.shape[1], _encode_ts_fuzzy, _decode_ts_fuzzy),
    "gp": _Codec(GaussianProcess, lambda m: m.x_scaling.lower.size, _encode_gp, _decode_gp),
}


# ----------------------------------------------------------------------------------------- documents
def _strict(document: Any) -> str:
    return json.dumps(document, allow_nan=False, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def dumps(models: Mapping[str, TrainedSurrogate]) -> str:
    """The strict-JSON text of ``models`` (output name → :class:`TrainedSurrogate` of that output).

    Raises
    ------
    ValueError
        One line: a key that is not its surrogate's output, a value that is not a TrainedSurrogate, or a
        model holding a non-finite number.
    """
    entries = {}
    for output, trained in models.items():
        if not isinstance(trained, TrainedSurrogate) or trained.output != output:
            raise ValueError(f"models[{output!r}]: allowed the TrainedSurrogate of output {output!r}")
        entry = {"kind": trained.kind, "inputs": list(trained.inputs),
                 "model": _CODECS[trained.kind].encode(trained.model),
                 "scores": {"validation": _scores(trained.scores.validation),
                            "test": _scores(trained.scores.test)}}
        try:
            _strict(entry)
        except ValueError:
            raise ValueError(f"the {trained.kind} surrogate of {output!r} holds a non-finite number: allowed "
                             f"finite numbers only (strict JSON)") from None
        entries[output] = entry
    return _strict({"format": FORMAT, "version": VERSION, "surrogates": entries}) + "\n"


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"the number {text} overflows to {value}: allowed finite numbers only (strict JSON)")
    return value


def _constant(text: str) -> float:
    raise ValueError(f"{text} is not a JSON number: allowed finite numbers only (strict JSON)")


def loads(text: str, source: str = "<text>") -> dict[str, TrainedSurrogate]:
    """The surrogates of a :func:`dumps` text, rebuilt exactly; ``source`` names the text in messages.

    Raises
    ------
    ValueError
        One line saying what is wrong (not JSON, a non-finite number, another format or version, an
        unknown kind, a missing, unknown or inconsistent field) and what is allowed.
    """
    try:
        document = json.loads(text, parse_float=_finite_float, parse_constant=_constant)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source}: not JSON ({exc.msg} at line {exc.lineno} column {exc.colno}): allowed a "
                         f"file written by workbench.surrogates.io.save") from None
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    try:
        top = _Reader(document, "the document")  # messages: "the document: missing field 'format'"
        fmt, version = top.text("format"), top.integer("version")
        if (fmt, version) != (FORMAT, VERSION):
            raise ValueError(f"format {fmt!r} version {version}: allowed {FORMAT!r} version {VERSION}")
        entries = top.sub("surrogates")
        top.close()
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    out = {}
    for output, data in entries.data.items():
        try:
            out[output] = _entry(output, data)
        except ValueError as exc:
            raise ValueError(f"{source}: surrogate {output!r}: {exc}") from None
    return out


def _entry(output: str, data: Any) -> TrainedSurrogate:
    """One surrogate of a document (the value of ``surrogates.<output>``)."""
    r = _Reader(data)
    kind = r.text("kind")
    if kind not in _CODECS:
        raise ValueError(f"unknown kind {kind!r}: allowed {', '.join(KINDS)}")
    inputs = r.names("inputs")
    s = r.sub("scores")
    scores = Assessment(validation=s.scores("validation"), test=s.scores("test"))
    s.close()
    try:
        fields = _Reader(r.value("model"))
        model = _CODECS[kind].decode(fields, len(inputs))
        fields.close()
    except ValueError as exc:
        raise ValueError(f"model: {exc}") from None
    s.close()
    r.close()
    return TrainedSurrogate(output=output, inputs=inputs, model=model, scores=scores, kind=kind)


def save(path: str | Path, models: Mapping[str, TrainedSurrogate]) -> Path:
    """Write ``models`` to ``path`` as :func:`dumps` text (UTF-8); returns the path."""
    path = Path(path)
    path.write_text(dumps(models), encoding="utf-8")
    return path


def load(path: str | Path) -> dict[str, TrainedSurrogate]:
    """The surrogates saved in ``path`` by :func:`save`, rebuilt exactly (:func:`loads`)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot be read ({type(exc).__name__}): allowed a UTF-8 file written by "
                         f"workbench.surrogates.io.save") from None
    return loads(text, str(path))
