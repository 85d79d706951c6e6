"""Semi-active designs of the half car through the generic design solver ``semi_active``.

References: the passive design (exact-delay RMS on the white road, ZOH bump run of the LTI loop)
with the part of the road the synthesis leaves out (outside 0.2-200 Hz) taken off by quadrature of the
pitch plane's transfer functions with the exact wheelbase delay; the LQR of the undamped car alone
(the clipped-optimal law's gain); the SQLite store (round trip); a rerun with the same seeds.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate

from tests.conftest import REPO, refused_line
from workbench.models import iso2631, pitch_plane, road
from workbench.models.semi_active import road_seeds
from workbench.solvers import solve
from workbench.spec import load_preset, load_spec
from workbench.store import Store

SPEC = REPO / "problems" / "half_car_active.toml"
RMS = ("heave_accel_rms", "pitch_accel_rms", "seat_wk_rms", "travel_front_rms", "travel_rear_rms",
       "tyre_load_front_rms", "tyre_load_rear_rms")
BAND = (0.01, 10.0)  # cycle/m: the synthesis' default band (random_ride_car)


def _preset(tmp_path, name: str, options: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\nalgorithm = "semi_active"\ndescription = "test"\nbudget = 1\n\n'
                    f"[options]\n{options}\n")
    return path


def _problem():
    return load_spec(SPEC).build()


def _outside_share(problem, name: str) -> float:
    """The share of the passive car's variance of ``name`` outside the synthesised band, on a white road
    velocity with the rear wheel exactly L / V behind (quadrature; |H_f|² + |H_r|² above the band, where
    the front-rear cross term is below 1e-6 of it)."""
    v = problem.parameters
    car = {k: float(v[k]) for k in pitch_plane.PARAMETERS}
    A, B, C, D = (np.asarray(m) for m in pitch_plane.state_space(**car, seat=float(v["seat"])))
    speed = float(v["speed"])
    tau, s_v = (car["a"] + car["b"]) / speed, road.iso8608_velocity_psd(str(v["road_class"]), speed)
    signal = {"seat_wk": "seat_accel"}.get(name[:-4], name[:-4])
    row = pitch_plane.OUTPUTS.index(signal)

    def g(f: float, cross: bool) -> float:
        h = C[row] @ np.linalg.solve(2j * np.pi * f * np.eye(8) - A, B)
        wk = abs(iso2631.wk_weighting(f)) ** 2 if name == "seat_wk_rms" else 1.0
        if cross:
            power = abs(h[0] + h[1] * np.exp(-2j * np.pi * f * tau)) ** 2
        else:
            power = abs(h[0]) ** 2 + abs(h[1]) ** 2
        return float(power * wk * s_v)

    def q(lo: float, hi: float, cross: bool) -> float:
        return scipy.integrate.quad(lambda u: g(np.exp(u), cross) * np.exp(u), np.log(lo), np.log(hi),
                                    limit=2000, epsabs=0, epsrel=1e-10)[0]

    lo, hi = speed * BAND[0], speed * BAND[1]
    outside = q(1e-6, lo, True) + q(hi, 1e6, False)
    return outside / (outside + q(lo, hi, True))


def test_the_passive_law_is_the_passive_design(tmp_path):
    problem = _problem()
    semi = solve(problem, load_preset(_preset(tmp_path, "sa_passive", 'law = "passive"')), 0)
    passive = solve(problem, load_preset(REPO / "solvers" / "passive.toml"), 0)
    assert semi.status == passive.status == "feasible"
    record = semi.design.semi_active
    assert record.c_min == record.c_max == record.gains == (1000.0, 1200.0)  # the spec's csf, csr
    se = semi.design.reported["standard_error"]
    for name in RMS:
        # the synthesised road lacks the part of the white road outside 0.2-200 Hz (up to 1.2 % of the
        # tyre loads' variance); what remains: 3 Monte Carlo standard errors (a linear car: rounding and
        # the end of the settling transient), the road's linear joins and its line spectrum (a sum over
        # lines 1/30 Hz apart against the integral): measured at most 0.04 % (pitch), 0.1 % allowed
        expected = passive.outputs[name] * np.sqrt(1 - _outside_share(problem, name))
        assert abs(semi.outputs[name] - expected) < 3 * se[name] + 1e-3 * expected, name
    for name, value in passive.outputs.items():
        if name.startswith("bump_") and "effort" not in name:  # the same ZOH run of the same car: rounding
            assert semi.outputs[name] == pytest.approx(value, rel=1e-12), name
    for name in ("spectral_abscissa", "hinf_norm", "mu_rs_peak", "mu_rp_peak", "rms_error"):
        assert semi.outputs[name] is None  # not LTI: undefined, shown empty in the design table


def test_clipped_optimal_clips_the_lqr_of_the_undamped_car(tmp_path):
    from workbench.control.lqg import lqr_design
    from workbench.control.stationary import LinearPlant

    problem = _problem()
    preset = load_preset(REPO / "solvers" / "halfcar_clipped.toml")
    result = solve(problem, preset, 0)
    K = np.array(result.design.semi_active.state_gain)
    assert K.shape == (2, 8)
    # second route: the LQR of the car alone (no Padé states, no road model: the gain does not depend on
    # the disturbance), built here from the pitch plane with zero damping
    v = problem.parameters
    car = {**{k: float(v[k]) for k in pitch_plane.PARAMETERS}, "csf": 0.0, "csr": 0.0}
    A, B, C, D = (np.asarray(m) for m in pitch_plane.actuated_state_space(**car, seat=float(v["seat"])))
    names = ("heave_accel", "pitch_accel", "travel_front", "travel_rear", "tyre_load_front", "tyre_load_rear")
    rows = [pitch_plane.OUTPUTS.index(n) for n in names]
    plant = LinearPlant(A=A, Bw=B[:, :1], Bu=B[:, 2:], Cz=np.vstack([C[rows], np.zeros((2, 8))]),
                        Dzu=np.vstack([D[rows, 2:], np.eye(2)]), Cy=np.eye(8), Dyu=np.zeros((8, 2)),
                        outputs=(*names, "effort_front", "effort_rear"),
                        measurements=tuple(pitch_plane.STATES), controls=("force_front", "force_rear"))
    alone = lqr_design(plant, preset.options["output_weights"]).gain
    # two Riccati equations (16 and 8 states) of a block-triangular problem: conditioning, 1e-6
    np.testing.assert_allclose(K, alone, rtol=1e-6, atol=1e-6 * np.abs(alone).max())
    passive = solve(problem, load_preset(REPO / "solvers" / "passive.toml"), 0)
    # the clipped LQR rides softer than the passive car (measured 0.405 against 0.670 m/s², SE 0.001)
    assert result.outputs["seat_wk_rms"] + 3 * result.design.reported["standard_error"]["seat_wk_rms"] \
        < 0.7 * passive.outputs["seat_wk_rms"]


def test_seeds_are_stored_and_a_rerun_reproduces_the_numbers(tmp_path):
    problem = _problem()
    options = ('law = "skyhook"\ngain = 3000.0\nc_min = 200.0\nc_max = 4000.0\nduration = 6.0\nsettle = 1.0\n'
               "n_seeds = 3")
    preset = load_preset(_preset(tmp_path, "sa_sky", options))
    first, again, other = (solve(problem, preset, s) for s in (4, 4, 5))
    assert first.design.semi_active.seeds == road_seeds(4, 3) != other.design.semi_active.seeds
    assert again.outputs == first.outputs  # the same roads, the same arithmetic
    # other roads: the mean square of a nonlinear car depends on the phases
    assert other.outputs["heave_accel_rms"] != first.outputs["heave_accel_rms"]
    with Store(tmp_path / "results.sqlite") as store:
        store.add(first)
        (back,) = store.results()
    assert back.design == first.design and back.outputs == first.outputs  # the JSON round trip
    assert back.design.semi_active.laws()[0].c_sky == 3000.0


@pytest.mark.parametrize("options, message", [
    ('law = "skyhook"', "'gain' is needed by law = 'skyhook'"),
    ('law = "on_off_skyhook"\ngain = 100.0', "'gain' is not used"),
    ('law = "bogus"', "allowed: 'passive'"),
    ('law = "passive"\nc_min = 3000.0\nc_max = 200.0', "c_min = 3000 > c_max = 200"),
    ('law = "passive"\nc_min = 1100.0', "c_min > c_max at corner front"),
    ('law = "passive"\ndt = 0.0015', "not a whole number of steps"),
    ('law = "skyhook"\ngain = 3000.0\nc_max = 1e6\ndt = 0.01', "too large"),
    ('law = "clipped_optimal"\n[options.output_weights]\nroll_accel = 1.0', "'roll_accel' is not an output"),
    ('law = "hybrid"\ngain = 1000.0\nalpha = 1.5', "must be <= 1"),
])
def test_bad_options_are_refused_in_one_line(tmp_path, cli, options, message):
    preset = _preset(tmp_path, "bad", options)
    line = refused_line(cli("compare", str(SPEC), "--solvers", str(preset), "--out", str(tmp_path / "out")))
    assert message in line, line


def test_a_family_with_no_semi_active_car_is_refused(tmp_path, cli):
    preset = _preset(tmp_path, "sky", 'law = "skyhook"\ngain = 3000.0')
    spec = REPO / "problems" / "yaw_moment_control_designs.toml"
    line = refused_line(cli("compare", str(spec), "--solvers", str(preset), "--out", str(tmp_path / "out")))
    assert "semi_active needs a car with semi-active corners" in line, line
