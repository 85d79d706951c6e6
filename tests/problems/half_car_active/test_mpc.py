"""The half car's MPC: its prediction model, the unconstrained MPC against the discrete LQR, the hard
force limit, the roads it is measured on.

References: ``ride.lsim`` of the pitch plane (the prediction model from rest under a held force);
``scipy.linalg.solve_discrete_are`` on the prediction model and a loop closed here, propagated by
``scipy.signal.cont2discrete`` (the unconstrained MPC with the LQR terminal cost *is* that LQR, Rawlings,
Mayne & Diehl 2017, Sec. 2.5); the roads of a semi-active design of the same run seed.
"""

from __future__ import annotations

from dataclasses import astuple

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from tests.conftest import REPO, refused_line
from workbench.control.mpc import MpcDesign, MpcOptions
from workbench.models import pitch_plane, ride
from workbench.models.semi_active import road_seeds
from workbench.problems.half_car_active import family
from workbench.problems.half_car_active.mpc import FORCE_UNIT, MODEL_OUTPUTS, grid, simulate_mpc
from workbench.result import Design
from workbench.spec import load_preset, load_spec

SPEC = REPO / "problems" / "half_car_active.toml"
WEIGHTS = load_preset(REPO / "solvers" / "halfcar_mpc.toml").options["output_weights"]
R = 2.5e-7  # the preset's input weight per N²


def _setup():
    problem = load_spec(SPEC).build()
    return problem, problem.family.setup(problem)


def test_the_prediction_model_is_the_car_under_a_held_force():
    _, setup = _setup()
    dt = 0.005
    model = setup.mpc_model(dt)
    u = np.array([800.0, -500.0])
    xi = np.zeros(model.sizes[0])
    z = []
    for _ in range(60):
        xi = model.A @ xi + model.B @ u
        z.append(model.C @ xi)
    A, B, C, D = (np.asarray(m) for m in pitch_plane.actuated_state_space(*astuple(setup.car)))
    y = ride.lsim(A, B, C, D, np.tile(np.concatenate([np.zeros(2), u]), (61, 1)), dt)[1:]
    for i, name in enumerate(MODEL_OUTPUTS):
        ref = y[:, pitch_plane.OUTPUTS.index(name)] if name in pitch_plane.OUTPUTS else \
            np.full(60, u[["effort_front", "effort_rear"].index(name)])
        # two exact ZOH realisations: rounding (the force state in kN scaled back)
        np.testing.assert_allclose(np.array(z)[:, i], ref, rtol=0, atol=1e-11 * np.abs(ref).max())


def test_the_unconstrained_mpc_is_the_discrete_lqr():
    _, setup = _setup()
    dt, horizon = 0.005, 20
    design = MpcDesign(dt, MpcOptions(horizon=horizon, output_weights=WEIGHTS, input_weight=R))
    model = setup.mpc_model(dt)
    h = dt / grid(dt, setup.delay, family.BUMP_STEP)
    t, w = family.bump_road(setup, h)
    run = simulate_mpc(design, setup.car, w, h)
    # the LQR of the prediction model: Σ_j z_jᵀ W z_j + u_jᵀ R u_j, z = C ξ
    Wz = np.diag([WEIGHTS.get(name, 0.0) for name in model.outputs])
    P = scipy.linalg.solve_discrete_are(model.A, model.B, model.C.T @ Wz @ model.C, R * np.eye(2))
    K = np.linalg.solve(R * np.eye(2) + model.B.T @ P @ model.B, model.B.T @ P @ model.A)
    A, B, C, D = (np.asarray(m) for m in pitch_plane.actuated_state_space(*astuple(setup.car)))
    phi, gamma, *_ = scipy.signal.cont2discrete((A, B, C, D), h, method="zoh")
    m = round(dt / h)
    x, u = np.zeros(8), np.zeros(2)
    forces, heave = [], []
    for k in range(len(t)):
        if k % m == 0:
            u = -K @ np.concatenate([x, u / FORCE_UNIT])
        forces.append(u.copy())
        heave.append(C[0] @ x + D[0] @ np.concatenate([w[k], u]))
        x = phi @ x + gamma @ np.concatenate([w[k], u])
    forces, heave = np.array(forces), np.array(heave)
    assert run.failures == 0 and np.abs(forces).max() > 2500.0  # the unconstrained LQR would exceed 2 kN
    # OSQP's tolerance (1e-6 on the QP scaled by the input scale 1/√R = 2 kN) bounds the difference from the
    # closed form; measured 3e-10 of the peak
    for got, ref in ((run.signals["effort_front"], forces[:, 0]), (run.signals["effort_rear"], forces[:, 1]),
                     (run.signals["heave_accel"], heave)):
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6 * np.abs(ref).max())


def test_the_preset_keeps_its_hard_force_limit_and_measures_on_the_semi_active_roads(monkeypatch):
    # a short road so the run is quick (the measurement is the same with the family's 30 s)
    monkeypatch.setattr(family, "MPC_ROAD_SECONDS", 3.0)
    monkeypatch.setattr(family, "MPC_ROAD_SETTLE", 1.0)
    problem, setup = _setup()
    from workbench.solvers import resolve_options
    from workbench.solvers.control_designs import _mpc_design

    options = resolve_options(load_preset(REPO / "solvers" / "halfcar_mpc.toml"))
    design = Design("mpc", mpc=_mpc_design(problem, setup, setup.mpc_model(options["dt"]), options))
    outputs, measured = family.mpc_metrics(setup, design, 7)
    again, _ = family.mpc_metrics(setup, design, 7)
    assert again == outputs  # the same seeds: the same roads, the same QPs
    assert measured.reported["road_seeds"] == list(road_seeds(7, family.MPC_ROADS))
    # the first MPC_ROADS roads of a semi-active design of the same run seed (SeedSequence prefixes)
    assert tuple(measured.reported["road_seeds"]) == road_seeds(7, 8)[:family.MPC_ROADS]
    for corner in ("front", "rear"):
        # |F| ≤ 2 kN hard: OSQP's primal tolerance (1e-6 of the 2 kN input scale) at most
        assert outputs[f"bump_effort_{corner}_peak"] == pytest.approx(2000.0, rel=1e-5)
    assert measured.reported["osqp_failures"] == 0
    for name in ("spectral_abscissa", "hinf_norm", "mu_rp_peak"):
        assert np.isnan(outputs[name])  # not LTI: stored as None, shown empty


def test_an_mpc_preview_is_refused_in_one_line(tmp_path, cli):
    text = (REPO / "solvers" / "halfcar_mpc.toml").read_text().replace("preview = false", "preview = true")
    path = tmp_path / "preview.toml"
    path.write_text(text)
    line = refused_line(cli("compare", str(SPEC), "--solvers", str(path), "--out", str(tmp_path / "out")))
    assert "preview" in line and "allowed: false" in line, line


def test_a_dt_with_no_common_step_with_the_wheelbase_delay_is_refused(tmp_path, cli):
    assert grid(0.005, 0.14, 5e-4) == 10 and grid(0.005, 0.14, 1e-3) == 5  # 0.5 ms and 1 ms divide 0.14 s
    assert grid(0.0053, 0.14, 5e-4) == 53  # 0.1 ms: 1400 of them in 0.14 s
    # 0.00503 s (503 prime): the longest common step is 0.01 ms, beyond the 20-fold refinement allowed
    text = (REPO / "solvers" / "halfcar_mpc.toml").read_text().replace("dt = 0.005", "dt = 0.00503")
    path = tmp_path / "dt.toml"
    path.write_text(text)
    line = refused_line(cli("compare", str(SPEC), "--solvers", str(path), "--out", str(tmp_path / "out")))
    assert "no common step" in line, line
