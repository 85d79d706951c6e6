"""Tractor ballast and hitch for the largest drawbar pull the soil and stability allow (Eq. 3.7–3.19).

A rear-drive tractor (``workbench.models.tractor_stability``) with a ballast mass at a chosen
position, pulling at a chosen hitch height on a slope. The soil limits the traction of the
rear wheels by Mohr–Coulomb, ``F ≤ A c + W'_r tan φ`` (Eq. 1.8); the tractor needs
``F_R = W sin α + P`` (Eq. 3.9) and its rear load grows with the pull (Eq. 3.7), so the
largest pull the soil carries solves one linear equation. Steering needs a front-axle load of
at least a given share of the total (a constraint in the spec); the front reaching zero is
the overturn limit of Eq. 3.7–3.8.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from workbench.figures import Curve, LinePlot, curves_of
from workbench.models import backend as bk
from workbench.models import tractor_stability as ts
from workbench.models.vehicle import GRAVITY
from workbench.problems.base import (
    FRICTION_ANGLE,
    NON_NEGATIVE,
    POSITIVE,
    REAL,
    SLOPE,
    STEERING_LOAD_LIMIT,
    DomainCheck,
    Family,
    Output,
    Parameter,
    Problem,
)


def _tractor(values: Mapping[str, Any]) -> tuple[ts.Tractor, ts.Hitch, Any]:
    """The ballasted tractor, its hitch and the slope (rad)."""
    m, mb = values["tractor_mass"], values["ballast_mass"]
    total = m + mb
    tractor = ts.Tractor(weight=total * GRAVITY,
                         x_g=(m * values["cog_ahead"] + mb * values["ballast_position"]) / total,
                         z_g=(m * values["cog_height"] + mb * values["ballast_height"]) / total,
                         wheelbase=values["wheelbase"])
    hitch = ts.Hitch(height=values["hitch_height"], implement_weight=values["implement_mass"] * GRAVITY,
                     implement_behind=values["implement_behind"], implement_height=values["implement_height"])
    return tractor, hitch, values["slope"]


def soil_limited_pull(values: Mapping[str, Any]) -> Any:
    """The pull ``P`` at which the traction needed equals the soil's Mohr–Coulomb maximum (N).

    ``A c + W'_r(P) tan φ - (W sin α + P) = 0`` is linear in ``P`` (``W'_r`` is, Eq. 3.7), so
    ``P = -f(0) / (f(1) - f(0))`` exactly.
    """
    tractor, hitch, slope = _tractor(values)
    tan_phi = bk.tan(values["friction_angle"])

    def surplus(pull: Any) -> Any:
        _, rear = ts.axle_loads(tractor, hitch, pull, slope)
        return (values["contact_area"] * values["cohesion"] + rear * tan_phi
                - ts.traction_force(tractor, hitch, pull, slope))

    f0 = surplus(0.0)
    return -f0 / (surplus(1.0) - f0)


class TractorBallast(Family):
    name = "tractor_ballast"
    description = ("Rear-drive tractor: ballast mass and position and hitch height for the largest "
                   "drawbar pull the soil carries, with steerability and overturn limits")
    equations = "Eq. 3.7–3.11, 3.16–3.19 (longitudinal stability), Eq. 1.8 (Mohr–Coulomb thrust)"
    parameters = (
        Parameter("tractor_mass", 2850.0, "kg", "tractor mass without ballast", domain=POSITIVE),
        Parameter("cog_ahead", 0.54, "m", "CoG distance ahead of the rear axle, x_G (Eq. 3.3)", domain=REAL),
        Parameter("cog_height", 0.766, "m", "CoG height above the ground, r + y_a", domain=POSITIVE),
        Parameter("wheelbase", 1.88, "m", "wheelbase L", domain=POSITIVE),
        Parameter("slope", 0.0, "rad", "slope, positive uphill", domain=SLOPE),
        Parameter("ballast_mass", 0.0, "kg", "ballast mass added", domain=NON_NEGATIVE),
        Parameter("ballast_position", 2.3, "m", "ballast distance ahead of the rear axle (front weights "
                  "beyond the front axle at > L; wheel weights at 0)", domain=REAL),
        Parameter("ballast_height", 0.6, "m", "ballast CoG height above the ground", domain=NON_NEGATIVE),
        Parameter("hitch_height", 0.45, "m", "drawbar hitch height above the ground, y'", domain=POSITIVE),
        Parameter("implement_mass", 0.0, "kg", "mass carried on the hitch (a mounted implement, or a "
                  "trailer's hitch load as in Ch. 6 problem 3)", domain=NON_NEGATIVE),
        Parameter("implement_behind", 1.5, "m", "implement CoG distance behind the rear axle",
                  domain=NON_NEGATIVE),
        Parameter("implement_height", 1.0, "m", "implement CoG height above the ground", domain=NON_NEGATIVE),
        Parameter("contact_area", 0.152, "m^2", "rear tyres' total contact area A", domain=POSITIVE),
        Parameter("cohesion", 2000.0, "Pa", "soil cohesion c", domain=NON_NEGATIVE),
        Parameter("friction_angle", 0.5585053606381855, "rad", "soil internal friction angle φ",
                  domain=FRICTION_ANGLE),
    )
    outputs = (
        Output("drawbar_pull", "N", "largest drawbar pull the soil carries (Mohr–Coulomb on the rear "
               "wheels)"),
        Output("front_load_ratio", "", "front-axle load / total weight normal to the ground, at that pull",
               limit=STEERING_LOAD_LIMIT),
        Output("front_axle_load", "N", "front-axle load at that pull (Eq. 3.7)"),
        Output("rear_axle_load", "N", "rear-axle load at that pull"),
        Output("limit_drawbar_pull", "N", "pull at which the front axle lifts (overturn limit, Eq. 3.7)"),
        Output("overturn_margin", "", "1 - drawbar_pull / limit_drawbar_pull (> 0: no overturn)"),
        Output("required_traction_coefficient", "", "ψ' = F_R / W'_r at that pull (Eq. 3.11)"),
        Output("total_mass", "kg", "tractor plus ballast"),
        Output("hitch_load", "N", "weight carried on the hitch, implement_mass × g"),
        Output("static_front_axle_load", "N", "front-axle load without drawbar pull (Eq. 3.7, P = 0)"),
        Output("static_traction_coefficient", "", "ψ' = F_R / W'_r without drawbar pull: what the slope "
               "alone asks of the rear wheels (Eq. 3.11)"),
    )

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        tractor, hitch, slope = _tractor(values)
        pull = soil_limited_pull(values)
        front, rear = ts.axle_loads(tractor, hitch, pull, slope)
        limit = ts.limit_drawbar_pull(tractor, hitch, slope)
        psi = ts.required_traction_coefficient(tractor, hitch, pull, slope)
        return {"drawbar_pull": pull, "front_load_ratio": front / (front + rear),
                "front_axle_load": front, "rear_axle_load": rear, "limit_drawbar_pull": limit,
                "overturn_margin": 1.0 - pull / limit, "required_traction_coefficient": psi,
                "total_mass": values["tractor_mass"] + values["ballast_mass"],
                "hitch_load": hitch.implement_weight,
                "static_front_axle_load": ts.axle_loads(tractor, hitch, 0.0, slope)[0],
                "static_traction_coefficient": ts.required_traction_coefficient(tractor, hitch, 0.0, slope)}

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        check = DomainCheck(values, n)
        rear = np.asarray(outputs["rear_axle_load"], dtype=float)
        check.require(rear > 0, rear, lambda i: f"rear axle unloaded ({rear[i]:.4g} N)")
        return check.result()

    def figures(self, problem: Problem, x_best: Mapping[str, float]) -> list[LinePlot]:
        """Front-axle share over pull for several slopes, and the stability boundary over slope;
        the optimum highlighted in both, the steering share a reference line."""
        v = {**problem.parameters, **x_best}
        tractor, hitch, slope = _tractor(v)
        best = soil_limited_pull(v)
        share = next((c.lower for c in problem.constraints if c.name == "front_load_ratio"), None)
        pulls = np.linspace(0.0, 1.2 * float(ts.limit_drawbar_pull(tractor, hitch, slope)), 200)
        curves = {}
        for deg in sorted({0.0, 5.0, 10.0, round(float(np.degrees(slope)), 2)}):
            front, rear = ts.axle_loads(tractor, hitch, pulls, np.radians(deg))
            curves[f"slope {deg:g}°"] = Curve(pulls / 1e3, front / (front + rear))
        if share is not None:
            curves[f"steering limit {share:g}"] = Curve(pulls / 1e3, np.full_like(pulls, share), "reference")
        front, rear = ts.axle_loads(tractor, hitch, best, slope)
        curves["optimum"] = Curve([best / 1e3], [float(front / (front + rear))], "highlight")
        slopes = np.radians(np.linspace(-10.0, 25.0, 200))
        degrees = np.degrees(slopes)
        limits = {"overturn limit (front load 0)": ts.limit_drawbar_pull(tractor, hitch, slopes) / 1e3,
                  "soil-limited pull": soil_limited_pull({**v, "slope": slopes}) / 1e3}
        if share is not None:
            limits[f"steering limit (front share {share:g})"] = (
                _pull_at_front_share(tractor, hitch, slopes, share) / 1e3)
        boundary = curves_of(degrees, limits)
        boundary["optimum"] = Curve([float(np.degrees(slope))], [best / 1e3], "highlight")
        return [LinePlot("Front-axle load share vs drawbar pull at the optimum's ballast and hitch, for "
                         "several slopes; the optimum marked.", curves, xlabel="drawbar pull (kN)",
                         ylabel="front-axle load / total", xscale="linear", yscale="linear"),
                LinePlot("Stability boundary over slope at the optimum's ballast and hitch: the pull that "
                         "lifts the front, the pull that leaves the steering share, and the pull the soil "
                         "carries.", boundary, xlabel="slope (°)", ylabel="drawbar pull (kN)",
                         xscale="linear", yscale="linear")]


def _pull_at_front_share(tractor: ts.Tractor, hitch: ts.Hitch, slope: Any, share: float) -> Any:
    """The pull at which the front-axle share falls to ``share`` (front load linear in the pull)."""
    f0, r0 = ts.axle_loads(tractor, hitch, 0.0, slope)
    f1, _ = ts.axle_loads(tractor, hitch, 1.0, slope)
    return (f0 - share * (f0 + r0)) / (f0 - f1)
