"""CoG identification: closed forms (Eq. 3.3–3.6), second opinions, coverage, identifiability, bad data."""

import warnings

import numpy as np
import pytest
from scipy import optimize, stats

from workbench.models import cog
from workbench.models.stability import KINDS, PointMass, RigidVehicle, VehicleGeometry, loads
from workbench.models.vehicle import GRAVITY

GEOMETRY = VehicleGeometry(wheelbase=2.4, track_front=1.6, track_rear=1.8, radius_front=0.45,
                           radius_rear=0.75)
TRUTH = RigidVehicle(GEOMETRY, 4500.0, 0.95, 0.04, 1.05)
DESIGN = cog.WeighingDesign.standard(pitch_deg=25.0, roll_deg=15.0)
SD = 60.0
LEVEL = ("front_axle", "rear_axle", "left", "right")


def _exact(vehicle: RigidVehicle, design: cog.WeighingDesign) -> np.ndarray:
    """Noise-free readings from the forward model, one call per reading (independent of the estimator)."""
    c = vehicle.composite()
    return np.array([loads(vehicle.geometry, c.mass, c.x_G, c.y_G, c.z_G, a, np.radians(d)).of(k)
                     for k, a, d in zip(design.kind, design.axis, design.angle_deg)])


def _truth(vehicle: RigidVehicle) -> np.ndarray:
    c = vehicle.composite()
    return np.array([c.mass, c.x_G, c.y_G, c.z_G])


# Noise-free readings: the estimator (least_squares, xtol = ftol = 1e-14) must return the truth up to
# κ·(1e-14 + eps) with κ the condition number of the weighted Jacobian (2.5 for DESIGN, 5.6 for the
# sideways design, at most 100 for any design that passes the identifiability check): <= 1e-12;
# measured <= 5e-15. rtol=1e-10 below.


def test_noise_free_readings_return_the_truth_with_zero_residuals():
    readings = cog.Readings.from_arrays(DESIGN.kind, DESIGN.axis, DESIGN.angle_deg, _exact(TRUTH, DESIGN), SD)
    estimate = cog.estimate_cog(readings, GEOMETRY)
    np.testing.assert_allclose(estimate.values, _truth(TRUTH), rtol=1e-10)
    assert np.abs(estimate.residuals).max() < 1e-7
    assert estimate.identifiability.ok


def test_a_sideways_tilt_alone_gives_the_height():
    design = cog.WeighingDesign(LEVEL + ("left", "right"), ("level",) * 4 + ("roll_left_up",) * 2,
                                (0.0,) * 4 + (15.0,) * 2)
    readings = cog.Readings.from_arrays(design.kind, design.axis, design.angle_deg, _exact(TRUTH, design), SD)
    estimate = cog.estimate_cog(readings, GEOMETRY)
    np.testing.assert_allclose(estimate.values, _truth(TRUTH), rtol=1e-10)
    with pytest.raises(ValueError, match="level = 95"):
        cog.estimate_cog(readings, GEOMETRY, level=95)


def test_exactly_determined_design_reproduces_the_book_closed_forms():
    """Total, level front axle, level left side, front axle lifted: Eq. 3.3, 3.4 and 3.6 from the numbers."""
    g = VehicleGeometry(2.4, 1.7)
    vehicle = RigidVehicle(g, 4500.0, 0.95, 0.04, 1.05)
    design = cog.WeighingDesign(("total", "front_axle", "left", "front_axle"),
                                ("level", "level", "level", "pitch_front_up"), (0.0, 0.0, 0.0, 20.0))
    readings = cog.synthesise_readings(vehicle, design, 80.0, np.random.default_rng(3))
    weight, wf, wl, wf_tilted = readings.value
    alpha = np.radians(20.0)
    x = wf * 2.4 / weight                                          # Eq. 3.3
    y = wl * 1.7 / weight - 1.7 / 2                                # Eq. 3.4, from the right wheels
    z = (weight * x - wf_tilted * 2.4) / weight / np.tan(alpha)    # Eq. 3.6 (book's y_G = height)
    estimate = cog.estimate_cog(readings, g)
    np.testing.assert_allclose(estimate.values, [weight / GRAVITY, x, y, z], rtol=1e-10)
    assert estimate.dof == 0 and np.abs(estimate.normalised).max() < 1e-8


@pytest.fixture(scope="module")
def noisy():
    readings = cog.synthesise_readings(TRUTH, DESIGN.repeat(3), SD, np.random.default_rng(11))
    return readings, cog.estimate_cog(readings, GEOMETRY, linear_solver="clarabel")


def test_cvxpy_solvers_agree_with_the_normal_equations(noisy):
    readings, _ = noisy
    normal = cog.linear_wls(readings, GEOMETRY, "normal")
    clarabel = cog.linear_wls(readings, GEOMETRY, "clarabel")
    osqp = cog.linear_wls(readings, GEOMETRY, "osqp")
    np.testing.assert_allclose(clarabel.beta, normal.beta, rtol=1e-7)
    np.testing.assert_allclose(osqp.beta, normal.beta, rtol=1e-6)


def test_estimate_and_covariance_match_scipy_curve_fit(noisy):
    """Second opinion: curve_fit (absolute sigma) on the forward model with a finite-difference Jacobian."""
    readings, estimate = noisy
    weights = np.array([KINDS[k] for k in readings.kind])

    def model(_, m, x, y, z):
        w = loads(GEOMETRY, m, x, y, z, readings.axis, readings.angle)
        return np.sum(weights * np.stack([w.front_left, w.front_right, w.rear_left, w.rear_right], -1), -1)

    popt, pcov = optimize.curve_fit(model, None, readings.value, p0=[4000, 1.2, 0.0, 0.8], sigma=readings.sd,
                                    absolute_sigma=True)
    np.testing.assert_allclose(estimate.values, popt, rtol=1e-6)
    np.testing.assert_allclose(estimate.std_errors, np.sqrt(np.diag(pcov)), rtol=1e-4)


def test_nonlinear_fit_equals_the_linear_fit_and_the_delta_method(noisy):
    _, estimate = noisy
    np.testing.assert_allclose(estimate.linear.theta, estimate.values, rtol=1e-9)
    np.testing.assert_allclose(estimate.linear.theta_cov, estimate.cov, rtol=1e-6,
                               atol=1e-9 * np.abs(estimate.cov).max())


def test_residuals_use_the_forward_model(noisy):
    readings, estimate = noisy
    m, x, y, z = estimate.values
    fitted = np.array([loads(GEOMETRY, m, x, y, z, a, t).of(k)
                       for k, a, t in zip(readings.kind, readings.axis, readings.angle)])
    np.testing.assert_allclose(estimate.fitted, fitted, rtol=1e-12)
    np.testing.assert_allclose(estimate.residuals, readings.value - fitted, atol=1e-8)
    np.testing.assert_allclose(estimate.normalised, (readings.value - fitted) / SD, atol=1e-10)
    assert estimate.chi2 == pytest.approx(np.sum(((readings.value - fitted) / SD) ** 2), rel=1e-10)
    assert estimate.dof == len(readings) - 4
    assert estimate.p_value == pytest.approx(stats.chi2.sf(estimate.chi2, estimate.dof), rel=1e-12)


def test_standard_errors_shrink_as_one_over_root_n():
    rng = np.random.default_rng(5)
    small = cog.estimate_cog(cog.synthesise_readings(TRUTH, DESIGN, SD, rng), GEOMETRY, linear_solver=None)
    large = cog.estimate_cog(cog.synthesise_readings(TRUTH, DESIGN.repeat(1000), SD, rng), GEOMETRY,
                             linear_solver=None)
    assert len(small.residuals) == 10 and len(large.residuals) == 10_000
    np.testing.assert_allclose(large.std_errors * np.sqrt(1000), small.std_errors, rtol=0.02)


def test_ellipse_boundary_lies_on_the_chi2_contour(noisy):
    _, estimate = noisy
    for names in (("x_G", "z_G"), ("x_G", "y_G")):
        e = estimate.ellipse(names)
        d = e.boundary(50) - e.centre
        mahalanobis = np.einsum("ni,ij,nj->n", d, np.linalg.inv(e.cov), d)
        # boundary from an eigendecomposition of the 2 x 2 covariance, checked through its inverse:
        # cond(cov) <= 5.3, so a few κ·eps; measured 5.5e-14
        np.testing.assert_allclose(mahalanobis, stats.chi2.ppf(0.95, 2), rtol=1e-10)
        assert np.pi * e.semi_axes.prod() == pytest.approx(np.pi * stats.chi2.ppf(0.95, 2)
                                                           * np.sqrt(np.linalg.det(e.cov)), rel=1e-10)
        assert e.contains(e.centre + 0.99 * d).all() and not e.contains(e.centre + 1.01 * d).any()


def _coverage(repeats: int, seed: int) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    truth = _truth(TRUTH)
    hits = {"joint": 0, "side": 0, "plan": 0}
    for _ in range(repeats):
        readings = cog.synthesise_readings(TRUTH, DESIGN, SD, rng)
        e = cog.estimate_cog(readings, GEOMETRY, linear_solver=None)
        hits["joint"] += bool(e.covers(truth))
        hits["side"] += bool(e.ellipse(("x_G", "z_G")).contains(truth[[1, 3]]))
        hits["plan"] += bool(e.ellipse(("x_G", "y_G")).contains(truth[[1, 2]]))
    return {k: v / repeats for k, v in hits.items()}


def test_coverage_of_the_95_percent_regions_over_200_repeats():
    """Nominal 0.95 within three binomial standard errors, sqrt(0.95 · 0.05 / 200) = 0.0154."""
    tolerance = 3 * np.sqrt(0.95 * 0.05 / 200)
    for region, rate in _coverage(200, 2024).items():
        assert abs(rate - 0.95) < tolerance, (region, rate)


@pytest.mark.slow
def test_coverage_of_the_95_percent_regions_over_1000_repeats():
    for region, rate in _coverage(1000, 7).items():
        assert abs(rate - 0.95) <= 0.03, (region, rate)


def test_ballast_is_weighed_with_the_vehicle():
    ballasted = RigidVehicle(GEOMETRY, 4500.0, 0.95, 0.04, 1.05, (PointMass(700.0, 3.1, 0.0, 0.7),))
    readings = cog.Readings.from_arrays(DESIGN.kind, DESIGN.axis, DESIGN.angle_deg, _exact(ballasted, DESIGN),
                                        SD)
    np.testing.assert_allclose(cog.estimate_cog(readings, GEOMETRY).values, _truth(ballasted), rtol=1e-10)


# --------------------------------------------------------------------------------------- identifiability

def _design(kinds, axes, angles):
    return cog.WeighingDesign(tuple(kinds), tuple(axes), tuple(angles))



def test_no_tilted_reading_is_refused_naming_z():
    design = _design(LEVEL, ("level",) * 4, (0.0,) * 4)
    readings = cog.synthesise_readings(TRUTH, design.repeat(2), SD, np.random.default_rng(0))
    with pytest.raises(cog.UnidentifiableDesign, match=r"z_G not identifiable.*condition number.*"
                                                       r"no reading is tilted"):
        cog.estimate_cog(readings, GEOMETRY)


def test_no_lateral_reading_is_refused_naming_y():
    design = _design(("front_axle", "rear_axle", "front_axle", "rear_axle"),
                     ("level",) * 2 + ("pitch_front_up",) * 2,
                     (0.0, 0.0, 20.0, 20.0))
    readings = cog.synthesise_readings(TRUTH, design, SD, np.random.default_rng(0))
    with pytest.raises(cog.UnidentifiableDesign, match=r"y_G not identifiable.*no left/right"):
        cog.estimate_cog(readings, GEOMETRY)


def test_too_few_readings_are_refused():
    design = _design(("total", "front_axle", "front_axle"), ("level", "level", "pitch_front_up"), (0, 0, 20))
    readings = cog.synthesise_readings(TRUTH, design, SD, np.random.default_rng(0))
    with pytest.raises(cog.UnidentifiableDesign,
                       match=r"condition number of the weighted Jacobian inf .*3 readings for 4 unknowns"):
        cog.estimate_cog(readings, GEOMETRY)


def test_front_axle_readings_alone_cannot_separate_mass_position_and_height():
    design = _design(("front_axle", "front_axle", "front_left", "front_right"), ("level",) * 4, (0.0,) * 4)
    readings = cog.synthesise_readings(TRUTH, design, SD, np.random.default_rng(0))
    with pytest.raises(cog.UnidentifiableDesign) as error:
        cog.estimate_cog(readings, GEOMETRY)
    named = str(error.value).split(" not identifiable")[0].split(": ")[1].split(", ")
    assert set(named) == {"mass", "x_G", "z_G"}


def _tilt_design(tilt_deg: float) -> cog.WeighingDesign:
    return _design(LEVEL + ("front_axle", "rear_axle"), ("level",) * 4 + ("pitch_front_up",) * 2,
                   (0.0,) * 4 + (tilt_deg,) * 2)


def test_a_small_tilt_angle_is_flagged_with_the_condition_number():
    readings = cog.synthesise_readings(TRUTH, _tilt_design(0.5), SD, np.random.default_rng(1))
    with pytest.warns(cog.PoorlyIdentified, match=r"z_G poorly identified.*condition number .* > 100.*"
                                                  r"tilt angle, 0\.5°, is too small"):
        estimate = cog.estimate_cog(readings, GEOMETRY)
    assert not estimate.identifiability.ok
    assert abs(estimate.identifiability.weakest["z_G"]) > 0.9


def test_condition_number_scales_as_one_over_tan_tilt():
    """The height enters through m g tan θ / L only: κ ∝ 1/tan θ for small θ."""
    kappa = {}
    for tilt in (1.0, 2.0, 4.0):
        readings = cog.synthesise_readings(TRUTH, _tilt_design(tilt), SD, np.random.default_rng(1))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", cog.PoorlyIdentified)
            estimate = cog.estimate_cog(readings, GEOMETRY, linear_solver=None)
        kappa[tilt] = estimate.identifiability.condition_number * np.tan(np.radians(tilt))
    assert kappa[1.0] == pytest.approx(kappa[2.0], rel=0.02)
    assert kappa[2.0] == pytest.approx(kappa[4.0], rel=0.02)


# ----------------------------------------------------------------------------------------------- bad data

HEADER = "kind,axis,angle_deg,value_N,sd_N\n"
GOOD = ["front_axle,level,0,17500,50", "rear_axle,level,0,26600,50", "left,level,0,22500,50",
        "right,level,0,21600,50", "front_axle,pitch_front_up,20,12300,50"]


def _write(tmp_path, lines, header=HEADER):
    path = tmp_path / "readings.csv"
    path.write_text(header + "\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("row, message", [
    ("rear_axle,pitch_front_up,20,-12,50", "row 7: load -12 N is negative"),
    ("rear_axle,pitch_front_up,90,31000,50", r"row 7: angle 90° is outside \(-90°, 90°\)"),
    ("rear_axle,pitch_rear_up,-95,31000,50", r"row 7: angle -95° is outside"),
    ("rear_axle,pitch_front_up,20,31000,0", "row 7: sd 0 N must be positive"),
    ("rear_wheel,level,0,31000,50", "row 7: kind 'rear_wheel' is unknown"),
    ("rear_axle,upside_down,0,31000,50", "row 7: axis 'upside_down' is unknown"),
    ("rear_axle,level,12,31000,50", "row 7: axis level with angle 12°"),
    ("rear_axle,pitch_front_up,20,heavy,50", "row 7: value_N 'heavy' is not a number"),
    ("front_axle,level,0,17500,50", "row 7: duplicate of row 2"),
    ("rear_axle,pitch_front_up,20", "row 7: 3 fields, the header has 5"),
])
def test_bad_rows_name_the_file_and_row(tmp_path, row, message):
    path = _write(tmp_path, GOOD + [row])
    with pytest.raises(ValueError, match=f"readings.csv: {message}"):
        cog.read_readings(path)


def test_missing_columns_are_named(tmp_path):
    path = _write(tmp_path, [g.rsplit(",", 1)[0] for g in GOOD], header="kind,axis,angle_deg,value_N\n")
    with pytest.raises(ValueError, match=r"readings.csv: row 1: missing column\(s\) sd_N"):
        cog.read_readings(path)


def test_comments_and_blank_lines_keep_row_numbers(tmp_path):
    path = _write(tmp_path, ["# weighbridge 3, 2026-05-04", ""] + GOOD + ["rear_axle,level,0,-1,50"])
    with pytest.raises(ValueError, match="readings.csv: row 9: load -1 N is negative"):
        cog.read_readings(path)


def test_repeated_weighings_are_told_apart_by_an_extra_column(tmp_path):
    path = _write(tmp_path, [g + f",{i}" for i, g in enumerate(GOOD + [GOOD[0]])],
                  header=HEADER.strip() + ",repeat\n")
    readings = cog.read_readings(path)
    assert len(readings) == 6 and readings.row.tolist() == [2, 3, 4, 5, 6, 7]


def test_written_readings_read_back_exactly(tmp_path):
    readings = cog.synthesise_readings(TRUTH, DESIGN.repeat(2), SD, np.random.default_rng(9))
    cog.write_readings(readings, tmp_path / "out.csv")
    back = cog.read_readings(tmp_path / "out.csv")
    for field in ("kind", "axis", "value", "sd", "row"):
        np.testing.assert_array_equal(getattr(back, field), getattr(readings, field))
    np.testing.assert_allclose(back.angle, readings.angle, rtol=1e-15)
    assert set(KINDS) >= set(back.kind)


def test_correlation_is_the_covariance_scaled_by_the_standard_errors(noisy):
    """D⁻¹ C D⁻¹ against curve_fit's covariance (forward model, finite-difference Jacobian): symmetric,
    unit diagonal, positive semi-definite."""
    readings, estimate = noisy
    weights = np.array([KINDS[k] for k in readings.kind])

    def model(_, m, x, y, z):
        w = loads(GEOMETRY, m, x, y, z, readings.axis, readings.angle)
        return np.sum(weights * np.stack([w.front_left, w.front_right, w.rear_left, w.rear_right], -1), -1)

    _, pcov = optimize.curve_fit(model, None, readings.value, p0=estimate.values, sigma=readings.sd,
                                 absolute_sigma=True)
    d = np.sqrt(np.diag(pcov))
    corr = estimate.correlation
    # curve_fit's forward differences (step ~√eps of each unknown) are off by ~√eps ≈ 1.5e-8 relative,
    # the readings being quadratic in θ; 1e-6 leaves margin (measured 1.1e-8)
    np.testing.assert_allclose(corr, pcov / np.outer(d, d), atol=1e-6)
    np.testing.assert_array_equal(np.diag(corr), 1.0)
    np.testing.assert_array_equal(corr, corr.T)  # the covariance is symmetrised: exactly, on any BLAS kernel
    assert np.linalg.eigvalsh(corr).min() > 0  # positive definite: the design is identifiable
    assert np.abs(corr).max() <= 1.0


def test_intervals_are_normal_quantiles_and_cover_the_truth():
    """θ̂ ± z se with z = Φ⁻¹((1 + level)/2): 1.959963984540054 at 95 % and 1 at erf(1/√2) (closed
    forms); over 400 seeded repeats each unknown's 95 % interval covers the truth 95 % of the time."""
    readings = cog.synthesise_readings(TRUTH, DESIGN, SD, np.random.default_rng(3))
    e = cog.estimate_cog(readings, GEOMETRY, linear_solver=None)
    np.testing.assert_allclose(e.intervals() - e.values[:, None],
                               np.outer(e.std_errors, [-1.959963984540054, 1.959963984540054]), rtol=1e-12)
    one_sigma = e.intervals(level=0.6826894921370859)  # erf(1/√2)
    np.testing.assert_allclose(one_sigma[:, 1] - e.values, e.std_errors, rtol=1e-12)
    rng, truth, repeats = np.random.default_rng(21), _truth(TRUTH), 400
    hits = np.zeros(4)
    for _ in range(repeats):
        ci = cog.estimate_cog(cog.synthesise_readings(TRUTH, DESIGN, SD, rng), GEOMETRY,
                              linear_solver=None).intervals()
        hits += (ci[:, 0] <= truth) & (truth <= ci[:, 1])
    # binomial standard error sqrt(0.95·0.05/400) = 0.011; ±3 of them (measured 0.955, 0.948, 0.958, 0.963)
    np.testing.assert_allclose(hits / repeats, 0.95, atol=3 * np.sqrt(0.95 * 0.05 / repeats))
