"""Engineering limits declared on the families' outputs, and the verdict's flags from them.

References: closed forms (the static deflection m g / k of a spring, the body frequency
(1/2π)√(g/δ) of a static deflection δ, Φ(−1) of a Gaussian) and the published limits the
declarations cite.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from scipy.stats import norm

from workbench.models.vehicle import GRAVITY
from workbench.problems import FAMILIES
from workbench.problems.base import (
    RIDE_FREQUENCY_LIMIT,
    STATIC_DEFLECTION_LIMIT,
    STEERING_LOAD_LIMIT,
    TYRE_LOAD_RATIO_LIMIT,
    EngineeringLimit,
    Problem,
)
from workbench.report import statistics
from workbench.report.formatting import format_number
from workbench.report.verdict import Verdict, verdict
from workbench.result import Result
from workbench.solvers import solve
from workbench.solvers.base import make_result
from workbench.spec import load_preset, load_spec


def judged(problem: Problem, result: Result) -> Verdict:
    """The verdict of a comparison of one run."""
    runs, table = statistics.run_table(problem, [result]), statistics.comparison_table(problem, [result])
    return verdict(problem, [result], result, table=table, runs=runs, gradient={"ipopt"}, baseline={})


def limit_flags(v: Verdict) -> list[str]:
    return [w.text for w in v.warnings if w.kind == "engineering-limit"]


# ------------------------------------------------------------------ the declaration
@pytest.mark.parametrize(("kwargs", "wrong"), [
    ({"why": "x", "source": "y"}, "finite lower or upper bound"),
    ({"upper": math.inf, "why": "x", "source": "y"}, "finite lower or upper bound"),
    ({"lower": math.nan, "why": "x", "source": "y"}, "finite lower or upper bound"),
    ({"lower": 2.0, "upper": 0.8, "why": "x", "source": "y"}, "lower < upper"),
    ({"lower": 1.0, "upper": 1.0, "why": "x", "source": "y"}, "lower < upper"),
    ({"upper": 1.0, "why": " ", "source": "y"}, "why must be one non-empty line"),
    ({"upper": 1.0, "why": "x", "source": "a\nb"}, "source must be one non-empty line"),
])
def test_a_bad_declaration_is_one_line_value_error(kwargs, wrong):
    with pytest.raises(ValueError, match=wrong) as info:
        EngineeringLimit(**kwargs)
    assert "\n" not in str(info.value)


def test_crossed_says_which_side():
    band = EngineeringLimit(0.8, 2.0, "why", "source")
    assert [band.crossed(v) for v in (0.79, 0.8, 1.4, 2.0, 2.01)] == ["below", None, None, None, "above"]
    assert band.crossed(None) is None and band.crossed(math.nan) is None  # undefined: not judged
    assert STEERING_LOAD_LIMIT.crossed(0.19) == "below" and STEERING_LOAD_LIMIT.crossed(0.9) is None


def test_the_ride_limits_agree_with_each_other_and_the_gaussian_they_quote():
    # a spring deflected 0.5 m under its weight gives a body frequency (1/2π)√(g/δ) = 0.705 Hz,
    # below the 0.8 Hz the frequency limit allows: the deflection limit is not the looser of the two
    frequency = math.sqrt(GRAVITY / STATIC_DEFLECTION_LIMIT.upper) / (2 * math.pi)
    assert f"{frequency:.2f} Hz" in STATIC_DEFLECTION_LIMIT.why and frequency < RIDE_FREQUENCY_LIMIT.lower
    # an RMS dynamic load equal to the static load: the total load is negative Φ(−1) of the time
    assert f"{100 * norm.cdf(-1):.0f} %" in TYRE_LOAD_RATIO_LIMIT.why


@pytest.mark.parametrize(("family", "output", "limit"), [
    ("quarter_car_ride", "static_deflection", STATIC_DEFLECTION_LIMIT),
    ("quarter_car_ride", "tyre_load_ratio", TYRE_LOAD_RATIO_LIMIT),
    ("quarter_car_ride", "body_frequency", RIDE_FREQUENCY_LIMIT),
    ("full_car_ride", "static_deflection_worst", STATIC_DEFLECTION_LIMIT),
    ("full_car_ride", "tyre_load_ratio_worst", TYRE_LOAD_RATIO_LIMIT),
    ("full_car_ride", "heave_frequency", RIDE_FREQUENCY_LIMIT),
    ("tractor_4wd", "front_load_fraction", STEERING_LOAD_LIMIT),
    ("tractor_ballast", "front_load_ratio", STEERING_LOAD_LIMIT),
])
def test_the_limits_are_declared_on_the_families_outputs(family, output, limit):
    assert FAMILIES[family].output(output).limit is limit


def test_every_declared_limit_is_in_the_output_unit_and_cited():
    declared = [(f.name, o) for f in FAMILIES.values() for o in f.outputs if o.limit is not None]
    assert len(declared) >= 10
    for name, o in declared:
        assert o.limit.source.strip() and "(" in o.limit.source, (name, o.name)  # author (year)
        if o.limit is RIDE_FREQUENCY_LIMIT:
            assert o.unit == "Hz", (name, o.name)  # the limit is in Hz, not rad/s
        if o.limit is STATIC_DEFLECTION_LIMIT:
            assert o.unit == "m", (name, o.name)


# ------------------------------------------------------------------ the verdict
def test_the_tuned_damper_with_a_soft_spring_is_flagged():
    # the case: IPOPT tunes damper_tuning to a 2.3 kN/m spring, whose static deflection
    # m g / k = 400 kg x 9.81 / 2343 N/m = 1.67 m the spec does not bound
    problem = load_spec("problems/damper_tuning.toml").build()
    result = solve(problem, load_preset("ipopt"), 0)
    deflection = 400.0 * GRAVITY / result.x["spring_stiffness"]  # closed form, not the model's output
    assert deflection > 1.0
    flags = limit_flags(judged(problem, result))
    (static,) = [f for f in flags if f.startswith("static_deflection")]
    assert f"static_deflection = {format_number(deflection)} m exceeds 0.5 m" in static
    assert "Gillespie (1992)" in static
    # the body frequency of that spring, ≈ (1/2π)√(k/m) = 0.38 Hz, is below 0.8 Hz as well
    (body,) = [f for f in flags if f.startswith("body_frequency")]
    assert "is below 0.8 Hz" in body
    assert not any(f.startswith("tyre_load_ratio") for f in flags)  # the spec bounds it (≤ 1/3)


def test_a_tractor_with_its_weight_on_the_rear_axle_is_flagged_only_where_the_spec_is_silent():
    bounded = load_spec("problems/tractor_4wd_drawbar.toml").build()  # front_load_fraction >= 0.25
    free = replace(bounded, constraints=[c for c in bounded.constraints if c.name != "front_load_fraction"])
    for problem, flagged in ((bounded, False), (free, True)):
        # the CoG a = 1.8 m behind the front axle of L = 2.2 m: a static front share b / L = 0.18,
        # and the drawbar pull only moves more load to the rear
        x = {"slip": 0.12, "cog_to_front": 1.8}
        result = make_result(problem, load_preset("ipopt"), 0, x=[x[v.name] for v in problem.variables],
                             status="optimal", n_evaluations=1, history=[[1, 0.0]])
        assert result.outputs["front_load_fraction"] <= (2.2 - 1.8) / 2.2 < 0.2
        flags = [f for f in limit_flags(judged(problem, result)) if f.startswith("front_load_fraction")]
        assert len(flags) == flagged
        if flagged:
            assert "is below 0.2, which the spec does not bound" in flags[0] and "steering" in flags[0]
