"""Largest safe speed of a tractor over an obstacle on a side slope (energy method, Eq. 3.126–3.146).

The uphill wheel climbs an obstacle (``workbench.models.overturn``); when it leaves the
obstacle the tractor carries a roll kinetic energy about the downhill contact line. It
overturns when that energy exceeds the potential-energy barrier to the tip position
(Eq. 3.146). The safety margin ``1 - KE / ΔPE`` is the constraint and the speed the
variable, so the optimum is the fastest speed that keeps the stated margin.

For a triangle the wheel leaves at the crest at any speed, so the margin is a closed form
in the speed (NumPy and CasADi: IPOPT gets exact derivatives). For a smooth bump the point
of separation depends on the speed and is found on a grid (NumPy only: gradient solvers use
finite differences).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from workbench.figures import Curve, LinePlot
from workbench.models import backend as bk
from workbench.models import overturn as ov
from workbench.problems.base import POSITIVE, SLOPE, DomainCheck, Family, Output, Parameter, Problem

BUMP_NODES = 501  # grid of the bump's separation search (critical speed converged to ~1e-5)


def _body(values: Mapping[str, Any]) -> ov.RollBody:
    return ov.RollBody(mass=values["mass"], track=values["track"], cog_height=values["cog_height"],
                       roll_inertia=values["roll_inertia"])


def _obstacle(values: Mapping[str, Any]) -> ov.Obstacle:
    make = {"bump": ov.Obstacle.bump, "triangle": ov.Obstacle.triangle}[str(values["obstacle"])]
    return make(float(values["obstacle_height"]), float(values["obstacle_length"]))


def energy_margin(values: Mapping[str, Any]) -> Any:
    """``1 - KE / ΔPE`` where the uphill wheel leaves the obstacle (> 0: the tractor rolls back)."""
    body, slope, speed = _body(values), values["slope"], values["speed"]
    if str(values["obstacle"]) == "triangle":  # leaves at the crest at any speed: KE ∝ V², Eq. 3.146
        height = values["obstacle_height"]
        critical = ov.edge_critical_speed(body, slope, height, 2.0 * height / values["obstacle_length"])
        return 1.0 - (speed / critical) ** 2
    if bk.is_symbolic(speed):
        raise NotImplementedError("the bump's separation point is found on a grid (NumPy only); "
                         "use a triangle obstacle for exact derivatives")
    onset = ov.overturn_onset(body, _obstacle(values), slope, np.atleast_1d(speed), nodes=BUMP_NODES)
    margin = 1.0 - onset.kinetic / onset.barrier
    return np.where(np.isnan(onset.position), 1.0, margin)  # the wheel never leaves: no roll energy


class TractorOverturn(Family):
    name = "tractor_overturn"
    description = "Tractor on a side slope over an obstacle: energy-method overturn margin and safe speed"
    equations = "Eq. 3.126–3.146 (roll kinematics and energy, corrected), Eq. 2.6–2.8 (obstacles)"
    parameters = (
        Parameter("mass", 3000.0, "kg", "tractor mass m", domain=POSITIVE),
        Parameter("track", 1.6, "m", "track width T (the book's W)", domain=POSITIVE),
        Parameter("cog_height", 0.9, "m", "CoG height above the ground h (the book's d)", domain=POSITIVE),
        Parameter("roll_inertia", 1500.0, "kg*m^2", "roll moment of inertia about the CoG, I_xx",
                  domain=POSITIVE),
        Parameter("slope", 0.1745329251994330, "rad", "side slope θ", domain=SLOPE),
        Parameter("obstacle", "triangle", "", "obstacle shape under the uphill wheel", ("triangle", "bump")),
        Parameter("obstacle_height", 0.2, "m", "obstacle height", domain=POSITIVE),
        Parameter("obstacle_length", 0.8, "m", "obstacle length along the travel", domain=POSITIVE),
        Parameter("speed", 2.0, "m/s", "forward speed over the obstacle", domain=POSITIVE),
    )
    outputs = (
        Output("speed", "m/s", "forward speed over the obstacle"),
        Output("energy_margin", "", "1 - roll kinetic energy / potential barrier where the wheel leaves "
               "the obstacle (> 0: no overturn)"),
        Output("static_tip_slope", "rad", "side slope at which the tractor tips at rest"),
    )

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        return {"speed": values["speed"], "energy_margin": energy_margin(values),
                "static_tip_slope": ov.static_tip_slope(_body(values))}

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        check = DomainCheck(values, n)
        slope = np.asarray(values["slope"], dtype=float)
        tip = np.asarray(outputs["static_tip_slope"], dtype=float)
        check.require(slope < tip, slope - tip,
                      lambda i: f"the side slope exceeds the static tip slope {np.degrees(tip[i]):.3g}°")
        return check.result()

    def figures(self, problem: Problem, x_best: Mapping[str, float]) -> list[LinePlot]:
        """The energy margin over speed for several side slopes, the optimum highlighted."""
        v = {**problem.parameters, **x_best}
        speeds = np.linspace(0.05, 2.0 * v["speed"], 200)
        curves = {}
        for deg in sorted({0.0, 10.0, 20.0, round(float(np.degrees(v["slope"])), 2)}):
            margin = energy_margin({**v, "slope": np.radians(deg), "speed": speeds})
            curves[f"side slope {deg:g}°"] = Curve(speeds, np.asarray(margin, dtype=float))
        best = float(np.asarray(energy_margin(v), dtype=float).ravel()[0])
        curves["optimum"] = Curve([v["speed"]], [best], "highlight")
        return [LinePlot("Overturn energy margin 1 − KE/ΔPE vs speed over the obstacle for several side "
                         "slopes (below 0 the tractor overturns); the optimum marked.",
                         curves, xlabel="speed (m/s)", ylabel="energy margin (1)", xscale="linear",
                         yscale="linear")]
