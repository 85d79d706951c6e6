"""Semi-active dampers on a car with several corners: the pitch-plane half car and the full car.

References: ``ride.lsim`` of the passive linear car (``pitch_plane`` / ``full_car`` state space with
the damping in the model: a second realisation of the same ZOH); the energy balance of a car on
white road velocities, mean damper power ``Σ kt S_v / 4`` over the wheels whatever the law; the
first-order convergence of the held damper force; a periodic road delayed by whole steps.
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.models import full_car, pitch_plane, ride, road
from workbench.models import semi_active as sa

HALF = dict(ms=690.0, iy=1222.0, a=1.3, b=1.5, ksf=18e3, ksr=22e3, csf=1000.0, csr=1200.0, muf=40.0,
            mur=45.0, ktf=200e3, ktr=200e3)
SEAT = 0.3
V = 20.0
S_V = road.iso8608_velocity_psd("C", V)
BAND = (0.01, 10.0)  # cycle/m: 0.2-200 Hz at 20 m/s
TAU = (HALF["a"] + HALF["b"]) / V  # 0.14 s: the rear wheel's delay
DAMPER = sa.SemiActiveDamper(200.0, 4000.0)


def _half(csf: float = 0.0, csr: float = 0.0, **change: float) -> sa.LinearCar:
    A, B, C, D = pitch_plane.actuated_state_space(**{**HALF, "csf": csf, "csr": csr, **change}, seat=SEAT)
    return sa.LinearCar.from_state_space(A, B, C, D, states=pitch_plane.STATES, outputs=pitch_plane.OUTPUTS,
                                         corners=("front", "rear"),
                                         wheel_states=("wheel_front_velocity", "wheel_rear_velocity"),
                                         damper_outputs=("damper_velocity_front", "damper_velocity_rear"))


def _road(seeds, duration, dt) -> np.ndarray:
    return sa.iso8608_road_velocity("C", V, seeds, duration=duration, dt=dt, band=BAND)


# ------------------------------------------------------------------------- passive equivalence
def test_the_half_car_with_a_fixed_coefficient_is_the_passive_pitch_plane():
    dt = 1e-3
    w = sa.delayed(_road([3, 4], 6.0, dt), sa.delay_steps((0.0, TAU), dt), periodic=False)
    laws = [sa.Skyhook(3000.0), sa.ClippedOptimal(np.ones(8))]  # any law: c_min = c_max leaves no choice
    dampers = [sa.SemiActiveDamper(HALF["csf"], HALF["csf"]), sa.SemiActiveDamper(HALF["csr"], HALF["csr"])]
    s = sa.simulate_car(_half(), laws, dampers, w, dt)
    A, B, C, D = (np.asarray(m) for m in pitch_plane.state_space(**HALF, seat=SEAT))
    for k in range(2):
        y = ride.lsim(A, B, C, D, w[k], dt)
        for i, name in enumerate(pitch_plane.OUTPUTS):  # two realisations of one ZOH: rounding only
            np.testing.assert_allclose(s.series[name][k], y[:, i], rtol=0, atol=1e-12 * np.abs(y[:, i]).max())
    for corner, c in (("front", HALF["csf"]), ("rear", HALF["csr"])):
        np.testing.assert_allclose(s.series[f"force_{corner}"], -c * s.series[f"relative_velocity_{corner}"],
                                   rtol=1e-14)
        np.testing.assert_allclose(s.series[f"relative_velocity_{corner}"],
                                   s.series[f"damper_velocity_{corner}"], rtol=1e-12, atol=1e-15)


def test_the_full_car_with_a_fixed_coefficient_is_the_passive_full_car():
    # four corners, an anti-roll bar and a different road under the left and right wheels
    p = dict(ms=1380.0, iy=2444.0, ix=450.0, a=1.3, b=1.5, tf=0.75, tr=0.75, ksf=18e3, ksr=22e3, csf=1000.0,
             csr=1200.0, muf=40.0, mur=45.0, ktf=200e3, ktr=200e3, karf=3e4, seat_x=0.3, seat_y=0.35)
    dt = 1e-3
    left, right = (sa.delayed(_road([s], 4.0, dt)[0], sa.delay_steps((0.0, TAU), dt), periodic=False)
                   for s in (5, 6))
    w = np.column_stack([left[:, 0], right[:, 0], left[:, 1], right[:, 1]])  # FL, FR, RL, RR
    A, B, C, D = full_car.actuated_state_space(full_car.FullCarParams(**{**p, "csf": 0.0, "csr": 0.0}))
    car = sa.LinearCar.from_state_space(A, B, C, D, states=full_car.STATES, outputs=full_car.OUTPUTS,
                                        corners=full_car.CORNERS,
                                        wheel_states=[f"wheel_velocity_{c}" for c in full_car.CORNERS],
                                        damper_outputs=[f"damper_velocity_{c}" for c in full_car.CORNERS])
    c = [p["csf"], p["csf"], p["csr"], p["csr"]]
    s = sa.simulate_car(car, sa.Groundhook(2500.0), [sa.SemiActiveDamper(ci, ci) for ci in c], w, dt)
    A, B, C, D = (np.asarray(m) for m in full_car.state_space(full_car.FullCarParams(**p)))
    y = ride.lsim(A, B, C, D, w, dt)
    for i, name in enumerate(full_car.OUTPUTS):  # rounding only
        np.testing.assert_allclose(s.series[name], y[:, i], rtol=0, atol=1e-11 * np.abs(y[:, i]).max())


# --------------------------------------------------------------------------- energy and steps
def test_skyhook_on_the_half_car_dissipates_what_the_road_puts_in():
    # Energy balance (Itô) on independent white road velocities at the two wheels: the stored energy is
    # stationary and each road puts in kt q / 2 = kt S_v / 4, so the dampers (the car has no other) absorb
    # Σ kt S_v / 4 whatever the law. The delayed road of a real car correlates the rear input with the
    # state (E[d_r ṙ_r] = q h(τ) ≠ 0), so it is not used here.
    seeds, duration, settle = range(48), 20.0, 3.0
    power = {}
    for dt in (2e-3, 1e-3):
        n, lead = round(duration / dt), round(settle / dt)
        w = np.stack([_road(seeds, duration, dt), _road([100 + s for s in seeds], duration, dt)], axis=-1)
        s = sa.simulate_car(_half(), sa.Skyhook(3000.0), DAMPER, w[:, np.arange(-lead, n) % n], dt)
        # one whole period of each (periodic) road after the settling run
        power[dt] = (s.series["power_front"] + s.series["power_rear"])[:, lead:].mean(axis=-1)
    extrapolated = 2 * power[1e-3] - power[2e-3]  # first order: Richardson per seed removes the step error
    se = extrapolated.std(ddof=1) / np.sqrt(extrapolated.size)
    expected = (HALF["ktf"] + HALF["ktr"]) * S_V / 4
    # 3 standard errors of the 48 extrapolated seeds (measured 0.21 %; the deviation +0.60 %), plus
    # 0.3 % for the road outside 0.2-200 Hz (the tail c kt² S_v / (3 mu² (2π)⁴ f³) is 0.06 % at
    # c = 4000 N·s/m and mu = 40 kg) and the linear joins of the road (the passive car on the same roads:
    # -0.30 % at 2 ms, -0.07 % at 1 ms, second order)
    assert abs(extrapolated.mean() - expected) < 3 * se + 3e-3 * expected, (extrapolated.mean(), se, expected)


def test_the_held_force_error_is_first_order_in_the_step():
    y = {}
    for dt in (2e-3, 1e-3, 5e-4):
        r = sa.random_ride_car(_half(), [sa.Skyhook(3000.0), sa.Hybrid(3000.0, 0.5)], DAMPER, road_class="C",
                               speed=V, seeds=[1, 2], delays=(0.0, TAU), duration=8.0, dt=dt, settle=2.0,
                               band=BAND, wk_outputs=("seat_accel",))
        y[dt] = r.rms
    for key in y[1e-3]:
        change = np.abs(y[5e-4][key] / y[1e-3][key] - 1).max()
        # the docstring's claim at 1 ms: an error under 1 %, i.e. a change under 1 % from 1 to 0.5 ms;
        # measured at most 0.31 % (rear tyre load)
        assert change < 1e-2, (key, change)
    for key in ("heave_accel_rms", "seat_accel_rms", "tyre_load_rear_rms"):
        ratio = (y[1e-3][key] - y[2e-3][key]) / (y[5e-4][key] - y[1e-3][key])
        # successive differences of a first-order method halve (ratio 2); the O(dt²) rest and the
        # switching decisions move it (measured 2.0-2.2 for these, the largest changes; outputs that
        # change by < 0.1 % have noisier ratios and are left to the bound above)
        assert np.all((ratio > 1.5) & (ratio < 3.0)), (key, ratio)


# ---------------------------------------------------------------------------- structure checks
def test_the_rear_road_is_the_front_one_a_wheelbase_later():
    dt = 1e-3
    w = _road([9], 5.0, dt)
    lag = sa.delay_steps((0.0, TAU), dt)
    assert lag == (0, 140)
    periodic = sa.delayed(w, lag, periodic=True)[0]
    np.testing.assert_array_equal(periodic[140:, 1], w[0, :-140])
    np.testing.assert_array_equal(periodic[:140, 1], w[0, -140:])  # wrapped round the period
    start = sa.delayed(w, lag, periodic=False)[0]
    np.testing.assert_array_equal(start[:140, 1], 0.0)
    np.testing.assert_array_equal(start[140:, 1], w[0, :-140])


def test_each_corner_takes_its_own_law_and_damper_and_batches_equal_separate_runs():
    common = dict(road_class="C", speed=V, seeds=[7, 8], delays=(0.0, TAU), duration=3.0, dt=2e-3,
                  settle=0.5, band=BAND)
    c_sky = np.array([2000.0, 4000.0])
    dampers = [DAMPER, sa.SemiActiveDamper(300.0, 3000.0)]
    batch = sa.random_ride_car(_half(), [sa.Skyhook(c_sky[:, None]), sa.Groundhook(2500.0)], dampers,
                               **common)
    assert batch.rms["seat_accel_rms"].shape == (2, 2)
    for i in range(2):
        one = sa.random_ride_car(_half(), [sa.Skyhook(float(c_sky[i])), sa.Groundhook(2500.0)], dampers,
                                 **common)
        for key, value in one.rms.items():  # batched matmul against the unbatched product: rounding
            np.testing.assert_allclose(batch.rms[key][i], value, rtol=1e-12)
    swapped = sa.random_ride_car(_half(), [sa.Groundhook(2500.0), sa.Skyhook(4000.0)], dampers, **common)
    assert not np.allclose(swapped.rms["travel_front_rms"], batch.rms["travel_front_rms"][1])


@pytest.mark.parametrize("call, match", [
    (lambda: sa.simulate_car(_half(), [sa.Skyhook(1.0)] * 3, DAMPER, np.zeros((5, 2)), 1e-3), "law"),
    (lambda: sa.simulate_car(_half(), sa.Skyhook(1.0), [DAMPER], np.zeros((5, 2)), 1e-3), "damper"),
    (lambda: sa.simulate_car(_half(), sa.Skyhook(1.0), DAMPER, np.zeros((5, 3)), 1e-3), "road_velocity"),
    (lambda: sa.simulate_car(_half(), sa.Skyhook(1.0), DAMPER, np.zeros((5, 2)), 1e-3, wk_outputs=["x"]),
     "wk_outputs"),
    (lambda: sa.random_ride_car(_half(), sa.Skyhook(1.0), DAMPER, road_class="C", speed=V, seeds=[1],
                                delays=(0.0, 0.1405), dt=1e-3), "delay"),
    (lambda: sa.LinearCar.from_state_space(*pitch_plane.actuated_state_space(**HALF),
                                           states=pitch_plane.STATES, outputs=pitch_plane.OUTPUTS,
                                           corners=("front", "rear"),
                                           wheel_states=("wheel_front_velocity",),
                                           damper_outputs=("damper_velocity_front", "damper_velocity_rear")),
     "wheel_states"),
])
def test_bad_input_raises_one_clear_line(call, match):
    with pytest.raises(ValueError, match=match) as err:
        call()
    assert "\n" not in str(err.value)
