"""CoG identification through the CLI: bad readings name their row, an unidentifiable design is
refused with its condition number, WLS agrees with IPOPT on the same χ², and the report opens."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from tests.conftest import REPO
from workbench.models import cog
from workbench.models.stability import RigidVehicle, VehicleGeometry
from workbench.solvers import solve
from workbench.spec import load_preset, load_spec

SPEC = REPO / "problems" / "cog_identification.toml"
CSV = REPO / "problems" / "cog_readings.csv"
TRUTH = {"mass": 4200.0, "x_G": 0.98, "y_G": 0.03, "z_G": 0.92}


def _copy(tmp_path, csv_text: str | None = None):
    shutil.copy(SPEC, tmp_path / "cog.toml")
    (tmp_path / "cog_readings.csv").write_text(csv_text if csv_text is not None else CSV.read_text())
    return tmp_path / "cog.toml"


def _one_line(proc) -> str:
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr + proc.stdout
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    return lines[0]


LINES = CSV.read_text().splitlines()
BAD = [
    ("negative load", 3, lambda f: f[:3] + ["-12"] + f[4:], "row 3: load -12 N is negative"),
    ("reading at 90 degrees", 6, lambda f: f[:2] + ["90"] + f[3:], "row 6"),
    ("duplicate row", 0, None, "duplicate"),
    ("missing column", 0, None, "sd_N"),
]


@pytest.mark.parametrize("label,row,edit,expected", BAD, ids=[b[0] for b in BAD])
def test_bad_readings_are_one_line_naming_the_row(tmp_path, cli, label, row, edit, expected):
    lines = list(LINES)
    if label == "duplicate row":
        lines.insert(5, lines[4])
    elif label == "missing column":
        lines = [",".join(line.split(",")[:4]) for line in lines]
    else:
        lines[row - 1] = ",".join(edit(lines[row - 1].split(",")))
    spec = _copy(tmp_path, "\n".join(lines) + "\n")
    line = _one_line(cli("validate", str(spec)))
    assert line.startswith(f"error: {spec}: parameters.readings: ") and "cog_readings.csv" in line, line
    assert expected in line, line


def test_unidentifiable_design_is_refused_with_its_condition_number(tmp_path, cli):
    level_only = [LINES[0]] + [line for line in LINES[1:] if ",level," in line]
    spec = _copy(tmp_path, "\n".join(level_only) + "\n")
    line = _one_line(cli("compare", str(spec), "--solvers", "wls", "--out", str(tmp_path / "out")))
    assert "solvers/wls.toml: options: " in line and "z_G" in line and "condition number" in line, line


def test_wls_agrees_with_ipopt_and_covers_the_truth():
    problem = load_spec(SPEC).build()
    wls = solve(problem, load_preset("wls"), 0)
    ip = solve(problem, load_preset("ipopt").with_budget(3000), 0)
    assert wls.status == "optimal" and ip.status == "optimal", (wls.message, ip.message)
    for name in TRUTH:
        assert ip.x[name] == pytest.approx(wls.x[name], rel=1e-6, abs=1e-7)
    se = wls.certificate["std_errors"]
    cov = np.array(wls.certificate["covariance"])
    d = np.array([wls.x[k] - TRUTH[k] for k in cog.UNKNOWNS])
    assert d @ np.linalg.solve(cov, d) < 18.47  # χ²₄ 99.9 % quantile: the synthetic truth is covered
    assert all(se[k] > 0 for k in cog.UNKNOWNS)
    # the estimate reproduces the model's readings: residuals are measured − fitted
    r = cog.read_readings(CSV)
    g = VehicleGeometry(2.4, 1.6, 1.6)
    fitted = RigidVehicle(g, wls.x["mass"], wls.x["x_G"], wls.x["y_G"], wls.x["z_G"]).loads
    predicted = np.array([fitted(a, np.radians(t)).of(k) for k, a, t in zip(r.kind, r.axis, r.angle_deg)])
    np.testing.assert_allclose(r.value - predicted, wls.certificate["residuals_N"], rtol=1e-6, atol=1e-6)


def test_cog_report_opens_in_a_browser(tmp_path, cli, check_page):
    out = tmp_path / "report"
    proc = cli("run", str(SPEC), "--solver", "wls", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    result = json.loads((out / "result.json").read_text())
    assert result["certificate"]["identifiability"].endswith("<= 100)")
    page = check_page(out / "index.html")
    assert "Side view of the vehicle" in page["text"] and "Plan view, close-up" in page["text"]
    assert page["nSvgs"] >= 5
    # the estimator's page: estimate table, fit and correlation tables, residuals with their ±3σ lines
    for text in ("Standard error", "95 % interval, lower", "Correlation of the estimated unknowns",
                 "condition number κ", "Residual of each reading at the estimate, in N", "±3σ"):
        assert text in page["text"], text


def test_cog_figures_are_the_estimate_and_its_ellipses():
    from scipy import stats

    problem = load_spec(SPEC).build()
    est = problem.family.estimate(problem)
    plots = problem.family.figures(problem, est.named())
    assert len(plots) == 4  # the residuals are on the estimator's page (design_section)
    chi2 = stats.chi2.ppf(est.level, 2)
    for k, names in ((0, ("x_G", "z_G")), (2, ("x_G", "y_G"))):
        view, close_up = plots[k], plots[k + 1]
        assert view.equal_aspect and close_up.equal_aspect  # an ellipse keeps its shape
        i, j = (cog.UNKNOWNS.index(n) for n in names)
        marked = view.curves["estimate"]
        assert marked.style == "highlight"
        assert (marked.x[0], marked.y[0]) == (est.values[i], est.values[j])
        # every point of the close-up (mm) lies on d' C⁻¹ d = χ²₂(level), C the covariance block in mm²
        ellipse = close_up.curves[f"{100 * est.level:g} % confidence ellipse"]
        cov = est.cov[np.ix_([i, j], [i, j])] * 1e6
        d = np.column_stack([ellipse.x, ellipse.y])
        np.testing.assert_allclose(np.einsum("ni,ij,nj->n", d, np.linalg.inv(cov), d), chi2, rtol=1e-9)
        # semi-axes from the 2×2 eigenvalues in closed form: the largest and smallest radius
        mean, half = np.trace(cov) / 2, np.hypot((cov[0, 0] - cov[1, 1]) / 2, cov[0, 1])
        radius = np.hypot(d[:, 0], d[:, 1])
        assert radius.max() == pytest.approx(np.sqrt(chi2 * (mean + half)), rel=1e-9)  # t = 0 is sampled
        # the minor axis (t = π/2) is not sampled: the nearest of 200 points is up to 0.008 rad off,
        # a radius (a²/b² − 1) Δt² / 2 too long, 2.4e-4 for the side view's a/b = 2.9
        assert radius.min() == pytest.approx(np.sqrt(chi2 * (mean - half)), rel=1e-3)


# ------------------------------------------------------------------------------ the estimator's page

GEOMETRY = VehicleGeometry(2.4, 1.6, 1.6)  # the spec's wheelbase and tracks, zero wheel radii


def _forward(theta, r: cog.Readings) -> np.ndarray:
    """The readings a vehicle θ = (m, x_G, y_G, z_G) gives: one forward-model call (stability.loads) per
    reading, independent of the estimator's design matrix."""
    loads = RigidVehicle(GEOMETRY, *theta).loads
    return np.array([loads(a, t).of(k) for k, a, t in zip(r.kind, r.axis, r.angle)])


def _section(spec=SPEC):
    problem = load_spec(spec).build()
    return problem.family.design_section(problem, [])


def _rows(section) -> dict[str, dict[str, float]]:
    return {row.design.split(" ")[0]: row.values for row in section.rows}


def test_estimate_table_matches_a_finite_difference_jacobian_covariance():
    """Standard errors (JᵀWJ)⁻¹ with J by central differences of the forward model, the normal 95 %
    interval (z = 1.959963984540054), the relative standard error, and the fit statistics."""
    from scipy import stats

    section = _section()
    assert section.title == "Estimate" and [c.key for c in section.columns] == \
        ["estimate", "std_error", "lower", "upper", "relative"]
    rows = _rows(section)
    assert list(rows) == list(cog.UNKNOWNS)
    r = cog.read_readings(CSV)
    theta = np.array([rows[k]["estimate"] for k in cog.UNKNOWNS])
    # the readings are quadratic in θ (products m·x_G, m·z_G·tan θ, …): central differences are exact up
    # to round-off, ~eps·|v|/h ≈ 1e-11 relative with h = 1e-3 of each unknown's scale
    h = 1e-3 * np.array([theta[0], 1.0, 1.0, 1.0])
    jac = np.column_stack([(_forward(theta + e, r) - _forward(theta - e, r)) / (2 * e[j])
                           for j, e in enumerate(np.diag(h))]) / r.sd[:, None]
    cov = np.linalg.inv(jac.T @ jac)
    se = np.sqrt(np.diag(cov))
    got = np.array([rows[k]["std_error"] for k in cog.UNKNOWNS])
    # round-off 1e-11 in J, amplified by at most κ² ≈ 10 in the inverse: 1e-10 (measured 1.3e-13)
    np.testing.assert_allclose(got, se, rtol=1e-10)
    z = 1.959963984540054  # Φ⁻¹(0.975)
    for k, s, t in zip(cog.UNKNOWNS, se, theta):
        assert rows[k]["lower"] == pytest.approx(t - z * s, rel=1e-10)
        assert rows[k]["upper"] == pytest.approx(t + z * s, rel=1e-10)
        assert rows[k]["relative"] == pytest.approx(100 * s / abs(t), rel=1e-8)
    normalised = (r.value - _forward(theta, r)) / r.sd
    fit = dict(zip(section.figures[0].row_labels, (v[0] for v in section.figures[0].values)))
    chi2 = float(normalised @ normalised)
    assert fit["χ² = Σ ((measured − fitted)/σ)²"] == pytest.approx(chi2, rel=1e-9)
    assert fit["degrees of freedom (readings − 4)"] == 16
    assert fit["reduced χ² = χ²/dof"] == pytest.approx(chi2 / 16, rel=1e-9)
    assert fit["p-value, P(χ²_dof ≥ χ²)"] == pytest.approx(stats.chi2.sf(chi2, 16), rel=1e-8)
    # κ: singular values of W^½ J diag(m, L, T, L) from the finite-difference J
    sv = np.linalg.svd(jac * np.array([theta[0], 2.4, 1.6, 2.4]), compute_uv=False)
    assert fit["condition number κ of the weighted Jacobian (threshold 100)"] == \
        pytest.approx(sv[0] / sv[-1], rel=1e-8)
    assert fit["readings beyond ±3σ"] == np.sum(np.abs(normalised) > 3) == 0
    assert "intervals are normal" in section.intro and "p = 0.44" in section.intro


def test_standard_errors_and_correlation_match_a_monte_carlo_over_renoised_readings():
    """2000 re-noisings (seed 12) of the fitted readings with the stated σ, each re-estimated: the spread
    of the estimates is the standard error, their sample correlation the correlation table."""
    section = _section()
    rows = _rows(section)
    se = np.array([rows[k]["std_error"] for k in cog.UNKNOWNS])
    table = section.figures[1]
    assert table.row_labels == table.column_labels == cog.UNKNOWNS
    corr = np.array(table.values)
    np.testing.assert_array_equal(np.diag(corr), 1.0)
    np.testing.assert_array_equal(corr, corr.T)  # the covariance is symmetrised: exactly, on any BLAS kernel
    assert np.linalg.eigvalsh(corr).min() > 0
    r = cog.read_readings(CSV)
    fitted = _forward([rows[k]["estimate"] for k in cog.UNKNOWNS], r)
    rng, n = np.random.default_rng(12), 2000
    draws = np.array([cog.estimate_cog(cog.Readings.from_arrays(r.kind, r.axis, r.angle_deg,
                                                                fitted + r.sd * rng.standard_normal(len(r)),
                                                                r.sd), GEOMETRY, linear_solver=None).values
                      for _ in range(n)])
    # a sample standard deviation of n Gaussian draws has relative standard error 1/√(2(n−1)) = 1.6 %;
    # 4 of them (the first-order covariance is exact here to σ/m·κ ~ 1e-4)
    np.testing.assert_allclose(draws.std(axis=0, ddof=1), se, rtol=4 / np.sqrt(2 * (n - 1)))
    # a sample correlation has standard error (1 − ρ²)/√n ≤ 0.022; 4 of them (0 on the diagonal)
    assert np.all(np.abs(np.corrcoef(draws.T) - corr) <= 4 * (1 - corr ** 2) / np.sqrt(n) + 1e-12)


def test_residual_plots_are_markers_per_weighing_with_three_sigma_lines_and_the_outlier_marked(tmp_path):
    """A reading moved by 8σ (row 7, rear axle with the front lifted) is marked beyond ±3σ in both
    residual plots, at its CSV row; every other reading is where an independent WLS puts it."""
    lines = LINES.copy()
    kind, axis, angle, value, sd = lines[6].split(",")
    lines[6] = ",".join([kind, axis, angle, str(float(value) + 8 * float(sd)), sd])
    section = _section(_copy(tmp_path, "\n".join(lines) + "\n"))
    normal_plot, load_plot = section.figures[2:4]
    r = cog.read_readings(tmp_path / "cog_readings.csv")
    # independent WLS: the readings are linear in β = (m, m x_G, m y_G, m z_G), A from the forward model
    base = _forward([1.0, 0.0, 0.0, 0.0], r)
    a = np.column_stack([base] + [_forward([1.0, *np.eye(3)[j]], r) - base for j in range(3)])
    beta = np.linalg.lstsq(a / r.sd[:, None], r.value / r.sd, rcond=None)[0]
    residual = r.value - a @ beta
    suspects = np.flatnonzero(np.abs(residual / r.sd) > 3)
    assert 7 in r.row[suspects]
    groups = {"level": "level", "pitch_front_up": "front lifted", "pitch_rear_up": "rear lifted",
              "roll_left_up": "side lifted"}
    for plot, values, band in ((normal_plot, residual / r.sd, 3.0), (load_plot, residual, 3 * r.sd)):
        series = {k: c for k, c in plot.curves.items() if c.style == "markers"}
        assert set(series) == set(groups.values())  # one marker series per weighing, never joined
        for axis_name, label in groups.items():
            rows = r.row[r.axis == axis_name]
            np.testing.assert_array_equal(series[label].x, rows)
            # the fit is linear in β: lstsq and Levenberg–Marquardt agree to ~κ·1e-14 of the readings
            np.testing.assert_allclose(series[label].y, values[r.axis == axis_name], rtol=1e-7,
                                       atol=1e-7 * np.abs(values).max())
        marked = plot.curves["beyond ±3σ"]
        assert marked.style == "highlight"
        np.testing.assert_array_equal(marked.x, r.row[suspects])
        lines3 = plot.curves["±3σ"]
        assert lines3.style == "reference"
        finite = np.isfinite(lines3.y)
        np.testing.assert_allclose(np.unique(np.abs(lines3.y[finite])), np.unique(band))
        assert "row 7 (rear_axle, front lifted, +" in plot.caption
    fit = dict(zip(section.figures[0].row_labels, (v[0] for v in section.figures[0].values)))
    assert fit["readings beyond ±3σ"] == len(suspects)
    assert "too large for the stated σ" in section.intro  # χ² = 47.9 on 16 dof: p = 4.9e-5


def test_an_unidentifiable_design_gets_a_page_that_says_why(tmp_path):
    level_only = [LINES[0]] + [line for line in LINES[1:] if ",level," in line]
    spec = _copy(tmp_path, "\n".join(level_only) + "\n")
    problem = load_spec(spec).build()
    section = problem.family.design_section(problem, [])
    assert section.rows == () and section.intro.startswith("No estimate: ") and "z_G" in section.intro
    assert problem.family.figures(problem, TRUTH) == []


def test_each_solvers_best_fit_is_placed_in_standard_errors_and_delta_chi_square():
    """A run at the estimate plus one standard error of z_G: (x − θ̂)/se = (0, 0, 0, 1) and Δχ² the
    quadratic form se_z² (C⁻¹)_zz of the joint region; of two runs of one solver the lower χ² counts."""
    from workbench.result import Result

    problem = load_spec(SPEC).build()
    est = problem.family.estimate(problem)
    theta, se = est.named(), dict(zip(cog.UNKNOWNS, est.std_errors))
    r = cog.read_readings(CSV)

    def run(solver: str, x: dict[str, float]) -> Result:
        normalised = (r.value - _forward([x[k] for k in cog.UNKNOWNS], r)) / r.sd
        chi2 = float(normalised @ normalised)
        return Result(problem.name, "", solver, "", 0, "feasible", x=x, objectives={"chi_square": chi2},
                      outputs={"chi_square": chi2})

    off = {**theta, "z_G": theta["z_G"] + se["z_G"]}
    far = {**theta, "z_G": theta["z_G"] + 5 * se["z_G"]}
    section = problem.family.design_section(problem, [run("wls", theta), run("ga", far), run("ga", off)])
    table = section.figures[-1]
    assert table.row_labels == ("wls", "ga")
    values = dict(zip(table.row_labels, table.values))
    np.testing.assert_allclose(values["wls"], 0.0, atol=1e-9)
    np.testing.assert_allclose(values["ga"][:4], [0, 0, 0, 1], atol=1e-12)
    # χ² is quadratic in β = (m, m x_G, m y_G, m z_G) with zero gradient at θ̂, and a step in z_G alone is
    # linear in β: Δχ² = Δz² m² (AᵀWA)_zz = se_z² (C⁻¹)_zz exactly; round-off in χ² ≈ 16 minus χ²(θ̂)
    # leaves ~eps·16/1.3 (measured 4e-14)
    expected = se["z_G"] ** 2 * np.linalg.inv(est.cov)[3, 3]
    assert values["ga"][4] == pytest.approx(expected, rel=1e-9)
