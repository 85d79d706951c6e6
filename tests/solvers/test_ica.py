"""The workbench ICA (book Sec. 5.3.1): closed-form optima, budget, determinism, internals."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.solvers import SolverPreset, solve
from workbench.solvers.ica import ImperialistCompetitive, assimilate, colony_counts, normalised_power, to_box


def preset(budget: int = 3000, **options) -> SolverPreset:
    return SolverPreset("ica", "workbench.ica", budget=budget, options={"decades": 1000, **options})


@pytest.mark.parametrize("budget", [100, 1234])
def test_budget_is_never_exceeded(circle, budget):
    r = solve(circle, preset(budget=budget, stop_at_one_empire=False), seed=0)
    # 80 initial countries, then decades of at most 79 colonies
    assert budget - 80 < r.n_evaluations <= budget
    assert r.history[-1][0] == r.n_evaluations


@pytest.mark.parametrize("options", [{"imperialist_step": 0.03},
                                     {"assimilation": "per_variable", "bounds": "reflect"}])
def test_the_non_book_options_keep_the_budget_and_reach_the_minimum(rosenbrock, options):
    r = solve(rosenbrock, preset(budget=3000, stop_at_one_empire=False, **options), seed=0)
    assert 3000 - 80 < r.n_evaluations <= 3000  # the imperialists' trials are in the batch
    assert r.objectives["f"] < 1e-2


def test_uniting_close_empires_ends_the_run_early(circle):
    # a threshold of the whole box diagonal unites one pair of empires every decade
    r = solve(circle, preset(budget=10**5, uniting_threshold=1.0), seed=0)
    assert r.n_evaluations <= 80 + 3 * 79


def test_unknown_choice_is_named(circle):
    with pytest.raises(ValueError, match=r"workbench\.ica option 'assimilation' = 'spiral'"):
        solve(circle, preset(assimilation="spiral"), 0)


def test_the_decades_limit_the_run(circle):
    r = solve(circle, preset(budget=10**5, decades=3), seed=0)
    # 76 colonies evaluated per decade, one more for each empire that collapsed
    assert 80 + 3 * 76 <= r.n_evaluations <= 80 + 3 * 79
    assert r.message == "4 generations"


def test_it_stops_when_one_empire_is_left(circle):
    # 2 empires of 2 countries each: the weaker loses its only colony in decade 1
    r = solve(circle, preset(budget=10**4, countries=4, imperialists=2), seed=0)
    assert r.n_evaluations == 4 + 2


def test_options_that_do_not_fit_together_are_rejected_before_the_run(circle):
    with pytest.raises(ValueError, match="at least one colony per empire: countries 5 < 2 x imperialists 3"):
        solve(circle, preset(countries=5, imperialists=3), 0)
    with pytest.raises(ValueError, match="budget 50 is smaller than countries 80"):
        solve(circle, SolverPreset("ica", "workbench.ica", budget=50), 0)


# ------------------------------------------------------------------ internals
def test_normalised_power_by_hand():
    # costs 1, 2, 4, 5: C = 5 - c = 4, 3, 1, 0 (Eq. 5.37); P = C / 8 (Eq. 5.38)
    np.testing.assert_allclose(normalised_power(np.array([1.0, 2.0, 4.0, 5.0])),
                               [0.5, 0.375, 0.125, 0.0])
    np.testing.assert_allclose(normalised_power(np.array([3.0, 3.0])), [0.5, 0.5])


def test_colony_counts_round_and_give_every_empire_one():
    # round(P * 76) = 38, 28.5 -> 28, 9.5 -> 10, 0 (sum 76); the weakest gets one from the strongest
    assert colony_counts(np.array([0.5, 0.375, 0.125, 0.0]), 76).tolist() == [37, 28, 10, 1]
    # rounding short of N_col: the most powerful empires take the remainder
    assert colony_counts(np.array([1 / 3, 1 / 3, 1 / 3]), 10).tolist() == [4, 3, 3]


def test_assimilation_moves_along_the_line_without_deviation():
    rng = np.random.default_rng(0)
    colonies = np.full((2000, 3), 0.2)
    imperialist = np.full((2000, 3), 0.5)
    moved = assimilate(colonies, imperialist, beta=2.0, gamma=0.0, rng=rng)
    step = moved - colonies
    np.testing.assert_allclose(step[:, 0], step[:, 1])  # on the line, towards the imperialist
    x = np.linalg.norm(step, axis=1) / np.linalg.norm(imperialist[0] - colonies[0])
    assert x.min() >= 0 and x.max() <= 2 + 1e-12  # x ~ U(0, 2 d), clipped to the box
    assert np.mean(x) == pytest.approx(1.0, abs=0.03)


def test_per_variable_assimilation_draws_every_variable_apart():
    rng = np.random.default_rng(2)
    colonies, imperialist = np.full((2000, 3), 0.2), np.full((2000, 3), 0.5)
    ratio = (assimilate(colonies, imperialist, 1.5, 0.5, rng, mode="per_variable") - colonies) / 0.3
    assert ratio.min() >= 0 and ratio.max() <= 1.5  # U(0, beta) of each variable's distance
    assert np.mean(ratio) == pytest.approx(0.75, abs=0.03)
    assert np.std(ratio[:, 0] - ratio[:, 1]) > 0.3  # off the colony-imperialist line


def test_positions_outside_the_box_are_clipped_or_reflected():
    u = np.array([-0.2, 0.4, 1.3, 2.5])
    np.testing.assert_allclose(to_box(u, "clip"), [0.0, 0.4, 1.0, 1.0])
    np.testing.assert_allclose(to_box(u, "reflect"), [0.2, 0.4, 0.7, 0.5])


def test_assimilation_deviates_by_at_most_gamma():
    rng = np.random.default_rng(1)
    colonies, imperialist = np.full((500, 4), 0.4), np.full((500, 4), 0.6)
    step = assimilate(colonies, imperialist, beta=1.0, gamma=0.5, rng=rng) - colonies
    e = (imperialist - colonies) / np.linalg.norm(imperialist - colonies, axis=1, keepdims=True)
    angle = np.arccos(np.sum(step * e, axis=1) / np.linalg.norm(step, axis=1))
    assert angle.max() <= 0.5 + 1e-9 and angle.max() > 0.45
    assert np.mean(np.abs(angle)) == pytest.approx(0.25, abs=0.03)  # |θ| ~ U(0, γ)


def _empires(costs: list[float], owner: list[int], imperialist: list[int]) -> ImperialistCompetitive:
    algo = ImperialistCompetitive(countries=len(costs), imperialists=len(imperialist), xi=0.5)
    algo.owner, algo.imperialist = np.array(owner), np.array(imperialist)
    algo.random_state = np.random.default_rng(0)
    return algo


def test_total_cost_by_hand():
    # empire 0: imperialist 1.0, colonies 3, 5 -> 1 + 0.5 * 4 = 3 (Eq. 5.42)
    algo = _empires([1.0, 3.0, 5.0, 2.0, 6.0], [0, 0, 0, 1, 1], [0, 3])
    assert algo.total_costs(np.array([1.0, 3.0, 5.0, 2.0, 6.0])).tolist() == [3.0, 5.0]


def test_competition_moves_the_weakest_colony_and_collapses_an_empty_empire():
    cost = np.array([1.0, 3.0, 5.0, 2.0, 6.0, 9.0, 10.0])
    algo = _empires(cost.tolist(), [0, 0, 0, 1, 1, 2, 2], [0, 3, 5])
    algo._compete(cost)  # T.C = 3, 5, 14.5: empire 2 is weakest; its only colony 6 leaves
    assert algo.owner[6] in (0, 1)
    assert algo.imperialist.tolist() == [0, 3]  # empire 2 collapsed ...
    assert algo.owner[5] == algo.owner[6]  # ... its imperialist went to the winner
    weakest = int(np.argmax(algo.total_costs(cost)))
    colonies = [i for i in np.flatnonzero(algo.owner == weakest) if i != algo.imperialist[weakest]]
    worst = colonies[int(np.argmax(cost[colonies]))]
    algo._compete(cost)  # two empires left: the weakest colony goes to the other one
    assert algo.owner[worst] == 1 - weakest
