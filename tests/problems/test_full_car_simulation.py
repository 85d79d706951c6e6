"""The full-car ride family's statistics against long time simulations of synthesised correlated roads.

``full_car_ride`` sums the four-wheel cross-spectral density of a two-track ISO 8608 road over one fixed
frequency grid. Here the same car runs over seeded random-phase two-track roads
(``road_tracks.synthesize_tracks``: isotropic left/right coherency, the rear wheels ``L / V`` behind),
stepped exactly in time with the ISO 2631-1 weighting filters in series with the seat rows
(``benchmarks.bench_spectral.simulate_full_car``), and the family's outputs are rebuilt from the simulated
mean squares by their documented definitions (``bench_spectral.full_car_outputs``). Two cars: the spec's
baseline, and the IPOPT optimum's springs and dampers with anti-roll bars added.

The roads cover 0.05 Hz – 6 kHz in two bands (``bench_spectral.FULL_CAR_BANDS``: a long record at 1 ms to
60.5 Hz and a 1 s record at 10 µs above, where only the tyre loads still have variance); what the
family integrates outside them is measured first.
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.bench_spectral import (
    FULL_CAR_BANDS,
    FULL_CAR_SEAT_AXES,
    FULL_CAR_TUNED,
    full_car_outputs,
    simulated_variances,
)
from tests.conftest import REPO
from workbench.models import iso2631, road_tracks, spectral
from workbench.problems import full_car_ride as fr
from workbench.problems import speed_sweep
from workbench.spec import load_spec

SPEC = REPO / "problems" / "full_car_tuning.toml"
#: Seed of the antithetic roads of the fast test (one pair per car and speed).
PAIR_SEED = 20260101
#: Seeds of the independent roads of the slow test, and the period of each (s of travel per speed).
SEEDS, PERIOD = tuple(range(101, 113)), 500.0


@pytest.fixture(scope="module")
def cars():
    problem = load_spec(SPEC).build()
    base = {**problem.parameters, **problem.baseline()}
    return {"baseline": base, "tuned": {**base, **FULL_CAR_TUNED}}


def outside_the_simulated_bands(values, speed):
    """The share of each row's variance (``fr.ROWS``, the seat rows ISO-weighted) that lies below and above
    the simulated bands: ``spectral.psd`` of the elevation realisation on logarithmic grids (trapezoid in
    ``ln ω``, 400 points a decade), divided by the family's grid variances."""
    A, B, C, D = fr.displacement_system(values)
    road = road_tracks.iso8608_road(str(values["road_class"]))

    track = 0.5 * (values["front_track"] + values["rear_track"])
    wheelbase = values["cog_to_front_axle"] + values["cog_to_rear_axle"]

    def csd(omega):
        return road_tracks.displacement_csd(omega, speed, road, "full", track_width=track,
                                            wheelbase=wheelbase, model=str(values["coherence"]))

    parts = []
    for lo, hi in ((1e-5, FULL_CAR_BANDS[0][0]), (FULL_CAR_BANDS[-1][1], 1e8)):
        f = np.geomspace(lo, hi, int(400 * np.log10(hi / lo)))
        s = spectral.psd(A, B, C, D, csd, 2 * np.pi * f) * 2 * np.pi * f[:, None]   # per unit of ln ω
        for row, axis in FULL_CAR_SEAT_AXES.items():
            weighting = iso2631.SEATED_AXES[axis].weighting
            s[:, fr.ROWS.index(row)] *= np.abs(iso2631.frequency_weighting(weighting, f)) ** 2
        parts.append(np.trapezoid(s, np.log(f), axis=0))
    return np.array(parts) / np.asarray(fr.variances(values, speed))


def test_the_simulated_bands_hold_all_but_0_1_percent_of_every_variance(cars):
    """Below 0.05 Hz every PSD falls as ω² (measured ≤ 2.7e-5 of a variance, the travels); above 6 kHz
    only the tyre loads are left, falling as ω⁻² (≈ k_t² × the road's elevation PSD): measured ≤ 5.5e-4,
    the other rows ≤ 1e-9. So the simulated road misses less than 0.1 % of every variance (0.03 % in
    RMS). The trapezoid's own error on 400 points a decade is far below these (smooth power laws)."""
    for values in cars.values():
        for speed in speed_sweep.speeds(values):
            below, above = outside_the_simulated_bands(values, speed)
            assert np.all(below < 1e-4) and np.all(below + above < 1e-3), (speed, below.max(), above.max())
            tyres = [fr.ROWS.index(f"tyre_load_{c}") for c in ("FL", "FR", "RL", "RR")]
            others = np.setdiff1d(np.arange(len(fr.ROWS)), tyres)
            assert np.all(above[others] < 1e-8)


def _compare(exact, simulated, tolerance):
    worst = {k: simulated[k] / float(exact[k]) - 1 for k in simulated}
    for name, difference in worst.items():
        assert abs(difference) < tolerance[name], (name, difference, tolerance[name])
    return worst


def test_antithetic_roads_over_whole_periods_give_every_output_and_row_of_the_family(cars):
    """One antithetic pair of roads (seed :data:`PAIR_SEED`) per car and speed, each driven over exactly
    one 50 s period after 10 s to settle. Over a whole period the sampled mean square of a periodic
    response is the sum over the road's lines of their power; the pair's mean cancels the only
    phase-dependent part of it, the left/right cross term ``2 Re(a b* Z_L Z_E*)`` of each line, so the pair
    leaves no Monte-Carlo error (seeds 1 and 2 agreed to 1e-6). What is left is deterministic:
    - the road velocity held over each step, second order in ``f dt`` (≤ 0.06 on each band's content):
      measured ≤ 4e-4 in RMS (the damper velocities); halving both steps cut it to ≤ 1e-4;
    - the band: the tyre loads' tail above 6 kHz, ≤ 2.8e-4 in RMS (previous test), which is what is left
      of their difference (3.4e-4) after halving the steps;
    - the lines' sum for the integral (``Δf = 0.02`` Hz, smooth spectra vanishing at the band edges).
    Measured: every row at every speed within 5.6e-4 in RMS (the tyre loads), the outputs within 5.6e-4
    and the damper power (a variance) within 7.7e-4; so 1e-3 on every RMS value, 2e-3 on the power."""
    for label, values in cars.items():
        per_speed = [simulated_variances(values, speed, PAIR_SEED, 50.0, antithetic=True)
                     for speed in speed_sweep.speeds(values)]
        for speed, simulated in zip(speed_sweep.speeds(values), per_speed, strict=True):
            exact = np.asarray(fr.variances(values, speed))
            rms = np.array([np.sqrt(simulated[row] / exact[i]) - 1 for i, row in enumerate(fr.ROWS)])
            assert np.all(np.abs(rms) < 1e-3), (label, speed, dict(zip(fr.ROWS, rms.round(5), strict=True)))
        outputs = full_car_outputs(values, per_speed)
        tolerance = {name: 2e-3 if name == "damper_power" else 1e-3 for name in outputs}
        _compare(fr.FullCarRide().model(values), outputs, tolerance)


def _pooled_outputs(values, runs, members):
    """The outputs from the mean variances of the seeds ``members`` (``runs[seed][speed][row]``)."""
    mean = [{row: np.mean([runs[m][i][row] for m in members]) for row in runs[0][i]}
            for i in range(len(runs[0]))]
    return full_car_outputs(values, mean)


@pytest.mark.slow
def test_independent_roads_give_every_output_within_its_monte_carlo_error(cars):
    """Plain (not antithetic) roads: 12 independent seeds (:data:`SEEDS`) per car and speed, one 500 s
    period each. The outputs are built from the seeds' mean variances, their standard error by the
    jackknife over the seeds (leave one seed out). The random left/right phases leave a per-seed scatter
    of up to 1 % at 300 s periods (the tuned car's travel, 8 seeds: standard error 0.36 %), so the
    standard error of 12 × 500 s is about 0.23 %, asserted below 0.3 %; then every output is within
    max(1 %, 4 standard errors) of the family's, which at that error is the issue's 1 % (the
    deterministic part is ≤ 5.6e-4: previous test)."""
    for label, values in cars.items():
        speeds = speed_sweep.speeds(values)
        runs = [[simulated_variances(values, speed, seed, PERIOD) for speed in speeds] for seed in SEEDS]

        k = len(SEEDS)
        estimate = _pooled_outputs(values, runs, range(k))
        leave_one_out = [_pooled_outputs(values, runs, [m for m in range(k) if m != j]) for j in range(k)]
        exact = fr.FullCarRide().model(values)
        for name, value in estimate.items():
            jack = np.array([o[name] for o in leave_one_out])
            se = np.sqrt((k - 1) / k * np.sum((jack - jack.mean()) ** 2)) / value
            difference = value / float(exact[name]) - 1
            print(f"{label} {name}: simulated/exact - 1 = {difference:+.5f}, standard error {se:.5f} "
                  f"(seeds {SEEDS[0]}-{SEEDS[-1]})")
            assert se < 3e-3, (label, name, se, SEEDS)
            assert abs(difference) < max(1e-2, 4 * se), (label, name, difference, se, SEEDS)
