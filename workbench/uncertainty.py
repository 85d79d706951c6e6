"""Uncertain inputs and estimates with confidence intervals: a generic tool that knows no vehicle.

Marginals
    :class:`Normal`, :class:`LogNormal` (``ln X ~ N(ln median, log_sd²)``), :class:`Uniform` and
    :class:`Truncated` (a normal or lognormal restricted to ``[lower, upper]``), frozen dataclasses on
    top of ``scipy.stats``. Each is ``X = g(Y)`` for a scipy distribution ``Y`` (normal, truncated
    normal or uniform) and ``g`` the identity or ``exp``, which gives every quantile, tail and moment
    in closed form. Every constructor checks its arguments with a one-line ``ValueError``;
    :func:`marginal` builds one from a kind name and keyword values (a spec table).
Joint distribution
    :class:`JointDistribution` couples the marginals with a Gaussian copula, the Nataf transform
    (Liu & Der Kiureghian 1986, "Multivariate distribution models with prescribed marginals and
    covariances", *Prob. Eng. Mech.* 1, 105–112): ``X_j = F_j⁻¹(Φ(Y_j))`` with ``Y = L Z``,
    ``L Lᵀ = R`` the correlation of the *standard normals* ``Y`` and ``Z`` independent standard
    normals (the germ). ``R`` is not the Pearson correlation of ``X`` unless every marginal is normal;
    :meth:`JointDistribution.pearson_correlation` gives the latter.
Estimates
    :class:`Estimate` (value and a two-sided interval) of a mean (Student t), a standard deviation
    (kurtosis-corrected, valid for non-normal data), a quantile (order statistics, distribution
    free), a probability (Wilson score or Clopper–Pearson) and a randomised-QMC mean (t interval
    over independent scrambles, Owen 1997), and :func:`convergence` of them with the sample size.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import numpy as np
import scipy.linalg
import scipy.special
import scipy.stats
from numpy.typing import ArrayLike

from workbench.doe import unit_points

__all__ = ["MARGINAL_KINDS", "METHODS", "ConvergencePoint", "Estimate", "JointDistribution", "LogNormal",
           "Marginal", "Method", "Normal", "Truncated", "Uniform", "convergence", "marginal", "mean_estimate",
           "probability_estimate", "quantile_estimate", "replicated_mean_estimate", "sd_estimate"]

Method = Literal["mc", "sobol", "halton", "latin_hypercube"]
METHODS: tuple[str, ...] = get_args(Method)

#: smallest probability a truncation may keep of its base distribution
MIN_TRUNCATED_MASS = 1e-12
#: unit-cube points are clipped to [2⁻⁵³, 1 − 2⁻⁵³] (|z| ≤ 8.2) before Φ⁻¹
_U_LOW, _U_HIGH = 2.0**-53, 1.0 - 2.0**-53


def _real(owner: str, name: str, value: Any) -> float:
    """``value`` as a finite float, or a one-line ValueError naming ``owner.name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{owner}: {name} must be a finite number, got {value!r}")
    return float(value)


def _positive(owner: str, name: str, value: Any) -> float:
    value = _real(owner, name, value)
    if value <= 0.0:
        raise ValueError(f"{owner}: {name} must be > 0, got {value:g}")
    return value


class _Transformed:
    """Shared methods of a marginal ``X = g(Y)``: ``Y`` a frozen scipy distribution, ``g`` the
    identity or ``exp`` (``_log``). Subclasses give ``_make()`` (the scipy distribution of ``Y``,
    frozen once into ``_dist`` by ``_freeze()`` at construction) and ``_log``."""

    _log: bool = False
    _dist: Any

    def _make(self) -> Any:
        raise NotImplementedError

    def _freeze(self) -> None:
        object.__setattr__(self, "_dist", self._make())

    def _g(self, y: np.ndarray) -> np.ndarray:
        return np.exp(y) if self._log else y

    def _ginv(self, x: np.ndarray) -> np.ndarray:
        if not self._log:
            return x
        with np.errstate(divide="ignore"):
            return np.log(np.maximum(x, 0.0))

    def ppf(self, u: ArrayLike) -> np.ndarray:
        """Quantile function ``F⁻¹(u)`` for ``u`` in ``[0, 1]`` (vectorised)."""
        u = np.asarray(u, dtype=float)
        if not np.all((u >= 0.0) & (u <= 1.0)):
            raise ValueError(f"{type(self).__name__}.ppf: u must lie in [0, 1], got values outside")
        return self._g(self._dist.ppf(u))

    def cdf(self, x: ArrayLike) -> np.ndarray:
        """Distribution function ``F(x)`` (vectorised)."""
        return self._dist.cdf(self._ginv(self._checked(x)))

    def pdf(self, x: ArrayLike) -> np.ndarray:
        """Density ``f(x)`` (vectorised)."""
        x = self._checked(x)
        f = self._dist.pdf(self._ginv(x))
        if self._log:
            with np.errstate(divide="ignore", invalid="ignore"):
                f = np.where(x > 0.0, f / x, 0.0)
        return f

    def from_normal(self, y: ArrayLike) -> np.ndarray:
        """``F⁻¹(Φ(y))``, the Nataf map of a standard normal ``y``, accurate in both tails
        (``Φ(y)`` for ``y ≤ 0``, the survival function ``Φ(−y)`` above)."""
        y = np.asarray(y, dtype=float)
        low = y <= 0.0
        out = np.empty_like(y)
        out[low] = self._dist.ppf(scipy.special.ndtr(y[low]))
        out[~low] = self._dist.isf(scipy.special.ndtr(-y[~low]))
        return self._g(out)

    def to_normal(self, x: ArrayLike) -> np.ndarray:
        """``Φ⁻¹(F(x))``, the inverse of :meth:`from_normal`; ``±inf`` at or beyond the support."""
        t = self._ginv(self._checked(x))
        dist = self._dist
        F = dist.cdf(t)
        low = F <= 0.5
        return np.where(low, scipy.special.ndtri(F), -scipy.special.ndtri(dist.sf(t)))

    def _checked(self, x: ArrayLike) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if np.isnan(x).any():
            raise ValueError(f"{type(self).__name__}: x must not be NaN")
        return x


@dataclass(frozen=True)
class Normal(_Transformed):
    """Normal distribution ``N(mean, sd²)``; ``sd > 0``."""

    mean: float
    sd: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", _real("Normal", "mean", self.mean))
        object.__setattr__(self, "sd", _positive("Normal", "sd", self.sd))
        self._freeze()

    def _make(self) -> Any:
        return scipy.stats.norm(self.mean, self.sd)

    @property
    def support(self) -> tuple[float, float]:
        return (-math.inf, math.inf)

    def describe(self) -> str:
        return f"Normal(mean={self.mean:.4g}, sd={self.sd:.4g})"


@dataclass(frozen=True)
class LogNormal(_Transformed):
    """Lognormal distribution: ``ln X ~ N(ln median, log_sd²)``; ``median > 0``, ``log_sd > 0``.

    Mean ``median·exp(log_sd²/2)``, variance ``mean²·(exp(log_sd²) − 1)``;
    :meth:`from_mean_cv` builds it from the mean and the coefficient of variation ``sd/mean``.
    """

    median: float
    log_sd: float
    _log = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "median", _positive("LogNormal", "median", self.median))
        object.__setattr__(self, "log_sd", _positive("LogNormal", "log_sd", self.log_sd))
        self._freeze()

    @classmethod
    def from_mean_cv(cls, mean: float, cv: float) -> LogNormal:
        """The lognormal with this ``mean > 0`` and coefficient of variation ``cv = sd/mean > 0``:
        ``log_sd = sqrt(ln(1 + cv²))``, ``median = mean / sqrt(1 + cv²)``."""
        mean = _positive("LogNormal", "mean", mean)
        cv = _positive("LogNormal", "cv", cv)
        return cls(median=mean / math.sqrt(1.0 + cv * cv), log_sd=math.sqrt(math.log1p(cv * cv)))

    def _make(self) -> Any:
        return scipy.stats.norm(math.log(self.median), self.log_sd)

    @property
    def mean(self) -> float:
        return self.median * math.exp(0.5 * self.log_sd**2)

    @property
    def sd(self) -> float:
        return self.mean * math.sqrt(math.expm1(self.log_sd**2))

    @property
    def support(self) -> tuple[float, float]:
        return (0.0, math.inf)

    def describe(self) -> str:
        return (f"LogNormal(median={self.median:.4g}, log_sd={self.log_sd:.4g}): "
                f"mean {self.mean:.4g}, sd {self.sd:.4g}")


@dataclass(frozen=True)
class Uniform(_Transformed):
    """Uniform distribution on ``[lower, upper]``; ``lower < upper``, both finite."""

    lower: float
    upper: float

    def __post_init__(self) -> None:
        lower, upper = _real("Uniform", "lower", self.lower), _real("Uniform", "upper", self.upper)
        if not lower < upper:
            raise ValueError(f"Uniform: lower must be < upper, got {lower:g} and {upper:g}")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        self._freeze()

    def _make(self) -> Any:
        return scipy.stats.uniform(self.lower, self.upper - self.lower)

    @property
    def mean(self) -> float:
        return 0.5 * (self.lower + self.upper)

    @property
    def sd(self) -> float:
        return (self.upper - self.lower) / math.sqrt(12.0)

    @property
    def support(self) -> tuple[float, float]:
        return (self.lower, self.upper)

    def describe(self) -> str:
        return f"Uniform(lower={self.lower:.4g}, upper={self.upper:.4g})"


def _normal_mass(a: float, b: float) -> float:
    """``Φ(b) − Φ(a)`` without cancellation in the upper tail."""
    if a > 0.0:
        return float(scipy.special.ndtr(-a) - scipy.special.ndtr(-b))
    return float(scipy.special.ndtr(b) - scipy.special.ndtr(a))


@dataclass(frozen=True)
class Truncated(_Transformed):
    """A :class:`Normal` or :class:`LogNormal` ``base`` restricted to ``[lower, upper]`` and
    renormalised; either bound may be ``None`` (no bound), not both.

    The bounds must lie in the base's support (a lognormal's are > 0) and keep a probability of at
    least :data:`MIN_TRUNCATED_MASS`. A normal truncated to ``[a, b]`` has, with
    ``α = (a − μ)/σ``, ``β = (b − μ)/σ`` and ``Z = Φ(β) − Φ(α)``, mean ``μ + σ (φ(α) − φ(β))/Z``;
    a truncated lognormal has ``E Xᵏ = exp(kμ + k²σ²/2) (Φ(β − kσ) − Φ(α − kσ))/Z`` in terms of
    its log (Johnson, Kotz & Balakrishnan 1994, *Continuous Univariate Distributions* 1, Chs. 13 and 14).
    """

    base: Normal | LogNormal
    lower: float | None = None
    upper: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.base, Normal | LogNormal):
            raise ValueError(f"Truncated: base must be a Normal or LogNormal, got {type(self.base).__name__}")
        if self.lower is None and self.upper is None:
            raise ValueError("Truncated: give lower, upper or both (no bound is the base distribution)")
        lower = None if self.lower is None else _real("Truncated", "lower", self.lower)
        upper = None if self.upper is None else _real("Truncated", "upper", self.upper)
        if lower is not None and upper is not None and not lower < upper:
            raise ValueError(f"Truncated: lower must be < upper, got {lower:g} and {upper:g}")
        if isinstance(self.base, LogNormal):
            for name, bound in (("lower", lower), ("upper", upper)):
                if bound is not None and bound <= 0.0:
                    raise ValueError(f"Truncated: {name} = {bound:g} is outside the support (0, inf) "
                                     f"of {_short(self.base)}; allowed: > 0")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        mass = _normal_mass(*self._standard_bounds())
        if not mass >= MIN_TRUNCATED_MASS:
            raise ValueError(f"Truncated: [{_bound(lower, '-inf')}, {_bound(upper, 'inf')}] keeps "
                             f"probability {mass:.3g} of {_short(self.base)}; allowed: at least "
                             f"{MIN_TRUNCATED_MASS:g}")
        self._freeze()

    @property
    def _log(self) -> bool:  # type: ignore[override]
        return isinstance(self.base, LogNormal)

    def _normal_parameters(self) -> tuple[float, float]:
        """Mean and sd of the base's normal ``Y`` (``X = Y`` or ``X = exp Y``)."""
        if isinstance(self.base, LogNormal):
            return math.log(self.base.median), self.base.log_sd
        return self.base.mean, self.base.sd

    def _standard_bounds(self) -> tuple[float, float]:
        mu, sigma = self._normal_parameters()
        t = (lambda v: math.log(v)) if self._log else (lambda v: v)
        a = -math.inf if self.lower is None else (t(self.lower) - mu) / sigma
        b = math.inf if self.upper is None else (t(self.upper) - mu) / sigma
        return a, b

    def _make(self) -> Any:
        mu, sigma = self._normal_parameters()
        return scipy.stats.truncnorm(*self._standard_bounds(), loc=mu, scale=sigma)

    def _raw_moment(self, k: int) -> float:
        """``E Xᵏ`` of a truncated lognormal."""
        mu, sigma = self._normal_parameters()
        a, b = self._standard_bounds()
        return math.exp(k * mu + 0.5 * (k * sigma) ** 2) * _normal_mass(a - k * sigma, b - k * sigma) \
            / _normal_mass(a, b)

    @property
    def mean(self) -> float:
        return self._raw_moment(1) if self._log else float(self._dist.mean())

    @property
    def sd(self) -> float:
        if not self._log:
            return float(self._dist.std())
        m = self._raw_moment(1)
        return math.sqrt(max(self._raw_moment(2) - m * m, 0.0))

    @property
    def support(self) -> tuple[float, float]:
        low, high = self.base.support
        return (low if self.lower is None else self.lower, high if self.upper is None else self.upper)

    def describe(self) -> str:
        return (f"Truncated({_short(self.base)}, lower={_bound(self.lower, 'none')}, "
                f"upper={_bound(self.upper, 'none')}): mean {self.mean:.4g}, sd {self.sd:.4g}")


def _short(m: Normal | LogNormal) -> str:
    """A marginal's name and parameters, without its moments."""
    return m.describe().split(":")[0]


def _bound(value: float | None, missing: str) -> str:
    return missing if value is None else f"{value:.4g}"


#: the marginal distributions a :class:`JointDistribution` takes
Marginal = Normal | LogNormal | Uniform | Truncated

#: what :func:`marginal` accepts: kind → the parameter sets it takes (besides ``lower``/``upper``)
MARGINAL_KINDS: dict[str, tuple[tuple[str, ...], ...]] = {
    "normal": (("mean", "sd"),),
    "lognormal": (("median", "log_sd"), ("mean", "cv")),
    "uniform": (("lower", "upper"),),
}


def marginal(kind: str, **params: Any) -> Marginal:
    """A marginal from a kind name and keyword values, as a spec table gives them (SI values).

    ``normal``: ``mean``, ``sd``; ``lognormal``: ``median``, ``log_sd`` or ``mean``, ``cv``
    (:meth:`LogNormal.from_mean_cv`); ``uniform``: ``lower``, ``upper``. A normal or lognormal with
    ``lower`` and/or ``upper`` is :class:`Truncated` to them.

    Raises
    ------
    ValueError
        One line: an unknown kind, a missing or unknown parameter, or a value the distribution refuses.
    """
    if kind not in MARGINAL_KINDS:
        raise ValueError(f"distribution {kind!r} is not one of {', '.join(MARGINAL_KINDS)}")
    sets = MARGINAL_KINDS[kind]
    bounds = {} if kind == "uniform" else {k: params.pop(k) for k in ("lower", "upper") if k in params}
    names = next((ps for ps in sets if set(ps) == set(params)), None)
    if names is None:
        allowed = " or ".join(f"({', '.join(ps)})" for ps in sets)
        extra = "" if kind == "uniform" else ", optionally lower and upper"
        raise ValueError(f"{kind} takes {allowed}{extra}; got {', '.join(sorted(params)) or 'nothing'}")
    if kind == "normal":
        m: Marginal = Normal(**params)
    elif kind == "uniform":
        m = Uniform(**params)
    elif names == ("mean", "cv"):
        m = LogNormal.from_mean_cv(**params)
    else:
        m = LogNormal(**params)
    return Truncated(m, **bounds) if bounds else m  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class JointDistribution:
    """Named uncertain parameters with given marginals, coupled by a Gaussian copula (Nataf).

    Parameters
    ----------
    names
        One distinct name per parameter.
    marginals
        One :data:`Marginal` per name.
    correlation
        ``None`` (independent) or the ``d × d`` correlation matrix ``R`` **of the underlying standard
        normals** ``Y_j = Φ⁻¹(F_j(X_j))`` (normal-space correlation, Liu & Der Kiureghian 1986),
        symmetric with unit diagonal, entries in ``[-1, 1]`` and positive definite. It is the Pearson
        correlation of ``X`` only for normal marginals; :meth:`pearson_correlation` gives the
        correlation of the physical values it produces (a lognormal pair's is smaller in magnitude).

    Every physical point is ``X = T(Z)``: ``Y = L Z`` with ``L`` the lower Cholesky factor of ``R`` and
    ``Z`` independent standard normals (the germ), then ``X_j = F_j⁻¹(Φ(Y_j))``.
    """

    names: tuple[str, ...]
    marginals: tuple[Marginal, ...]
    correlation: np.ndarray | None = None
    cholesky: np.ndarray = field(init=False, repr=False)  #: lower Cholesky factor ``L`` of ``R``

    def __post_init__(self) -> None:
        names, marginals = tuple(self.names), tuple(self.marginals)
        if not names or not all(isinstance(n, str) and n for n in names):
            raise ValueError(f"JointDistribution: names must be one or more non-empty strings, got {names!r}")
        if len(set(names)) != len(names):
            raise ValueError(f"JointDistribution: names must be distinct, got {', '.join(names)}")
        if len(marginals) != len(names):
            raise ValueError(f"JointDistribution: {len(marginals)} marginals for {len(names)} names; "
                             f"allowed one per name")
        for name, m in zip(names, marginals):
            if not isinstance(m, Normal | LogNormal | Uniform | Truncated):
                raise ValueError(f"JointDistribution: marginal of {name} is a {type(m).__name__}; "
                                 f"allowed Normal, LogNormal, Uniform, Truncated")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "marginals", marginals)
        d = len(names)
        if self.correlation is None:
            R = np.eye(d)
        else:
            R = _correlation(self.correlation, d)
            object.__setattr__(self, "correlation", R)
        L = np.linalg.cholesky(R)
        L.setflags(write=False)
        object.__setattr__(self, "cholesky", L)

    @property
    def d(self) -> int:
        """Number of parameters."""
        return len(self.names)

    @property
    def independent(self) -> bool:
        """True when the normal-space correlation is the identity (independent parameters)."""
        return self.correlation is None or bool(np.array_equal(self.correlation, np.eye(self.d)))

    def sample(self, n: int, method: str = "mc", seed: int = 0) -> np.ndarray:
        """``n`` physical points, shape ``(n, d)``.

        ``method`` is ``"mc"`` (independent draws, ``numpy.random.default_rng(seed)``) or a design of
        :func:`workbench.doe.unit_points` (``"sobol"``, a power of two of points; ``"halton"``;
        ``"latin_hypercube"``) mapped by :meth:`from_unit`. A scrambled QMC sample is one
        randomisation: estimate its error from several seeds (:func:`replicated_mean_estimate`).
        """
        if method not in METHODS:
            raise ValueError(f"sampling method {method!r} is not one of {', '.join(METHODS)}")
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
            raise ValueError(f"a sample needs an integer number of points n ≥ 1, got {n!r}")
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
            raise ValueError(f"a sample's seed must be an integer ≥ 0, got {seed!r}")
        if method == "mc":
            return self.from_germ(np.random.default_rng(int(seed)).standard_normal((int(n), self.d)))
        return self.from_unit(unit_points(method, self.d, int(n), int(seed)))

    def from_unit(self, U: ArrayLike) -> np.ndarray:
        """Unit-cube points ``U`` (``(n, d)``, in ``[0, 1]``) to physical points: ``Z = Φ⁻¹(U)``
        (``U`` clipped to ``[2⁻⁵³, 1 − 2⁻⁵³]``, so ``|Z| ≤ 8.2``), then :meth:`from_germ`."""
        U = self._points(U, "U")
        if not np.all((U >= 0.0) & (U <= 1.0)):
            raise ValueError("JointDistribution.from_unit: U must lie in [0, 1]")
        return self.from_germ(scipy.special.ndtri(np.clip(U, _U_LOW, _U_HIGH)))

    def from_germ(self, Z: ArrayLike) -> np.ndarray:
        """Independent standard normals ``Z`` (``(n, d)``) to physical points ``X_j = F_j⁻¹(Φ((LZ)_j))``."""
        Y = self._points(Z, "Z") @ self.cholesky.T
        return np.column_stack([m.from_normal(Y[:, j]) for j, m in enumerate(self.marginals)])

    def to_germ(self, X: ArrayLike) -> np.ndarray:
        """Physical points ``X`` (``(n, d)``, inside the support) to the germ ``Z = L⁻¹ Φ⁻¹(F(X))``,
        the inverse of :meth:`from_germ`."""
        X = self._points(X, "X")
        Y = np.column_stack([m.to_normal(X[:, j]) for j, m in enumerate(self.marginals)])
        bad = ~np.isfinite(Y).all(axis=0)
        if bad.any():
            j = int(np.argmax(bad))
            low, high = self.marginals[j].support
            raise ValueError(f"JointDistribution.to_germ: {self.names[j]} has values on or outside the "
                             f"support ({low:g}, {high:g}); allowed values strictly inside")
        return scipy.linalg.solve_triangular(self.cholesky, Y.T, lower=True).T

    def pearson_correlation(self, nodes: int = 64) -> np.ndarray:
        """The Pearson correlation matrix of the physical values, shape ``(d, d)``.

        ``corr(X_i, X_j) = E[(T_i(Y_i) − m_i)(T_j(Y_j) − m_j)] / (s_i s_j)`` with ``(Y_i, Y_j)`` standard
        normals of correlation ``R_ij`` and ``T = F⁻¹∘Φ``, by a ``nodes × nodes`` Gauss–Hermite
        product rule (the moments ``m``, ``s`` by the same rule, so the diagonal is exactly 1). For
        two lognormals it approaches ``(exp(R σ_i σ_j) − 1) / sqrt((exp σ_i² − 1)(exp σ_j² − 1))``.
        """
        if isinstance(nodes, bool) or not isinstance(nodes, numbers.Integral) or not 2 <= nodes <= 200:
            raise ValueError(f"pearson_correlation: nodes must be an integer in [2, 200], got {nodes!r}")
        z, w = np.polynomial.hermite_e.hermegauss(int(nodes))
        w = w / math.sqrt(2.0 * math.pi)
        values = [m.from_normal(z) for m in self.marginals]
        means = [float(w @ v) for v in values]
        sds = [math.sqrt(float(w @ (v - mu) ** 2)) for v, mu in zip(values, means)]
        R = np.eye(self.d) if self.correlation is None else self.correlation
        out = np.eye(self.d)
        W = np.outer(w, w)
        for i in range(self.d):
            for j in range(i + 1, self.d):
                rho = R[i, j]
                yj = rho * z[:, None] + math.sqrt(1.0 - rho * rho) * z[None, :]
                xj = self.marginals[j].from_normal(yj)
                cov = np.sum(W * (values[i] - means[i])[:, None] * (xj - means[j]))
                out[i, j] = out[j, i] = cov / (sds[i] * sds[j])
        return out

    def describe(self) -> str:
        """One line per parameter, then the normal-space correlation if any."""
        lines = [f"{name}: {m.describe()}" for name, m in zip(self.names, self.marginals)]
        if not self.independent:
            lines.append(f"normal-space correlation {np.array2string(self.correlation, precision=3)}")
        return "\n".join(lines)

    def _points(self, A: ArrayLike, what: str) -> np.ndarray:
        A = np.asarray(A, dtype=float)
        if A.ndim != 2 or A.shape[1] != self.d or not np.isfinite(A).all():
            raise ValueError(f"JointDistribution: {what} has shape {A.shape}; allowed a finite (n, {self.d}) "
                             f"array, one column per parameter ({', '.join(self.names)})")
        return A


def _correlation(C: ArrayLike, d: int) -> np.ndarray:
    """A validated, read-only copy of a normal-space correlation matrix for ``d`` parameters."""
    R = np.array(C, dtype=float)
    if R.ndim != 2 or R.shape[0] != R.shape[1]:
        raise ValueError(f"correlation must be a square matrix, got shape {R.shape}")
    if R.shape[0] != d:
        raise ValueError(f"correlation is {R.shape[0]}×{R.shape[0]}; allowed {d}×{d}, one row per parameter")
    if not np.isfinite(R).all():
        raise ValueError("correlation must be finite")
    if not np.allclose(R, R.T, rtol=0.0, atol=1e-12):
        raise ValueError("correlation must be symmetric")
    if not np.allclose(np.diag(R), 1.0, rtol=0.0, atol=1e-12):
        raise ValueError(f"correlation must have a unit diagonal, got {np.diag(R)}")
    if np.abs(R).max() > 1.0 + 1e-12:
        raise ValueError(f"correlation entries must lie in [-1, 1], got {R[np.abs(R) > 1].tolist()}")
    R = 0.5 * (R + R.T)
    np.fill_diagonal(R, 1.0)
    try:
        np.linalg.cholesky(R)
    except np.linalg.LinAlgError:
        low = float(np.linalg.eigvalsh(R)[0])
        raise ValueError(f"correlation must be positive definite (smallest eigenvalue {low:.3g}); a Gaussian "
                         f"copula needs a Cholesky factor") from None
    R.setflags(write=False)
    return R


# ---------------------------------------------------------------------------------------- estimates
@dataclass(frozen=True)
class Estimate:
    """A point estimate ``value`` and its two-sided ``confidence`` interval ``[lower, upper]``."""

    value: float
    lower: float
    upper: float
    confidence: float


@dataclass(frozen=True)
class ConvergencePoint:
    """The estimates from the first ``n`` values of a sample (:func:`convergence`)."""

    n: int
    mean: Estimate
    sd: Estimate
    quantile_levels: tuple[float, ...]
    quantiles: tuple[Estimate, ...]  #: one per level of ``quantile_levels``


def _values(y: ArrayLike, need: int, what: str) -> np.ndarray:
    y = np.asarray(y, dtype=float)
    if y.ndim != 1 or y.size < need or not np.isfinite(y).all():
        raise ValueError(f"{what}: y has shape {y.shape}; allowed a finite 1-D array of at least {need} "
                         f"values")
    return y


def _level(confidence: float) -> float:
    if isinstance(confidence, bool) or not isinstance(confidence, numbers.Real) or not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    return float(confidence)


def mean_estimate(y: ArrayLike, confidence: float = 0.95) -> Estimate:
    """Sample mean with the Student-t interval ``ȳ ± t_{(1+c)/2, n−1} s/√n``.

    Exact for normal data and asymptotically valid (central limit theorem) for any independent,
    identically distributed sample with finite variance; not for a QMC sequence
    (:func:`replicated_mean_estimate`). ``y`` has at least 2 values.
    """
    y = _values(y, 2, "mean_estimate")
    c = _level(confidence)
    m = float(y.mean())
    half = float(scipy.stats.t.ppf(0.5 * (1.0 + c), y.size - 1) * y.std(ddof=1) / math.sqrt(y.size))
    return Estimate(m, m - half, m + half, c)


def sd_estimate(y: ArrayLike, confidence: float = 0.95) -> Estimate:
    """Sample standard deviation ``s`` with an asymptotic interval valid for non-normal data.

    For any distribution with a finite fourth moment, ``Var s² = σ⁴ (κ − (n−3)/(n−1)) / n`` with
    ``κ = μ₄/σ⁴`` the kurtosis (3 for a normal). With the moment estimate
    ``κ̂ = n Σ(y − ȳ)⁴ / (Σ(y − ȳ)²)²`` and the delta method on ``ln s²`` (which keeps the interval
    positive; Bonett 2006, *Comput. Stat. Data Anal.* 50, 775–782, without his small-sample
    adjustments) the interval is ``s · exp(± z_{(1+c)/2} sqrt((κ̂ − (n−3)/(n−1))/n) / 2)``. Heavy tails
    make ``κ̂`` and hence the interval too small at small ``n``. ``y`` has at least 4 values.
    """
    y = _values(y, 4, "sd_estimate")
    c = _level(confidence)
    n = y.size
    dev = y - y.mean()
    m2 = float(dev @ dev)
    s = math.sqrt(m2 / (n - 1))
    if m2 == 0.0:
        return Estimate(0.0, 0.0, 0.0, c)
    kurtosis = n * float(np.sum(dev**4)) / (m2 * m2)
    half = float(scipy.special.ndtri(0.5 * (1.0 + c))) * math.sqrt((kurtosis - (n - 3) / (n - 1)) / n) / 2.0
    return Estimate(s, s * math.exp(-half), s * math.exp(half), c)


def quantile_estimate(y: ArrayLike, q: float, confidence: float = 0.95) -> Estimate:
    """The ``q`` quantile (``numpy.quantile``, linear) with a distribution-free order-statistic interval.

    For a continuous distribution the count of values below the true quantile ``ξ_q`` is binomial
    ``B(n, q)``, so ``P(y_(r) ≤ ξ_q ≤ y_(s)) = B(s−1) − B(r−1)`` for order statistics ``r < s``
    (David & Nagaraja 2003, *Order Statistics*, §7.1). With ``α = 1 − confidence``, ``r`` is the
    smallest ``k`` with ``B(k) ≥ α/2`` and ``s − 1`` the smallest ``k`` with ``B(k) ≥ 1 − α/2``, so the
    coverage is at least ``confidence`` (the ranks of ``scipy.stats.quantile_test``). Where ``n`` is
    too small for a rank to exist the bound is ``∓inf`` (no finite bound at that confidence).
    """
    y = np.sort(_values(y, 1, "quantile_estimate"))
    if isinstance(q, bool) or not isinstance(q, numbers.Real) or not 0.0 < q < 1.0:
        raise ValueError(f"quantile_estimate: q must be in (0, 1), got {q!r}")
    c = _level(confidence)
    n = y.size
    binom = scipy.stats.binom(n, q)
    alpha = 1.0 - c
    r = int(binom.ppf(0.5 * alpha))            # 1-based rank of the lower bound
    s = int(binom.isf(0.5 * alpha)) + 1        # 1-based rank of the upper bound
    lower = float(y[r - 1]) if r >= 1 else -math.inf
    upper = float(y[s - 1]) if s <= n else math.inf
    return Estimate(float(np.quantile(y, q)), lower, upper, c)


def probability_estimate(count: int, n: int, confidence: float = 0.95,
                         method: Literal["wilson", "clopper_pearson"] = "wilson") -> Estimate:
    """A probability from ``count`` successes in ``n`` independent trials, e.g. P(constraint violated).

    ``"wilson"`` (default): the Wilson (1927) score interval
    ``(k + z²/2 ± z sqrt(k(n−k)/n + z²/4)) / (n + z²)``, close to nominal coverage on average
    (Brown, Cai & DasGupta 2001, *Stat. Sci.* 16, 101–133); ``"clopper_pearson"``: the exact
    Clopper & Pearson (1934) interval from beta quantiles, coverage at least ``confidence`` for
    every ``p``. Both give ``[0, u]`` for ``count = 0`` and ``[l, 1]`` for ``count = n``.
    """
    for name, v in (("count", count), ("n", n)):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral):
            raise ValueError(f"probability_estimate: {name} must be an integer, got {v!r}")
    if n < 1 or not 0 <= count <= n:
        raise ValueError(f"probability_estimate: need 0 ≤ count ≤ n and n ≥ 1, got count {count}, n {n}")
    c = _level(confidence)
    k, n = int(count), int(n)
    if method == "wilson":
        z = float(scipy.special.ndtri(0.5 * (1.0 + c)))
        centre = (k + 0.5 * z * z) / (n + z * z)
        half = z * math.sqrt(k * (n - k) / n + 0.25 * z * z) / (n + z * z)
        lower, upper = max(centre - half, 0.0), min(centre + half, 1.0)
    elif method == "clopper_pearson":
        alpha = 1.0 - c
        lower = float(scipy.stats.beta.ppf(0.5 * alpha, k, n - k + 1)) if k > 0 else 0.0
        upper = float(scipy.stats.beta.ppf(1.0 - 0.5 * alpha, k + 1, n - k)) if k < n else 1.0
    else:
        raise ValueError(f"probability_estimate: method {method!r} is not one of wilson, clopper_pearson")
    return Estimate(k / n, 0.0 if k == 0 else lower, 1.0 if k == n else upper, c)


def replicated_mean_estimate(y_reps: ArrayLike, confidence: float = 0.95) -> Estimate:
    """Mean of a randomised QMC estimate from ``R`` independent scrambles, ``y_reps`` of shape ``(R, n)``.

    One scrambled sequence gives an unbiased mean but no valid error estimate (its points are not
    independent); the means of ``R ≥ 2`` independent scrambles are independent and identically
    distributed (Owen 1997, "Monte Carlo variance of scrambled net quadrature", *SIAM J. Numer. Anal.*
    34, 1884–1910), so the t interval of :func:`mean_estimate` over the ``R`` replicate means applies.
    """
    Y = np.asarray(y_reps, dtype=float)
    if Y.ndim != 2 or Y.shape[0] < 2 or Y.shape[1] < 1 or not np.isfinite(Y).all():
        raise ValueError(f"replicated_mean_estimate: y_reps has shape {Y.shape}; allowed a finite (R, n) "
                         f"array with R ≥ 2 replicates")
    return mean_estimate(Y.mean(axis=1), confidence)


def convergence(y: ArrayLike, sizes: ArrayLike, quantiles: tuple[float, ...] = (0.05, 0.5, 0.95),
                confidence: float = 0.95) -> list[ConvergencePoint]:
    """Mean, standard deviation and quantile estimates from the first ``n`` values of ``y`` for each
    ``n`` in ``sizes`` (each in ``[4, len(y)]``): the data of a convergence plot.

    ``y`` must be an independent (Monte Carlo) sample in the order drawn; the intervals are those of
    :func:`mean_estimate`, :func:`sd_estimate` and :func:`quantile_estimate`.
    """
    y = _values(y, 4, "convergence")
    sizes_ = np.asarray(sizes)
    if sizes_.ndim != 1 or sizes_.size == 0 or not np.issubdtype(sizes_.dtype, np.integer) \
            or sizes_.min() < 4 or sizes_.max() > y.size:
        raise ValueError(f"convergence: sizes must be integers in [4, {y.size}], got "
                         f"{np.asarray(sizes).tolist()}")
    levels = tuple(float(q) for q in quantiles)
    out = []
    for n in sizes_.tolist():
        head = y[:n]
        out.append(ConvergencePoint(n, mean_estimate(head, confidence), sd_estimate(head, confidence), levels,
                                    tuple(quantile_estimate(head, q, confidence) for q in levels)))
    return out
