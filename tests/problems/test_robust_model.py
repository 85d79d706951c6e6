"""Robust design: the statistics of the robust model (NumPy against CasADi against NumPy's own
quantile), the model on a family against its outputs computed by hand on the same sample, a robust
optimum by IPOPT against the best of several DE runs, the fresh-sample check, and the [robust] table's
refusals."""

from __future__ import annotations

import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.special import ndtr

from tests.conftest import REPO, refused_line
from workbench.problems.rigid_wheel import SoilThrust
from workbench.problems.robust_model import RobustModel, Statistic, check, sorted_network
from workbench.solvers import solve
from workbench.spec import load_preset, load_spec

ROBUST = REPO / "problems" / "tractor_ballast_drawbar_robust.toml"
KINDS = [Statistic("mean"), Statistic("sd"), Statistic("mean_plus_k_sd", k=2.0),
         Statistic("mean_minus_k_sd", k=1.5), Statistic("quantile", q=0.05),
         Statistic("quantile", q=0.9), Statistic("chance", q=0.05, limit=0.5, side="min"),
         Statistic("chance", q=0.1, limit=-0.2, side="max")]


@pytest.mark.parametrize("m", [2, 3, 7, 16, 33])
def test_the_sorting_network_sorts_expressions(m: int):
    x = np.random.default_rng(m).normal(size=m)
    X = ca.MX.sym("x", m)
    f = ca.Function("f", [X], [ca.vertcat(*sorted_network([X[i] for i in range(m)]))])
    np.testing.assert_array_equal(f(x).full().ravel(), np.sort(x))  # fmin/fmax pick values: exact


@pytest.mark.parametrize("stat", KINDS, ids=lambda s: f"{s.kind}-{s.q}")
def test_a_statistic_is_the_same_in_numpy_and_casadi_with_matching_gradient(stat: Statistic):
    rng = np.random.default_rng(4)
    Y = rng.normal(0.3, 1.0, size=(5, 24))
    numpy = stat.of(Y)
    X = ca.MX.sym("y", 24)
    f = ca.Function("f", [X], [stat.of_symbolic([X[i] for i in range(24)])])
    g = ca.Function("g", [X], [ca.gradient(f(X), X)])
    for row, value in zip(Y, numpy, strict=True):
        assert float(f(row)) == pytest.approx(value, rel=1e-13, abs=1e-14)  # the same formula, reordered
        step = 1e-6
        grad = g(row).full().ravel()
        for j in (0, 7, 23):  # central differences: error O(step²) of a smooth statistic, away from kinks
            e = np.zeros(24)
            e[j] = step
            fd = (float(f(row + e)) - float(f(row - e))) / (2 * step)
            assert grad[j] == pytest.approx(fd, abs=1e-6)
    if stat.kind == "quantile":
        np.testing.assert_allclose(numpy, np.quantile(Y, stat.q, axis=1), rtol=0)


def test_the_chance_statistic_is_the_limit_exactly_at_the_allowed_smoothed_probability():
    y = np.random.default_rng(7).normal(1.0, 0.4, size=(1, 64))
    h = 1.06 * y.std(ddof=1) * 64 ** -0.2  # Silverman's bandwidth
    for limit in (0.2, 0.5, 1.0):
        p = float(np.mean(ndtr((limit - y) / h)))  # P_h(y < limit), by hand
        stat = Statistic("chance", q=p, limit=limit, side="min")
        assert stat.of(y)[0] == pytest.approx(limit, rel=1e-12)
        looser = Statistic("chance", q=p + 0.01, limit=limit, side="min")
        assert looser.of(y)[0] > limit  # meets the limit when the smoothed probability is below q


def test_the_robust_model_is_the_sample_statistic_of_the_family_by_hand():
    rng = np.random.default_rng(2)
    sample = np.column_stack([rng.lognormal(math.log(10e3), 0.3, 32), rng.normal(0.52, 0.05, 32)])
    stats = {"maximum_thrust": Statistic("mean_minus_k_sd", k=1.0), "traction_coefficient": Statistic("sd")}
    model = RobustModel(SoilThrust(), ("cohesion", "friction_angle"), sample, stats)
    area = np.array([0.3, 0.5, 0.9])
    values = {p.name: p.default for p in SoilThrust.parameters} | {"contact_area": area}
    out = model.model(values)
    load = values["load"]
    for k, a in enumerate(area):
        thrust = a * sample[:, 0] + load * np.tan(sample[:, 1])  # H = A c + W tan φ (Eq. 1.8)
        assert out["maximum_thrust"][k] == pytest.approx(thrust.mean() - thrust.std(ddof=1), rel=1e-12)
        assert out["normal_load"][k] == pytest.approx(load, rel=1e-12)  # level: W, its mean
    a = ca.MX.sym("a")
    f = ca.Function("f", [a], [model.model({**values, "contact_area": a})["maximum_thrust"]])
    for k, value in enumerate(area):  # CasADi: the same statistic of the same 32 copies
        assert float(f(value)) == pytest.approx(out["maximum_thrust"][k], rel=1e-12)


def test_ipopt_finds_the_robust_ballast_no_de_run_beats():
    spec = load_spec(ROBUST)
    problem = spec.build()
    ipopt = solve(problem, load_preset("ipopt"), 0)
    assert ipopt.status in ("optimal", "acceptable"), ipopt.message
    best_de = max(solve(problem, load_preset("de").with_budget(3000), s).objectives["drawbar_pull"]
                  for s in range(2))
    # DE samples the same smooth sample function; IPOPT's KKT point is at least as good to 1e-5
    assert ipopt.objectives["drawbar_pull"] >= best_de * (1 - 1e-5)
    checked = check(problem, ipopt.x)
    robust, deterministic = checked.designs
    (p_robust, low, _), (p_det, _, _) = (next(iter(d.violations.values())) for d in checked.designs)
    # 64 common random numbers only estimate the 5 % limit: on 4096 fresh points the robust design's
    # violation is near it (Wilson interval's lower end below 8 %), the deterministic optimum's about half
    assert low < 0.08 and p_robust < p_det and p_det > 0.3
    assert np.nanmean(robust.objective) < np.nanmean(deterministic.objective)  # robustness costs pull


def test_the_robust_problem_has_its_own_hash():
    robust = load_spec(ROBUST)
    plain = load_spec(REPO / "problems" / "tractor_ballast_drawbar.toml")
    assert robust.sha256 != plain.sha256
    assert robust.robust.sample.shape == (64, 3)


def _robust_spec(tmp_path: Path, robust: str, uncertain: bool = True) -> Path:
    text = ROBUST.read_text(encoding="utf-8")
    head, _, _ = text.partition("\n[robust]")
    if not uncertain:
        head = head.split("\n[uncertain.slope]")[0]
    path = tmp_path / "r.toml"
    path.write_text(f"{head}\n[robust]\n{robust}\n", encoding="utf-8")
    return path


@pytest.mark.parametrize(("robust", "key", "says"), [
    ("samples = 48", "robust.samples", "power of two"),
    ('[robust.objectives.pull]\nstatistic = "mean"', "robust.objectives.pull", "not an objective"),
    ('[robust.objectives.drawbar_pull]\nstatistic = "mean_minus_k_sd"', "robust.objectives.drawbar_pull.k",
     "needs 'k'"),
    ('[robust.objectives.drawbar_pull]\nstatistic = "mean"\nq = 0.1', "robust.objectives.drawbar_pull.q",
     "does not take 'q'"),
    ("[robust.chance.sinkage]\nprobability = 0.05", "robust.chance.sinkage", "not a constraint"),
    ("[robust.chance.front_load_ratio]\nprobability = 0.7", "robust.chance.front_load_ratio.probability", ""),
])
def test_a_bad_robust_table_is_one_line(cli, tmp_path: Path, robust: str, key: str, says: str):
    line = refused_line(cli("validate", str(_robust_spec(tmp_path, robust))))
    assert key in line and says in line, line


def test_a_robust_problem_needs_uncertain_parameters(cli, tmp_path: Path):
    line = refused_line(cli("validate", str(_robust_spec(tmp_path, "samples = 16", uncertain=False))))
    assert "robust" in line and "[uncertain.NAME]" in line
