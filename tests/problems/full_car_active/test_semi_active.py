"""Semi-active designs of the full car through the generic design solver ``semi_active``, and the MPC's
Monte Carlo over several roads.

References: the passive design's exact RMS restricted to the synthesised band (the closed-form two-track
CSD of :func:`road_tracks.velocity_csd`, isotropic coherency and the exact delay, on a Gauss grid over the
band only, summarised as the family does); the passive design's ZOH bump run of the LTI loop; a rerun with
the same seeds; identical tracks (the ``identical`` coherence), on which a symmetric car cannot roll.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests.conftest import REPO, refused_line
from workbench.models import full_car, iso2631, road_tracks, spectral
from workbench.models.semi_active import road_seeds
from workbench.problems import full_car_ride
from workbench.problems.full_car_active.family import SEAT_AXES, summarise
from workbench.solvers import solve
from workbench.spec import load_preset, load_spec

SPEC = REPO / "problems" / "full_car_active.toml"
BAND = (0.01, 10.0)  # cycle/m: the synthesis' default band (random_ride_car)
RMS = ("heave_accel_rms", "pitch_accel_rms", "roll_accel_rms", "seat_wk_rms", "seat_vtv", "travel_front_rms",
       "travel_rear_rms", "tyre_load_front_rms", "tyre_load_rear_rms", "tyre_load_ratio_worst")


def _preset(tmp_path, name: str, options: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\nalgorithm = "semi_active"\ndescription = "test"\nbudget = 1\n\n'
                    f"[options]\n{options}\n")
    return path


def _problem(**parameters):
    problem = load_spec(SPEC).build()
    return replace(problem, parameters={**problem.parameters, **parameters})


def _band_outputs(problem) -> dict[str, float]:
    """The passive car's family RMS outputs on the two-track road restricted to ``speed * BAND`` (Hz)."""
    v = problem.parameters
    car = full_car_ride.car(v)
    A, B, C, D = (np.asarray(m, dtype=float) for m in full_car.state_space(car))
    speed, L = float(v["speed"]), float(v["cog_to_front_axle"]) + float(v["cog_to_rear_axle"])
    # Gauss panels on the band alone, split so the delay's ripple (period 2π V / L) is resolved
    omega, w = spectral.frequency_grid(speed * BAND[0], speed * BAND[1], 40, 7, max_spacing=0.25 * speed / L)
    S = road_tracks.velocity_csd(omega, speed, road_tracks.iso8608_road(str(v["road_class"])), "full",
                                 track_width=0.5 * (float(v["front_track"]) + float(v["rear_track"])),
                                 wheelbase=L, model=str(v["coherence"]))
    rows = [*range(len(full_car.OUTPUTS)), *(full_car.OUTPUTS.index(row) for _, row in SEAT_AXES)]
    factor = np.ones((omega.size, len(rows)))
    for j, (axis, _) in enumerate(SEAT_AXES):
        weighting = iso2631.SEATED_AXES[axis].weighting
        factor[:, len(full_car.OUTPUTS) + j] = np.abs(iso2631.frequency_weighting(weighting,
                                                                                  omega / (2 * np.pi))) ** 2
    var = spectral.grid_variances(A, B, C[rows], D[rows], S, omega, w, factor)
    names = [*full_car.OUTPUTS, *(f"iso_{axis}" for axis, _ in SEAT_AXES)]
    rms = dict(zip(names, np.sqrt(np.asarray(var, dtype=float)), strict=True))
    rms |= {f"effort_{c}": 0.0 for c in full_car.CORNERS}
    setup = problem.family.setup(problem)
    return summarise(setup, rms)


def test_the_passive_law_is_the_passive_design(tmp_path):
    problem = _problem()
    options = 'law = "passive"\ndt = 0.0007\nduration = 15.0\nsettle = 3.0\nn_seeds = 8'
    semi = solve(problem, load_preset(_preset(tmp_path, "sa_passive", options)), 0)
    passive = solve(problem, load_preset(REPO / "solvers" / "passive.toml"), 0)
    assert semi.status == passive.status == "feasible"
    record = semi.design.semi_active
    assert record.c_min == record.c_max == record.gains == (1290.0, 1290.0, 1620.0, 1620.0)  # the spec's
    expected = _band_outputs(problem)
    se = semi.design.reported["standard_error"]
    for name in RMS:
        # the right track's amplitudes are random (its part independent of the left), so even the linear
        # car's mean square varies by seed: 3 standard errors of 8 roads of 15 s (SE 0.15-1.4 %); besides,
        # the held road velocity (sinc of f dt, 3 % at 200 Hz, where little variance is) and the line
        # spectrum against the integral (1e-4 here): 0.2 % allowed. With 64 roads of 30 s every output
        # was within 1.1 SE (SE 0.04-0.4 %), without the warp's start on the road's static state
        # (``Π B_road r(0)``) the travels came out 3-5 % high.
        assert abs(semi.outputs[name] - expected[name]) < 3 * se[name] + 2e-3 * expected[name], name
    for name, value in passive.outputs.items():
        if name.startswith("bump_") and name != "bump_force_peak":  # the same ZOH run of the same car
            assert semi.outputs[name] == pytest.approx(value, rel=1e-9), name
    for name in ("spectral_abscissa", "hinf_norm", "mu_rs_peak", "mu_rp_peak"):
        assert semi.outputs[name] is None  # not LTI: undefined, shown empty in the design table


def test_clipped_optimal_reads_the_car_state_through_the_reduced_coordinates(tmp_path):
    from workbench.control.lqg import lqr_design
    from workbench.problems.full_car_active.plant import warp_split

    problem = _problem()
    preset = load_preset(REPO / "solvers" / "fullcar_clipped.toml")
    options = {**preset.options, "duration": 6.0, "settle": 1.0, "n_seeds": 2}
    result = solve(problem, replace(preset, options=options), 0)
    K = np.array(result.design.semi_active.state_gain)
    assert K.shape == (4, len(full_car.STATES))
    model = problem.family.setup(problem).semi_active_model()
    lqr = lqr_design(model.optimal_plant, preset.options["output_weights"]).gain
    split = warp_split(replace(full_car_ride.car(problem.parameters), csf=0.0, csr=0.0))
    # K = K_r R on the car's 15 states: its restriction Q to the reduced coordinates is K_r again, and it
    # does not read the warp (K p = 0: no force reaches it); rounding of a 15-state product
    np.testing.assert_allclose(K @ split.Q, lqr[:, :14], rtol=1e-9, atol=1e-9 * np.abs(lqr).max())
    np.testing.assert_allclose(K @ split.right, 0.0, atol=1e-9 * np.abs(K).max())


def test_seeds_are_stored_and_a_rerun_reproduces_the_numbers(tmp_path):
    problem = _problem()
    options = ('law = "skyhook"\ngain = 3000.0\nc_min = 200.0\nc_max = 4000.0\ndt = 0.0007\nduration = 2.0\n'
               "settle = 0.5\nn_seeds = 2")
    preset = load_preset(_preset(tmp_path, "sa_sky", options))
    first, again, other = (solve(problem, preset, s) for s in (4, 4, 5))
    assert first.design.semi_active.seeds == road_seeds(4, 2) != other.design.semi_active.seeds
    assert again.outputs == first.outputs  # the same roads, the same arithmetic
    assert other.outputs["roll_accel_rms"] != first.outputs["roll_accel_rms"]  # other roads
    assert set(first.design.reported["standard_error"]) >= set(RMS)


def test_identical_tracks_cannot_roll_the_car(tmp_path):
    # the model's inputs: left wheels on track 0, right on track 1; with the identical coherence the two
    # tracks are the same profile, so the left/right symmetric car gets no roll input at all
    options = 'law = "passive"\ndt = 0.0007\nduration = 4.0\nsettle = 1.0\nn_seeds = 2'
    preset = load_preset(_preset(tmp_path, "sa_passive", options))
    same = solve(_problem(coherence="identical"), preset, 0)
    apart = solve(_problem(), preset, 0)
    assert same.design.semi_active.seeds == apart.design.semi_active.seeds
    # rounding of a state whose roll part is never excited, against about 1 rad/s² on the isotropic road
    assert same.outputs["roll_accel_rms"] < 1e-9 * apart.outputs["roll_accel_rms"]
    assert same.outputs["bump_roll_accel_peak"] == pytest.approx(apart.outputs["bump_roll_accel_peak"],
                                                                 rel=1e-12)  # the bump is the spec's


@pytest.mark.parametrize("options, message", [
    ('law = "passive"', "not a whole number of steps"),  # dt = 1 ms does not divide L / V = 0.1407 s
    ('law = "passive"\ndt = 0.0007\nc_min = 1300.0', "c_min > c_max at corner FL"),
    ('law = "clipped_optimal"\ndt = 0.0007\n[options.output_weights]\nseat_wk = 1.0',
     "'seat_wk' is not an output"),
])
def test_bad_options_are_refused_in_one_line(tmp_path, cli, options, message):
    preset = _preset(tmp_path, "bad", options)
    line = refused_line(cli("compare", str(SPEC), "--solvers", str(preset), "--out", str(tmp_path / "out")))
    assert message in line, line


@pytest.mark.slow
def test_the_mpc_is_measured_on_several_seeded_roads(tmp_path):
    from workbench.problems.full_car_active.family import MPC_ROADS

    problem = _problem(mpc_road_seconds=5.0)
    preset = load_preset(REPO / "solvers" / "fullcar_mpc.toml")
    first, again = (solve(problem, preset, 3) for _ in range(2))
    assert first.design.reported["road_seeds"] == list(road_seeds(3, MPC_ROADS))
    assert again.outputs == first.outputs  # OSQP is deterministic on the same roads
    se = first.design.reported["standard_error"]
    assert all(se[name] > 0 for name in RMS)  # different roads, different values
