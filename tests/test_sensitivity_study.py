"""The sensitivity study on a family: [sensitivity] in the spec, Saltelli's design stored like any
sampling study, the indices, the command and its refusals.

Reference: the Mohr–Coulomb maximum thrust ``H = A c + W tan φ`` (``soil_thrust``, book Eq. 1.8) with
A, c, W and φ independent and uniform has closed-form Sobol' indices: with ``Y = A c + W T`` and
``T = tan φ``, ``Var E[Y|A] = E[c]² Var A``, the A–c interaction ``Var A Var c``, likewise for c, W and
φ (``E[T] = ln(cos φ0 / cos φ1) / Δφ``, ``E[T²] = (tan φ1 − tan φ0) / Δφ − 1``), and the two products
add independently.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, refused_line
from workbench import sampling
from workbench.sensitivity import MorrisEffects, SobolIndices
from workbench.spec import load_spec

BOUNDS = {"contact_area": (0.3, 1.0), "cohesion": (0.0, 30e3), "load": (10e3, 40e3),
          "friction_angle": (math.radians(15.0), math.radians(40.0))}


def _thrust_spec(tmp_path: Path, table: str) -> Path:
    variables = "\n".join(f"[variables.{name}]\nlower = {lo!r}\nupper = {hi!r}\n"
                          for name, (lo, hi) in BOUNDS.items())
    path = tmp_path / "thrust.toml"
    path.write_text(f'family = "soil_thrust"\n\n{variables}\n[objectives.maximum_thrust]\nsense = "max"\n\n'
                    f"[sensitivity]\n{table}\n", encoding="utf-8")
    return path


def _analytic_indices() -> tuple[dict[str, float], dict[str, float]]:
    def uniform(lo: float, hi: float) -> tuple[float, float]:
        return (lo + hi) / 2, (hi - lo) ** 2 / 12

    (ea, va), (ec, vc), (ew, vw) = (uniform(*BOUNDS[k]) for k in ("contact_area", "cohesion", "load"))
    p0, p1 = BOUNDS["friction_angle"]
    et = math.log(math.cos(p0) / math.cos(p1)) / (p1 - p0)
    vt = (math.tan(p1) - math.tan(p0)) / (p1 - p0) - 1.0 - et ** 2
    first = {"contact_area": ec ** 2 * va, "cohesion": ea ** 2 * vc, "load": et ** 2 * vw,
             "friction_angle": ew ** 2 * vt}
    pair = {"contact_area": va * vc, "cohesion": va * vc, "load": vw * vt, "friction_angle": vw * vt}
    total_variance = sum(first.values()) + va * vc + vw * vt
    return ({k: v / total_variance for k, v in first.items()},
            {k: (first[k] + pair[k]) / total_variance for k in first})


def test_sobol_indices_of_the_maximum_thrust_hold_the_closed_form(tmp_path: Path):
    spec = load_spec(_thrust_spec(tmp_path, 'method = "sobol"\npoints = 4096'))
    out = sampling.sensitivity(spec, tmp_path / "s.sqlite")
    assert out.n_stored == 4096 * (4 + 2)
    found = sampling.indices(spec, out)["maximum_thrust"]
    assert isinstance(found, SobolIndices)
    first, total = _analytic_indices()
    for k, name in enumerate(found.names):
        # the 95 % bootstrap interval holds the exact index; its half-width (about 0.01 at 4096 base
        # points) is the statistical error, the closed form has none
        assert found.first_ci[k, 0] <= first[name] <= found.first_ci[k, 1], (name, found.first[k])
        assert found.total_ci[k, 0] <= total[name] <= found.total_ci[k, 1], (name, found.total[k])
    assert [found.names[i] for i in found.ranked()][0] == max(total, key=total.get)


def test_morris_ranks_the_thrust_inputs_as_the_total_indices_do(tmp_path: Path):
    spec = load_spec(_thrust_spec(tmp_path, 'method = "morris"\ntrajectories = 200'))
    found = sampling.indices(spec, sampling.sensitivity(spec, tmp_path / "m.sqlite"))["maximum_thrust"]
    assert isinstance(found, MorrisEffects)
    _, total = _analytic_indices()
    # H is monotone in every input, so every elementary effect is positive and mu = mu*
    np.testing.assert_allclose(found.mu, found.mu_star, rtol=1e-12)
    # the area enters only through A c: its effect over its range at cohesion c is (A1 - A0) c, and the
    # mean of c over the 4 grid levels is the middle of its range
    lo, hi = BOUNDS["contact_area"]
    expected = (hi - lo) * sum(BOUNDS["cohesion"]) / 2
    k = found.names.index("contact_area")
    assert found.mu_star_ci[k, 0] <= expected <= found.mu_star_ci[k, 1]
    ranked = [found.names[i] for i in found.ranked()]
    assert ranked[-1] == min(total, key=total.get)


def test_points_outside_the_domain_leave_an_output_unanalysed_with_the_reason(tmp_path: Path):
    text = (REPO / "problems" / "tractive_efficiency_rigid_wheel.toml").read_text(encoding="utf-8")
    path = tmp_path / "heavy.toml"
    path.write_text(text.replace('upper = "5 kN"', 'upper = "200 kN"'), encoding="utf-8")  # beyond its axle
    spec = load_spec(path)
    out = sampling.sensitivity(spec, tmp_path / "w.sqlite")
    assert (out.points["reason"] != None).any()  # noqa: E711 (an object array of text and None)
    found = sampling.indices(spec, out)
    for value in found.values():
        assert isinstance(value, sampling.NotAnalysed)
        assert "outside the model's domain" in value.reason and "sinks to its axle" in value.reason


def test_the_sensitivity_command_writes_the_report_and_re_renders_it(cli, tmp_path: Path):
    path = _thrust_spec(tmp_path, 'method = "sobol"\npoints = 256')
    proc = cli("sensitivity", str(path), "--workers", "1", "--out", str(tmp_path / "sa"))
    assert proc.returncode == 0, proc.stderr
    page = (tmp_path / "sa" / "index.html").read_text(encoding="utf-8")
    assert "What the inputs do" in page and "maximum_thrust</code> depends most on" in page
    again = cli("report", str(tmp_path / "sa"))
    assert again.returncode == 0 and "not re-run" in again.stdout


@pytest.mark.parametrize(("table", "key", "says"), [
    ('method = "sobol"\npoints = 1000', "sensitivity.points", "power of two"),
    ('method = "sobol"\ntrajectories = 10', "sensitivity.points", "needs 'points'"),
    ('method = "morris"\ntrajectories = 10\npoints = 8', "sensitivity.points", "not 'points'"),
    ('method = "morris"\ntrajectories = 10\nlevels = 5', "sensitivity.levels", "even"),
    ('method = "sobol"\npoints = 64\noutputs = ["thrust"]', "sensitivity.outputs[0]", "maximum_thrust"),
    ('method = "fast"\npoints = 64', "sensitivity.method", "sobol"),
    ('method = "sobol"\npoints = 64\nconfidence = 1.5', "sensitivity.confidence", ""),
])
def test_a_bad_sensitivity_table_is_one_line_and_writes_nothing(cli, tmp_path: Path, table: str, key: str,
                                                                says: str):
    path = _thrust_spec(tmp_path, table)
    line = refused_line(cli("sensitivity", str(path), "--out", str(tmp_path / "out")))
    assert key in line and says in line, line
    assert not (tmp_path / "out").exists()
