"""Polynomial chaos expansions by least squares: a generic tool that knows no vehicle.

A response ``y(X)`` of uncertain inputs (:class:`workbench.uncertainty.JointDistribution`) is
approximated by ``ŷ = Σ_α c_α Ψ_α``, a sum over every multi-index ``α`` of total degree ``|α| ≤ p``
(``P = (d+p)!/(d! p!)`` terms) of products ``Ψ_α = Π_j ψ_{α_j}(ξ_j)`` of univariate polynomials
orthonormal under the law of ``ξ_j`` (the Wiener–Askey scheme of Xiu & Karniadakis 2002,
*SIAM J. Sci. Comput.* 24, 619–644):

* independent inputs: ``ξ = X`` and ``ψ`` are the polynomials of each marginal itself (Legendre for a
  uniform, Hermite for a normal, Stieltjes-built ones for a lognormal or a truncated law), from
  ``chaospy.generate_expansion`` of the marginal's chaospy counterpart;
* correlated inputs: ``ξ = Z``, the independent standard normal germ of the Nataf transform
  ``X = T(Z)`` (:meth:`~workbench.uncertainty.JointDistribution.from_germ`), and ``ψ`` are Hermite.

The coefficients are fitted by least squares on ``n ≥ 2P`` points (point collocation; Hosder, Walters
& Balch 2007, "Efficient sampling for non-intrusive polynomial chaos applications with multiple
uncertain input variables", AIAA 2007-1939, oversampling ratio 2). Because the basis is orthonormal,
the mean is ``c_0``, the variance ``Σ_{α≠0} c_α²`` and the Sobol' indices are sums of squared
coefficients (Sudret 2008, "Global sensitivity analysis using polynomial chaos expansions",
*Reliab. Eng. Syst. Saf.* 93, 964–979): ``S_i`` over the ``α`` with only ``α_i > 0``, ``S_i^T``
over every ``α`` with ``α_i > 0``. For correlated inputs these are the indices of the germ variables
``Z_i`` (``Z_1`` drives ``X_1`` alone, ``Z_2`` what ``X_2`` adds to it, ...; the Cholesky order of
the names), not of the physical inputs. The fit quality is the leave-one-out error in closed form,
``ε_LOO = mean(((y − ŷ)/(1 − h))²) / var(y)`` with ``h`` the leverages (Blatman & Sudret 2010,
"An adaptive algorithm to build up sparse polynomial chaos expansions for stochastic finite element
analysis", *Prob. Eng. Mech.* 25, 183–197).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any

import chaospy
import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from workbench.uncertainty import JointDistribution, LogNormal, Marginal, Normal, Truncated, Uniform

__all__ = ["OVERSAMPLING", "ChaosDesign", "PolynomialChaos", "chaos_design", "fit_chaos", "n_terms"]

#: least-squares points per expansion term at the least (Hosder et al. 2007)
OVERSAMPLING = 2


def n_terms(d: int, order: int) -> int:
    """Number of terms ``(d + p)! / (d! p!)`` of a total-degree-``p`` expansion in ``d`` variables."""
    return math.comb(d + order, order)


def _order(order: Any) -> int:
    if isinstance(order, bool) or not isinstance(order, numbers.Integral) or order < 1:
        raise ValueError(f"a chaos expansion's order must be an integer ≥ 1, got {order!r}")
    return int(order)


@dataclass(frozen=True)
class ChaosDesign:
    """Where to evaluate a model for :func:`fit_chaos` (:func:`chaos_design`)."""

    points: np.ndarray  #: physical points ``(n, d)``, in the order of the joint's names
    germ: np.ndarray    #: their independent standard normals ``Z`` (``points = joint.from_germ(germ)``)
    order: int          #: the expansion order the design is sized for


def chaos_design(joint: JointDistribution, order: int, n: int | None = None, seed: int = 0,
                 method: str = "sobol") -> ChaosDesign:
    """Points for a least-squares expansion of ``order``: ``n`` (default: ``2P``, for ``"sobol"`` rounded
    up to a power of two) points of :meth:`JointDistribution.sample` with ``method`` and ``seed``.

    Raises
    ------
    ValueError
        ``n < 2P`` (too few points for the least squares), or a bad order, method or seed.
    """
    order = _order(order)
    need = OVERSAMPLING * n_terms(joint.d, order)
    if n is None:
        n = 2 ** math.ceil(math.log2(need)) if method == "sobol" else need
    _enough(n, joint.d, order)
    points = joint.sample(n, method, seed)
    return ChaosDesign(points=points, germ=joint.to_germ(points), order=order)


def _enough(n: Any, d: int, order: int) -> None:
    P = n_terms(d, order)
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < OVERSAMPLING * P:
        raise ValueError(f"{n!r} points for {P} terms (order {order}, {d} inputs); least squares needs at "
                         f"least {OVERSAMPLING} × {P} = {OVERSAMPLING * P} (Hosder et al. 2007)")


def _chaospy(m: Marginal) -> chaospy.Distribution:
    """The chaospy distribution of a marginal (the same law, for its orthogonal polynomials)."""
    if isinstance(m, Normal):
        return chaospy.Normal(mu=m.mean, sigma=m.sd)
    if isinstance(m, LogNormal):
        return chaospy.LogNormal(mu=math.log(m.median), sigma=m.log_sd)
    if isinstance(m, Uniform):
        return chaospy.Uniform(lower=m.lower, upper=m.upper)
    if isinstance(m, Truncated):
        bounds = {k: v for k, v in (("lower", m.lower), ("upper", m.upper)) if v is not None}
        return chaospy.Trunc(_chaospy(m.base), **bounds)
    raise TypeError(f"no chaospy counterpart for {type(m).__name__}")


@dataclass(frozen=True, eq=False)
class PolynomialChaos:
    """A fitted polynomial chaos expansion (:func:`fit_chaos`)."""

    joint: JointDistribution
    order: int
    terms: np.ndarray          #: multi-indices ``α``, ``(P, d)`` integers, graded (``terms[0] = 0``)
    coefficients: np.ndarray   #: ``c_α``, ``(P,)``, in the units of the response
    loo_error: float           #: relative leave-one-out error ``ε_LOO`` (0 for a constant response)
    n_points: int              #: points the coefficients were fitted on
    _bases: tuple[Any, ...] = field(repr=False)  # per input: orthonormal ψ_0 … ψ_p (numpoly)

    @property
    def in_germ(self) -> bool:
        """True when the expansion is in the Gaussian germ ``Z`` (correlated inputs): the Sobol'
        indices are then those of the germ variables, not of the physical inputs."""
        return not self.joint.independent

    @property
    def mean(self) -> float:
        """``c_0``: the constant term (``Ψ_0 = 1``, every other term has mean 0)."""
        return float(self.coefficients[0])

    @property
    def variance(self) -> float:
        """``Σ_{α≠0} c_α²`` (orthonormal terms)."""
        return float(np.sum(self.coefficients[1:] ** 2))

    @property
    def sd(self) -> float:
        """Standard deviation ``sqrt(variance)``."""
        return math.sqrt(self.variance)

    @property
    def first_order(self) -> np.ndarray:
        """First-order Sobol' indices ``S_i``, ``(d,)`` in the order of the names (zeros for a
        constant response)."""
        alone = (self.terms > 0) & ((self.terms > 0).sum(axis=1, keepdims=True) == 1)
        return self._share(alone)

    @property
    def total_order(self) -> np.ndarray:
        """Total-order Sobol' indices ``S_i^T``, ``(d,)`` in the order of the names."""
        return self._share(self.terms > 0)

    def _share(self, mask: np.ndarray) -> np.ndarray:
        V = self.variance
        c2 = self.coefficients**2
        return (c2 @ mask) / V if V > 0.0 else np.zeros(self.joint.d)

    def predict(self, X: ArrayLike) -> np.ndarray:
        """The expansion at physical points ``X`` (``(n, d)``), shape ``(n,)``."""
        return _basis(self._bases, self.terms, _coordinates(self.joint, X)) @ self.coefficients


def _coordinates(joint: JointDistribution, X: ArrayLike) -> np.ndarray:
    """The variables the expansion is in: ``X`` itself for independent inputs, else the germ."""
    if not joint.independent:
        return joint.to_germ(X)
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] != joint.d or not np.isfinite(X).all():
        raise ValueError(f"points have shape {X.shape}; allowed a finite (n, {joint.d}) array, one column "
                         f"per input ({', '.join(joint.names)})")
    for j, (name, m) in enumerate(zip(joint.names, joint.marginals)):
        low, high = m.support
        if not np.all((X[:, j] >= low) & (X[:, j] <= high)):
            raise ValueError(f"points: {name} has values outside its support [{low:g}, {high:g}]")
    return X


def _basis(bases: tuple[Any, ...], terms: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """``Ψ_α(ξ)`` for every point and term, ``(n, P)``."""
    A = np.ones((xi.shape[0], terms.shape[0]))
    for j, psi in enumerate(bases):
        V = np.asarray(psi(xi[:, j]))          # (p + 1, n): ψ_k at every point
        A *= V[terms[:, j]].T
    return A


def fit_chaos(joint: JointDistribution, points: ArrayLike, y: ArrayLike, order: int) -> PolynomialChaos:
    """Least-squares polynomial chaos expansion of total degree ``order`` of ``y`` at ``points``.

    Parameters
    ----------
    joint
        The inputs' distribution; independent inputs expand in their marginals' polynomials,
        correlated ones in Hermite polynomials of the germ (module docstring).
    points
        ``(n, d)`` physical points, inside the support, e.g. ``chaos_design(joint, order).points``;
        ``n ≥ 2P`` (Hosder et al. 2007).
    y
        ``(n,)`` finite responses at ``points``.
    order
        Total degree ``p ≥ 1``.

    Returns
    -------
    PolynomialChaos
        Coefficients from a QR least squares; ``loo_error`` from the leverages ``h_i = ‖Q_i‖²``.
    """
    order = _order(order)
    xi = _coordinates(joint, points)
    n = xi.shape[0]
    _enough(n, joint.d, order)
    y = np.asarray(y, dtype=float)
    if y.shape != (n,) or not np.isfinite(y).all():
        raise ValueError(f"y has shape {y.shape}; allowed finite values of shape ({n},), one per point")
    marginals = joint.marginals if joint.independent else (Normal(0.0, 1.0),) * joint.d
    bases = tuple(chaospy.generate_expansion(order, _chaospy(m), normed=True) for m in marginals)
    terms = np.asarray(chaospy.glexindex(start=0, stop=order + 1, dimensions=joint.d, graded=True,
                                         reverse=True, cross_truncation=1.0), dtype=int)
    A = _basis(bases, terms, xi)
    Q, R = np.linalg.qr(A)
    diag = np.abs(np.diag(R))
    if diag.min() <= 1e-12 * diag.max():
        raise ValueError(f"the {n} points do not determine the {terms.shape[0]} coefficients (rank-deficient "
                         f"basis matrix); allowed points spread over the inputs' support")
    coefficients = scipy.linalg.solve_triangular(R, Q.T @ y)
    leverage = np.sum(Q**2, axis=1)
    loo = (y - A @ coefficients) / (1.0 - leverage)
    var = float(np.var(y, ddof=1))
    loo_error = float(np.mean(loo**2)) / var if var > 0.0 else 0.0
    return PolynomialChaos(joint=joint, order=order, terms=terms, coefficients=coefficients,
                           loo_error=loo_error, n_points=n, _bases=bases)
