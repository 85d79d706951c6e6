"""Takagi–Sugeno fuzzy model tuned by differential evolution, the book's TS–DE model (Sec. 5.2.4).

Model (Takagi & Sugeno 1985, "Fuzzy identification of systems and its applications to modeling and
control", *IEEE Trans. SMC* 15, 116–132; book Eqs. 5.26–5.30): ``R`` rules, each with its own Gaussian
MF on every input (a scatter partition, so ``R`` does not grow with the number of inputs), product
firing strengths, normalisation and first-order consequents ``f_r = p_rᵀ x + t_r``; the layers are
:class:`~.anfis.SugenoModel`'s, over the inputs normalised to ``[-1, 1]`` by Eq. 5.32.

Tuning
    Differential evolution (Storn & Price 1997, "Differential evolution – a simple and efficient
    heuristic for global optimization over continuous spaces", *J. Global Optim.* 11, 341–359; book
    Eqs. 5.21–5.25 with the crossover of Eq. 5.24 corrected to ``rand > CR``) minimises the training MSE
    (Eq. 5.31) with ``scipy.optimize.differential_evolution``: the book's ``rand/1/bin`` strategy
    (Eq. 5.23) with constant ``F`` and ``CR`` (default 0.5 and 0.9, Storn & Price's suggested start; on
    the tests' data ``F = 0.7`` ended 150 generations at a 4000× larger MSE); generation-synchronous
    updates, so that the whole population is evaluated at once by a vectorised objective; a
    Latin-hypercube initial population of ``popsize · D`` members from :func:`workbench.doe.unit_points`;
    and scipy's default convergence test (population spread ≤ 1 % of its mean energy) besides
    ``maxiter``. Polishing is off: the result is DE's own (a gradient polish would make it a hybrid), and
    the least-squares consequents are already optimal for its premises.
``consequents="least_squares"`` (the default)
    DE tunes the premises only (``R · d`` centres in ``[-1, 1]``, ``R · d`` widths in
    ``[0.1, 2]``: a twentieth of the normalised range to all of it) and each candidate's consequents are
    the least-squares solution of its layer-4 regressors, as in Jang's hybrid learning. The MSE is then a
    function of far fewer, better-scaled parameters, and DE searches only the nonlinear part.
``consequents="de"`` (the book's pure DE)
    DE also tunes the ``R (d + 1)`` consequents, each slope in ``±Δy`` and each offset in
    ``[min y - Δy, max y + Δy]`` for the output range ``Δy`` (a plane over the normalised box then spans
    up to twice the data's range).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np
from scipy.optimize import differential_evolution

from workbench.doe import unit_points
from workbench.surrogates.anfis import (
    SugenoModel,
    least_squares,
    normalised_strengths,
    regressors,
)
from workbench.surrogates.base import Scaling, check_training

__all__ = ["CONSEQUENTS", "MAX_PARAMETERS", "TSFuzzy", "fit_ts_fuzzy"]

Consequents = Literal["least_squares", "de"]
CONSEQUENTS: tuple[str, ...] = get_args(Consequents)
MAX_PARAMETERS = 200
"""Largest DE search dimension ``D``: the population has ``popsize · D`` members, each an ``n × R × d``
array in the vectorised objective."""
WIDTHS = (0.1, 2.0)
CHUNK = 4_000_000
"""Numbers per block of population members evaluated together (bounds the objective's memory)."""


@dataclass(frozen=True)
class TSFuzzy(SugenoModel):
    """A Takagi–Sugeno model tuned by :func:`fit_ts_fuzzy`."""

    consequents_by: Consequents  #: how the consequents were found
    mse: float               #: training MSE of the result (Eq. 5.31)
    initial_mse: float       #: lowest training MSE of DE's initial population
    generations: int         #: DE generations run
    evaluations: int         #: candidate models DE evaluated (population members over all generations)


@dataclass(frozen=True)
class _Layout:
    """How one DE vector holds the premises (and, for pure DE, the consequents) of ``R`` rules."""

    R: int
    d: int
    consequents: Consequents

    @property
    def size(self) -> int:
        return 2 * self.R * self.d + (self.R * (self.d + 1) if self.consequents == "de" else 0)

    def bounds(self, y: np.ndarray) -> np.ndarray:
        R, d = self.R, self.d
        rows = [np.tile([-1.0, 1.0], (R * d, 1)), np.tile(WIDTHS, (R * d, 1))]
        if self.consequents == "de":
            span = float(y.max() - y.min()) or 1.0
            plane = np.tile(np.r_[np.tile([-span, span], (d, 1)),
                                  [[y.min() - span, y.max() + span]]], (R, 1))
            rows.append(plane)
        return np.vstack(rows)

    def split(self, V: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Centres, widths ``(S, R, d)`` and consequents ``(S, R, d + 1)`` (None: by least squares) of the
        rows of ``V`` (``(S, D)``)."""
        R, d = self.R, self.d
        c = V[:, :R * d].reshape(-1, R, d)
        s = V[:, R * d:2 * R * d].reshape(-1, R, d)
        theta = V[:, 2 * R * d:].reshape(-1, R, d + 1) if self.consequents == "de" else None
        return c, s, theta


def _fit_block(layout: _Layout, Xn: np.ndarray, y: np.ndarray, V: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Training MSEs ``(S,)`` and consequents ``(S, R, d + 1)`` of the DE vectors ``V`` (``(S, D)``)."""
    c, s, theta = layout.split(V)
    Phi = regressors(normalised_strengths(Xn, c, s), Xn)
    flat = least_squares(Phi, y) if theta is None else theta.reshape(len(V), -1)
    e = np.einsum("snk,sk->sn", Phi, flat) - y
    return np.mean(e * e, axis=-1), flat.reshape(len(V), layout.R, layout.d + 1)


def _mse(layout: _Layout, Xn: np.ndarray, y: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Training MSEs of the DE vectors ``V`` (``(S, D)``), a block of members at a time."""
    block = max(1, CHUNK // (Xn.shape[0] * layout.R * (layout.d + 1)))
    return np.concatenate([_fit_block(layout, Xn, y, V[i:i + block])[0] for i in range(0, len(V), block)])


def fit_ts_fuzzy(X: Any, y: Any, rules: int = 3, seed: int = 0, maxiter: int = 100, popsize: int = 15,
                 consequents: Consequents = "least_squares", mutation: float = 0.5,
                 recombination: float = 0.9) -> TSFuzzy:
    """Fit a Takagi–Sugeno model of ``rules`` rules by differential evolution (module docstring).

    Parameters
    ----------
    X, y
        Training data, finite, shapes ``(n, d)`` and ``(n,)``, with ``n ≥ rules · (d + 1)``.
    rules
        Number of rules ``R``, ≥ 1.
    seed
        Seed of the initial population and of DE's mutation and crossover, ≥ 0.
    maxiter, popsize
        DE generations (≥ 1) and population size per parameter (≥ 1; at least 5 members in all).
    consequents
        ``"least_squares"``: DE tunes the premises, least squares the consequents; ``"de"``: DE tunes both
        (the book's method).
    mutation, recombination
        DE's ``F`` in ``(0, 2]`` (Eq. 5.23) and ``CR`` in ``[0, 1]`` (Eq. 5.24).

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed.
    """
    X, y = check_training(X, y)
    n, d = X.shape
    if int(rules) != rules or rules < 1:
        raise ValueError(f"rules = {rules!r}: allowed an integer ≥ 1")
    if consequents not in CONSEQUENTS:
        raise ValueError(f"consequents = {consequents!r}: allowed one of {', '.join(CONSEQUENTS)}")
    layout = _Layout(int(rules), d, consequents)
    if layout.size > MAX_PARAMETERS:
        raise ValueError(f"{layout.size} DE parameters for {rules} rules on {d} inputs: allowed ≤ "
                         f"{MAX_PARAMETERS} (the population grows as popsize × D)")
    if n < layout.R * (d + 1):
        raise ValueError(f"{n} training points: allowed n ≥ {layout.R * (d + 1)}, the {layout.R} rules' "
                         f"consequent parameters")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"seed = {seed!r}: allowed an integer ≥ 0")
    if int(maxiter) != maxiter or maxiter < 1:
        raise ValueError(f"maxiter = {maxiter!r}: allowed an integer ≥ 1")
    if int(popsize) != popsize or popsize < 1:
        raise ValueError(f"popsize = {popsize!r}: allowed an integer ≥ 1")
    if not 0.0 < mutation <= 2.0:
        raise ValueError(f"mutation = {mutation!r}: allowed F in (0, 2]")
    if not 0.0 <= recombination <= 1.0:
        raise ValueError(f"recombination = {recombination!r}: allowed CR in [0, 1]")
    scaling = Scaling.of(X)
    Xn = scaling.forward(X)
    bounds = layout.bounds(y)
    init = bounds[:, 0] + unit_points("latin_hypercube", layout.size, n=max(5, int(popsize) * layout.size),
                                      seed=int(seed)) * (bounds[:, 1] - bounds[:, 0])
    evaluated = [0]

    def objective(V: np.ndarray) -> np.ndarray:
        evaluated[0] += V.shape[1]
        return _mse(layout, Xn, y, V.T)

    res = differential_evolution(objective, bounds, strategy="rand1bin",
                                 maxiter=int(maxiter), mutation=float(mutation),
                                 recombination=float(recombination), rng=int(seed), polish=False, init=init,
                                 updating="deferred", vectorized=True)
    mse, theta = _fit_block(layout, Xn, y, res.x[None, :])
    c, s, _ = layout.split(res.x[None, :])
    tag = "de+lse" if consequents == "least_squares" else "de"
    return TSFuzzy(name=f"ts-fuzzy {layout.R} rules ({tag})", scaling=scaling, centres=c[0], widths=s[0],
                   consequents=theta[0], consequents_by=consequents, mse=float(mse[0]),
                   initial_mse=float(_mse(layout, Xn, y, init).min()), generations=int(res.nit),
                   evaluations=evaluated[0])
