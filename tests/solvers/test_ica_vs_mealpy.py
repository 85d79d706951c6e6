"""Our ICA against mealpy's ``ICA.OriginalICA`` (an independent implementation).

At equal evaluation budget (mealpy is credited with the best of its first
``budget`` objective calls, counted by a wrapped objective) and with the
parameters the two share set alike, and mealpy's per-variable assimilation and
imperialist trial step chosen (``benchmarks.bench_ica.MATCHED``), the
median best value over the seeds of ours must not be worse than mealpy's.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from benchmarks.bench_ica import MATCHED, mealpy_ica, ours

BUDGET = 3000


def _medians(name: str, n: int, seeds: range) -> tuple[float, float]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # mealpy's and casadi's chatter
        a = [ours(name, n, s, BUDGET, **MATCHED) for s in seeds]
        b = [mealpy_ica(name, n, s, BUDGET) for s in seeds]
    return float(np.median(a)), float(np.median(b))


@pytest.mark.parametrize("name", ["sphere", "rastrigin"])
@pytest.mark.parametrize("n", [2, 10])
def test_median_not_worse_than_mealpy(name, n):
    mine, theirs = _medians(name, n, range(10))
    assert mine <= theirs, (mine, theirs)


STUDY = [(name, n) for name in ("sphere", "rastrigin", "rosenbrock", "ackley") for n in (2, 5, 10)]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "n"), STUDY)
def test_median_not_worse_than_mealpy_over_30_seeds(name, n):
    mine, theirs = _medians(name, n, range(30))
    assert mine <= theirs, (mine, theirs)


def test_mealpy_is_given_exactly_the_budget():
    # the wrapper counts mealpy's calls and refuses to credit it with fewer
    assert np.isfinite(mealpy_ica("sphere", 2, 0, 500))
