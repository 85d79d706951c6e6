"""The robust counterpart of any family: each output replaced by a statistic of it over a fixed sample
of the uncertain parameters (common random numbers), so that every solver, gradient ones included,
optimises a smooth deterministic function.

With ``m`` sample points ``ξ_1 … ξ_m`` of the uncertain parameters (drawn once, from the spec's
``[uncertain.NAME]`` distributions), a design ``x`` has the values ``y_j = y(x, ξ_j)`` and the robust
model gives, per output, one of (:class:`Statistic`)

- ``mean``: ``ȳ = (1/m) Σ y_j``; ``sd``: ``s = sqrt(Σ (y_j − ȳ)² / (m − 1))``;
- ``mean_plus_k_sd`` / ``mean_minus_k_sd``: ``ȳ ± k s`` (a robust objective, Taguchi-style);
- ``quantile``: the sample quantile of level ``q``, linear between order statistics (NumPy's default;
  in CasADi through a sorting network of ``fmin``/``fmax``, Batcher 1968, so the two agree).

A chance constraint ``P(y < L) ≤ p`` (a ``min`` limit; ``P(y > L) ≤ p`` for a ``max`` limit) uses the
kernel-smoothed probability ``P_h = (1/m) Σ Φ((L − y_j) / h)`` (``Φ((y_j − L) / h)``), with Silverman's
bandwidth ``h = 1.06 s m^(−1/5)`` from the sample's own spread ``s`` at the design: the plain count is a
step function of the design, and the sample quantile only piecewise smooth, while ``P_h`` is smooth,
so IPOPT converges (the smoothed indicator of Tong, Cui & Wang, or Norkin 1993). So that the spec's
limit stays the constraint's, the output becomes ``L + (p − P_h)|L|`` for a ``min`` limit and
``L − (p − P_h)|L|`` for a ``max`` limit (``|L|`` taken as 1 when ``L = 0``): it meets ``L`` exactly
when ``P_h ≤ p``. The sample is fixed, so the optimum is that of the sample's problem; :func:`check`
re-estimates the designs with the plain count on a fresh, larger sample.

A design is outside the model's domain when the base model refuses it at any sample point.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from workbench.figures import Curve, Figure, LinePlot, MatrixTable
from workbench.models import backend as bk
from workbench.problems.base import Family, Output, Parameter, Problem

Kind = Literal["mean", "sd", "mean_plus_k_sd", "mean_minus_k_sd", "quantile", "chance"]


@dataclass(frozen=True)
class Statistic:
    """What the robust model gives for an output: ``kind`` with its ``k`` (``mean_plus_k_sd``,
    ``mean_minus_k_sd``), its quantile level ``q`` (``quantile``), or for a chance constraint
    (``chance``) the allowed probability ``q`` of crossing ``limit`` on the side ``side`` (``"min"``:
    ``y < limit`` violates, ``"max"``: ``y > limit``)."""

    kind: Kind = "mean"
    k: float = 0.0
    q: float = 0.5
    limit: float = 0.0
    side: Literal["min", "max"] = "min"

    def _chance(self, ys: Any, mean: Any, sd: Any, m: int, mean_of: Any) -> Any:
        """``limit ± (q − P_h)|limit|``, ``P_h`` the smoothed violation probability (module docstring)."""
        h = 1.06 * sd * m ** -0.2
        excess = [(self.limit - y) if self.side == "min" else (y - self.limit) for y in ys]
        p = mean_of([bk.normal_cdf(e / h) for e in excess])
        scale = abs(self.limit) or 1.0
        return self.limit + (self.q - p) * scale if self.side == "min" else self.limit - (self.q - p) * scale

    def describe(self, output: str) -> str:
        relation = "<" if self.side == "min" else ">"
        return {"mean": f"mean {output}", "sd": f"sd of {output}",
                "mean_plus_k_sd": f"mean + {self.k:g} sd of {output}",
                "mean_minus_k_sd": f"mean − {self.k:g} sd of {output}",
                "quantile": f"{100 * self.q:g} % quantile of {output}",
                "chance": f"P({output} {relation} {self.limit:g}) ≤ {self.q:g}, smoothed"}[self.kind]

    def of(self, Y: np.ndarray) -> np.ndarray:
        """The statistic of each row of ``Y`` (``(n, m)``: ``m`` sample values per design)."""
        if self.kind == "quantile":
            return np.quantile(Y, self.q, axis=1)
        mean = Y.mean(axis=1)
        if self.kind == "chance":
            return self._chance(Y.T, mean, Y.std(axis=1, ddof=1), Y.shape[1], lambda a: np.mean(a, axis=0))
        return mean if self.kind == "mean" else self._moments(mean, Y.std(axis=1, ddof=1))

    def of_symbolic(self, ys: Sequence[Any]) -> Any:
        """The statistic of the ``m`` CasADi expressions ``ys``, as :meth:`of` computes it."""
        m = len(ys)
        if self.kind == "quantile":
            ordered = sorted_network(list(ys))
            h = (m - 1) * self.q
            lo = int(np.floor(h))
            w = h - lo
            return ordered[lo] if w == 0.0 or lo + 1 >= m else (1.0 - w) * ordered[lo] + w * ordered[lo + 1]
        mean = sum(ys) / m
        if self.kind == "mean":
            return mean
        sd = bk.sqrt(sum((y - mean) ** 2 for y in ys) / (m - 1))
        if self.kind == "chance":
            return self._chance(ys, mean, sd, m, lambda a: sum(a) / m)
        return self._moments(mean, sd)

    def _moments(self, mean: Any, sd: Any) -> Any:
        """The statistic of a kind built from the mean and the standard deviation."""
        shifted = {"mean_plus_k_sd": self.k, "mean_minus_k_sd": -self.k}
        return sd if self.kind == "sd" else mean + shifted[self.kind] * sd


def sorted_network(xs: list[Any]) -> list[Any]:
    """``xs`` in ascending order through Batcher's odd–even merge sort of ``fmin``/``fmax`` comparators
    (works on CasADi expressions, whose order is unknown until evaluated); padded to a power of two with
    ``+inf``, which sorts last."""
    n = 1 << max(len(xs) - 1, 0).bit_length()
    a = list(xs) + [np.inf] * (n - len(xs))
    p = 1
    while p < n:
        k = p
        while k >= 1:
            for j in range(k % p, n - k, 2 * k):
                for i in range(min(k, n - j - k)):
                    if (i + j) // (2 * p) == (i + j + k) // (2 * p):
                        lo, hi = a[i + j], a[i + j + k]
                        a[i + j], a[i + j + k] = bk.minimum(lo, hi), bk.maximum(lo, hi)
            k //= 2
        p *= 2
    return a[:len(xs)]


class RobustModel(Family):
    """``base``'s model with each output replaced by its :class:`Statistic` over ``sample`` (``(m, d)``
    values of the uncertain parameters ``names``, SI): ``statistics`` names the statistic per output,
    every other output is its mean. ``joint`` is the uncertain parameters' distribution (for
    :func:`check`'s fresh sample), ``seed`` the sample's. Not a catalogue family: a spec with a
    ``[robust]`` table builds it around its own family."""

    def __init__(self, base: Family, names: Sequence[str], sample: np.ndarray,
                 statistics: Mapping[str, Statistic], joint: Any = None, check_points: int = 4096,
                 seed: int = 0):
        sample = np.asarray(sample, dtype=float)
        if sample.ndim != 2 or sample.shape[1] != len(names) or sample.shape[0] < 2:
            raise ValueError(f"a robust model needs a sample of at least 2 points of {len(names)} uncertain "
                             f"parameters, got shape {sample.shape}")
        self.base, self.names, self.sample = base, tuple(names), sample
        self.statistics = dict(statistics)
        self.joint, self.check_points, self.seed = joint, check_points, seed
        self.name = base.name
        self.description = f"{base.description} (robust: statistics over {sample.shape[0]} samples)"
        self.equations = base.equations
        self.parameters = base.parameters
        self.outputs = tuple(o for o in base.outputs if not o.per_design)

    def parameter(self, name: str) -> Parameter:  # type: ignore[override]
        return self.base.parameter(name)

    def output(self, name: str) -> Output:  # type: ignore[override]
        return self.base.output(name)

    def statistic(self, output: str) -> Statistic:
        return self.statistics.get(output, Statistic())

    def _batch(self, values: Mapping[str, Any]) -> tuple[dict[str, Any], int]:
        """Every design of ``values`` at every sample point: ``n m`` points, design-major."""
        m = self.sample.shape[0]
        arrays = [np.asarray(v) for v in values.values() if isinstance(v, np.ndarray) and v.ndim]
        n = max((a.shape[0] for a in arrays), default=1)
        batch = {k: np.repeat(np.broadcast_to(v, (n,)), m) if isinstance(v, np.ndarray) and v.ndim else v
                 for k, v in values.items()}
        for j, name in enumerate(self.names):
            batch[name] = np.tile(self.sample[:, j], n)
        return batch, n

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        if bk.is_symbolic(*values.values()):
            per_sample = [self.base.model({**values, **dict(zip(self.names, map(float, xi)))})
                          for xi in self.sample]
            return {o.name: self.statistic(o.name).of_symbolic([s[o.name] for s in per_sample])
                    for o in self.outputs}
        batch, n = self._batch(values)
        m = self.sample.shape[0]
        with np.errstate(all="ignore"):
            out = self.base.model(batch)
        return {o.name: self.statistic(o.name).of(np.broadcast_to(np.asarray(out[o.name], dtype=float),
                                                                  (n * m,)).reshape(n, m))
                for o in self.outputs}

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        batch, _ = self._batch(values)
        m = self.sample.shape[0]
        with np.errstate(all="ignore"):
            out = {k: np.broadcast_to(np.asarray(v, dtype=float), (n * m,))
                   for k, v in self.base.model(batch).items()}
        violation, reasons = self.base.domain(batch, n * m, out)
        violation = np.asarray(violation, dtype=float).reshape(n, m)
        first = np.argmax(violation > 0, axis=1)
        return violation.max(axis=1), [reasons[i * m + j] if violation[i, j] > 0 else None
                                       for i, j in enumerate(first)]

    def validate(self, parameters: Mapping[str, Any], variables: Sequence[str]) -> None:
        self.base.validate(parameters, variables)

    def figures(self, problem: Problem, x_best: Mapping[str, float]) -> list[Figure]:
        """The robust optimum against the deterministic one on a fresh sample (:func:`check`)."""
        return check(problem, x_best).figures()


@dataclass(frozen=True, eq=False)
class DesignCheck:
    """One design on the fresh sample: the objective's values and each constraint row's violation
    probability with its Wilson interval."""

    design: str
    x: dict[str, float]
    objective: np.ndarray
    violations: dict[str, tuple[float, float, float]]
    outside: int


@dataclass(frozen=True, eq=False)
class Check:
    """The robust and the deterministic optimum re-estimated on a fresh sample of ``n`` points."""

    problem: Problem
    n: int
    designs: list[DesignCheck]

    def figures(self) -> list[Figure]:
        problem = self.problem
        objective = problem.objectives[0]
        family: RobustModel = problem.family  # type: ignore[assignment]
        stat = family.statistic(objective.name)
        rows = []
        moments = [f"mean {objective.name}", f"sd of {objective.name}"]
        columns = [stat.describe(objective.name), *(c for c in moments if c != stat.describe(objective.name))]
        columns += [f"P({name} violated) (%)" for name in self.designs[0].violations]
        for d in self.designs:
            y = d.objective[np.isfinite(d.objective)]
            value = float(stat.of(y[None, :])[0]) if y.size > 1 else np.nan
            shown = {f"mean {objective.name}": float(y.mean()) if y.size else np.nan,
                     f"sd of {objective.name}": float(y.std(ddof=1)) if y.size > 1 else np.nan}
            rows.append((value, *(shown[c] for c in columns[1:len(columns) - len(d.violations)]),
                         *(100.0 * p for p, _, _ in d.violations.values())))
        robust, deterministic = rows[0][0], rows[1][0]
        cost = -objective.sign * (deterministic - robust) / abs(deterministic) * 100.0  # worse: > 0
        table = MatrixTable(
            f"The robust and the deterministic optimum on a fresh sample of {self.n:,} points of the "
            f"uncertain parameters (not the {family.sample.shape[0]} the robust problem was solved on): "
            f"robustness costs {cost:.2f} % of the {stat.describe(objective.name)}, for the violation "
            "probabilities it buys.", tuple(d.design for d in self.designs), tuple(columns), tuple(rows))
        curves = {}
        for d in self.designs:
            y = np.sort(d.objective[np.isfinite(d.objective)])
            p = (np.arange(1, y.size + 1) - 0.5) / y.size
            keep = np.unique(np.linspace(0, y.size - 1, min(y.size, 400)).round().astype(int))
            curves[d.design] = Curve(y[keep], p[keep])
        unit = problem.family.output(objective.name).unit or "1"
        plot = LinePlot(f"Distribution of {objective.name} on the fresh sample at the robust and the "
                        "deterministic optimum.", curves, xlabel=f"{objective.name} ({unit})",
                        ylabel="cumulative probability (1)", xscale="linear", yscale="linear")
        return [table, plot]


def check(problem: Problem, x_robust: Mapping[str, float]) -> Check:
    """The robust optimum ``x_robust`` of ``problem`` (a :class:`RobustModel` problem) and the optimum of
    the same problem on the base model at the uncertain parameters' nominal values (IPOPT, its seeded
    starts), each evaluated on a fresh sample (``check_points`` points, seed + 1 of the robust
    sample's) of the base model: the objective's values and each constraint row's violation probability
    (Wilson interval)."""
    from workbench import uncertainty
    from workbench.solvers import solve
    from workbench.spec import load_preset

    family: RobustModel = problem.family  # type: ignore[assignment]
    nominal = Problem(name=problem.name, family=family.base, parameters=dict(problem.parameters),
                      variables=list(problem.variables), objectives=problem.objectives,
                      constraints=problem.constraints, title=problem.title)
    deterministic = solve(nominal, load_preset("ipopt"), 0)
    x_det = deterministic.x if deterministic.ok else dict(x_robust)
    fresh = family.joint.sample(family.check_points, "mc", family.seed + 1)
    designs = []
    for label, x in (("robust optimum", dict(x_robust)), ("deterministic optimum", dict(x_det))):
        params = {**problem.parameters, **x}
        values = {**params, **{name: fresh[:, j] for j, name in enumerate(family.names)}}
        n = fresh.shape[0]
        with np.errstate(all="ignore"):
            out = {k: np.broadcast_to(np.asarray(v, dtype=float), (n,))
                   for k, v in family.base.model(values).items()}
        violation, _ = family.base.domain(values, n, out)
        inside = np.asarray(violation) <= 0
        ineq, eq = problem.constraint_rows()
        probabilities = {}
        for c, relation, limit, _ in [*ineq, *eq]:
            y = out[c.name][inside]
            bad = (y > limit) if relation == "<=" else (y < limit) if relation == ">=" else (y != limit)
            e = uncertainty.probability_estimate(int(bad.sum()), max(int(inside.sum()), 1))
            probabilities[f"{c.name} {relation} {limit:g}"] = (e.value, e.lower, e.upper)
        designs.append(DesignCheck(label, x, np.where(inside, out[problem.objectives[0].name], np.nan),
                                   probabilities, int((~inside).sum())))
    return Check(problem, fresh.shape[0], designs)

