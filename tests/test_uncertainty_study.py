"""The uncertainty study on a family: [uncertain.NAME] and [uncertainty] in the spec, the sample stored
like any sampling study, the estimates, probabilities and polynomial chaos, the command and its
refusals.

Reference: the Mohr–Coulomb maximum thrust ``H = A c + W tan φ`` (``soil_thrust``, book Eq. 1.8) at a
fixed contact area A and load W, with the cohesion c lognormal and the friction angle φ normal and
independent: ``E[H] = A E[c] + W E[tan φ]``, ``Var H = A² Var c + W² Var tan φ`` and
``P(H < L) = ∫ F_c((L − W tan φ) / A) f_φ(φ) dφ``, the φ integrals by adaptive quadrature (scipy), an
independent computation of what the sample estimates.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate, stats

from tests.conftest import refused_line
from workbench import sampling
from workbench.spec import load_spec

AREA, LOAD = 0.5, 30e3
MEDIAN_C, LOG_SD_C = 10e3, 0.3
MEAN_PHI, SD_PHI = math.radians(30.0), math.radians(3.0)
LIMIT = 22e3  # N: the thrust the tractor needs


def _spec(tmp_path: Path, uncertainty: str = "", uncertain: str | None = None, name: str = "thrust") -> Path:
    uncertain = uncertain if uncertain is not None else (
        f'[uncertain.cohesion]\ndistribution = "lognormal"\nmedian = {MEDIAN_C!r}\nlog_sd = {LOG_SD_C!r}\n\n'
        f'[uncertain.friction_angle]\ndistribution = "normal"\nmean = {MEAN_PHI!r}\nsd = {SD_PHI!r}\n')
    text = (f'family = "soil_thrust"\n\n[parameters]\ncontact_area = {AREA!r}\nload = {LOAD!r}\n\n'
            '[variables.slope]\nlower = 0.0\nupper = 0.1\nbaseline = 0.0\n\n'
            '[objectives.maximum_thrust]\nsense = "max"\n\n'
            f"[constraints.maximum_thrust]\nmin = {LIMIT!r}\n\n{uncertain}\n"
            + (f"[uncertainty]\n{uncertainty}\n" if uncertainty else ""))
    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _exact() -> tuple[float, float, float]:
    c = stats.lognorm(s=LOG_SD_C, scale=MEDIAN_C)
    phi = stats.norm(MEAN_PHI, SD_PHI)
    lo, hi = MEAN_PHI - 10 * SD_PHI, MEAN_PHI + 10 * SD_PHI
    e_tan = integrate.quad(lambda p: math.tan(p) * phi.pdf(p), lo, hi, epsabs=0, epsrel=1e-12)[0]
    e_tan2 = integrate.quad(lambda p: math.tan(p) ** 2 * phi.pdf(p), lo, hi, epsabs=0, epsrel=1e-12)[0]
    mean = AREA * c.mean() + LOAD * e_tan
    sd = math.sqrt(AREA ** 2 * c.var() + LOAD ** 2 * (e_tan2 - e_tan ** 2))
    p_fail = integrate.quad(lambda p: c.cdf((LIMIT - LOAD * math.tan(p)) / AREA) * phi.pdf(p), lo, hi,
                            epsabs=0, epsrel=1e-10)[0]
    return mean, sd, p_fail


@pytest.mark.parametrize("method", ["sobol", "mc"])
def test_the_thrust_estimates_hold_the_quadrature_values(tmp_path: Path, method: str):
    points = 8192 if method == "sobol" else 20000
    spec = load_spec(_spec(tmp_path, f'method = "{method}"\npoints = {points}\nchaos_order = 4'))
    found = sampling.propagate(spec, sampling.uncertainty(spec, tmp_path / f"{method}.sqlite"))
    mean, sd, p_fail = _exact()
    thrust = found.outputs["maximum_thrust"]
    assert found.mean_method == {"maximum_thrust": "replicated" if method == "sobol" else "t"}
    # each 95 % interval holds the exact value (the quadratures are good to 1e-10)
    assert thrust.mean.lower <= mean <= thrust.mean.upper, (thrust.mean, mean)
    assert thrust.sd.lower <= sd <= thrust.sd.upper, (thrust.sd, sd)
    (violation,) = found.violations
    assert violation.relation == ">=" and violation.probability.lower <= p_fail <= violation.probability.upper
    # a degree-4 expansion of a smooth function of two inputs: truncation far below the sample's error
    assert thrust.chaos.mean == pytest.approx(mean, rel=1e-4)
    assert thrust.chaos.sd == pytest.approx(sd, rel=1e-3)
    assert found.n_outside == 0


def test_points_outside_the_declared_domain_are_counted_apart(tmp_path: Path):
    # cohesion ~ N(1 kPa, 2 kPa): a negative cohesion, P = Φ(−0.5), is outside its declared domain
    uncertain = '[uncertain.cohesion]\ndistribution = "normal"\nmean = "1 kPa"\nsd = "2 kPa"\n'
    spec = load_spec(_spec(tmp_path, 'method = "mc"\npoints = 4000', uncertain=uncertain))
    found = sampling.propagate(spec, sampling.uncertainty(spec, tmp_path / "d.sqlite"))
    exact = stats.norm.cdf(-0.5)
    assert found.outside.lower <= exact <= found.outside.upper
    assert "cohesion" in found.outside_reason
    assert found.outputs["maximum_thrust"].n == 4000 - found.n_outside


def test_the_uncertainty_command_writes_the_report_and_re_renders_it(cli, tmp_path: Path):
    path = _spec(tmp_path, 'method = "sobol"\npoints = 1024\nchaos_order = 3')
    proc = cli("uncertainty", str(path), "--workers", "1", "--out", str(tmp_path / "uq"))
    assert proc.returncode == 0, proc.stderr
    page = (tmp_path / "uq" / "index.html").read_text(encoding="utf-8")
    assert "What the scatter does" in page and "is violated with probability" in page
    assert "Polynomial chaos against the sample" in page and "✓ yes" in page
    again = cli("report", str(tmp_path / "uq"))
    assert again.returncode == 0 and "not re-run" in again.stdout


@pytest.mark.parametrize(("uncertain", "uncertainty", "key", "says"), [
    ('[uncertain.grip]\ndistribution = "normal"\nmean = 1\nsd = 1\n', "", "uncertain.grip",
     "unknown parameter"),
    ('[uncertain.slope]\ndistribution = "normal"\nmean = 0.05\nsd = 0.01\n', "", "uncertain.slope",
     "decision variable"),
    ('[uncertain.cohesion]\ndistribution = "normal"\nmean = 1000\nsd = -1\n', "", "uncertain.cohesion",
     "sd must be > 0"),
    ('[uncertain.cohesion]\ndistribution = "lognormal"\nmean = 1000\nsd = 100\n', "", "uncertain.cohesion",
     "lognormal takes"),
    ('[uncertain.cohesion]\ndistribution = "normal"\nmean = "1 kN"\nsd = 1\n', "", "uncertain.cohesion.mean",
     "Pa"),
    (None, "correlation = [[1, 0.9], [0.5, 1]]", "uncertainty.correlation", "cohesion, friction_angle"),
    (None, "correlation = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "uncertainty.correlation", ""),
    (None, 'method = "sobol"\npoints = 1000', "uncertainty.points", "power of two"),
    (None, "quantiles = [0.5, 1.2]", "uncertainty.quantiles[1]", "(0, 1)"),
    (None, "at = { slope = 0.5 }", "uncertainty.at.slope", "outside the variable's bounds"),
    (None, "at = { speed = 1 }", "uncertainty.at.speed", "not a decision variable"),
    ("", "points = 64", "uncertainty", "no [uncertain.NAME] table"),
])
def test_a_bad_uncertainty_table_is_one_line_and_writes_nothing(cli, tmp_path: Path, uncertain, uncertainty,
                                                                key: str, says: str):
    path = _spec(tmp_path, uncertainty, uncertain)
    line = refused_line(cli("uncertainty", str(path), "--out", str(tmp_path / "out")))
    assert key in line and says in line, line
    assert not (tmp_path / "out").exists()


def test_a_spec_without_uncertain_parameters_is_refused(cli, tmp_path: Path):
    line = refused_line(cli("uncertainty", "ch6_problem1", "--out", str(tmp_path / "o")))
    assert "no [uncertain.NAME] table" in line
    assert not (tmp_path / "o").exists()


def test_the_sample_is_the_joint_distributions_replicates(tmp_path: Path):
    spec = load_spec(_spec(tmp_path, 'method = "sobol"\npoints = 2048\nseed = 3'))
    points = sampling.uncertainty_points(spec)
    joint = spec.uncertainty.joint
    expected = np.vstack([joint.sample(256, "sobol", 3 + r) for r in range(8)])
    np.testing.assert_array_equal(points.points, expected)
    assert [v.name for v in points.on.variables] == ["cohesion", "friction_angle"]
    assert points.on.parameters["slope"] == 0.0  # the design: the variable's baseline
