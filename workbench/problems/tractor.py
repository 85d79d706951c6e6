"""A 4WD (or 2WD) tractor pulling a drawbar load on soft soil.

Each axle's tyres run the Brixius WES model at that axle's load: Eq. 3.40, 3.42
with the mobility number of Brixius (1987, ASAE 87-1622),
``B_n = (CI b d / W)(1 + 5 δ/h)/(1 + 3 b/d)`` (corrected from the book's
printed form), and Brixius's motion resistance. The axle loads come from the
CoG position with the drawbar load transfer (Eq. 3.3, 3.5, 3.7), and the
drawbar pull from the steady force balance (Eq. 3.2, a = 0) with the
aerodynamic resistance (Eq. 3.22). Because the load transfer depends on the
drawbar pull, which depends on the loads, the two are solved together by a
fixed number of fixed-point sweeps (a contraction: the pull changes by well
under 1 N per N of load moved).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from workbench.models import backend as B
from workbench.models import traction, vehicle
from workbench.problems.base import (
    COUNT,
    NON_NEGATIVE,
    POSITIVE,
    REAL,
    SLIP,
    SLOPE,
    STEERING_LOAD_LIMIT,
    DomainCheck,
    Family,
    Output,
    Parameter,
)

DRIVES = ("4wd", "2wd")
FIXED_POINT_SWEEPS = 8
AXLE_TYRE = ("width", "diameter", "section_height", "deflection")


def _axle(values: Mapping[str, Any], axle: str, load: Any, slip: Any) -> dict[str, Any]:
    """Brixius traction of one axle's tyres carrying ``load`` (N) between them."""
    per_tyre = load / values["tyres_per_axle"]
    return traction.wes_traction("brixius", per_tyre, slip,
                                 *(values[f"{axle}_{k}"] for k in AXLE_TYRE), values["cone_index"])


class Tractor(Family):
    name = "tractor_4wd"
    description = "Tractor drawbar pull vs slip: Brixius tyres at axle loads from the CoG, load transfer"
    equations = "Eq. 3.2, 3.3, 3.5, 3.7, 3.22, 3.40, 3.42 (Brixius B_n corrected); Brixius (1987)"
    parameters = (
        Parameter("mass", 3500.0, "kg", "tractor mass including ballast", domain=POSITIVE),
        Parameter("wheelbase", 2.2, "m", "wheelbase L (C_l in Eq. 3.3)", domain=POSITIVE),
        Parameter("cog_to_front", 1.2, "m", "horizontal distance a from the CoG to the front axle",
                  domain=REAL),
        Parameter("cog_height", 0.8, "m", "CoG height above the ground", domain=POSITIVE),
        Parameter("drawbar_height", 0.45, "m", "drawbar hitch height above the ground", domain=NON_NEGATIVE),
        Parameter("slope", 0.0, "rad", "ground slope α, positive uphill", domain=SLOPE),
        Parameter("slip", 0.12, "", "slip of the driven wheels (fraction)", domain=SLIP),
        Parameter("tyres_per_axle", 2.0, "", "number of tyres on each axle", domain=COUNT),
        Parameter("front_width", 0.28, "m", "front tyre section width", domain=POSITIVE),
        Parameter("front_diameter", 1.0, "m", "front tyre overall diameter", domain=POSITIVE),
        Parameter("front_section_height", 0.2, "m", "front tyre section height", domain=POSITIVE),
        Parameter("front_deflection", 0.03, "m", "front tyre deflection", domain=POSITIVE),
        Parameter("rear_width", 0.42, "m", "rear tyre section width", domain=POSITIVE),
        Parameter("rear_diameter", 1.5, "m", "rear tyre overall diameter", domain=POSITIVE),
        Parameter("rear_section_height", 0.32, "m", "rear tyre section height", domain=POSITIVE),
        Parameter("rear_deflection", 0.045, "m", "rear tyre deflection", domain=POSITIVE),
        Parameter("cone_index", 1000e3, "Pa", "soil cone index CI", domain=POSITIVE),
        Parameter("speed", 2.0, "m/s", "forward speed (aerodynamic resistance, Eq. 3.22)",
                  domain=NON_NEGATIVE),
        Parameter("drag_coefficient", 1.17, "", "aerodynamic drag coefficient C_d", domain=NON_NEGATIVE),
        Parameter("frontal_area", 4.0, "m^2", "frontal area A_f", domain=NON_NEGATIVE),
        Parameter("drive", "4wd", "", "driven axles: both (4wd) or rear only (2wd, front towed)", DRIVES),
    )
    outputs = (
        Output("drawbar_pull", "N", "net drawbar pull F_d at steady speed (Eq. 3.2, a = 0)"),
        Output("tractive_efficiency", "", "F_d (1 - s) / Σ gross traction: drawbar over axle power"),
        Output("drawbar_pull_coefficient", "", "F_d / (m g)"),
        Output("front_axle_load", "N", "front axle load W_f with load transfer"),
        Output("rear_axle_load", "N", "rear axle load W_r with load transfer"),
        Output("front_load_fraction", "", "W_f / (W_f + W_r)", limit=STEERING_LOAD_LIMIT),
        Output("front_net_traction_coefficient", "", "NT/W of the front tyres"),
        Output("rear_net_traction_coefficient", "", "NT/W of the rear tyres"),
        Output("gross_traction", "N", "sum of the driven axles' gross traction"),
        Output("aerodynamic_resistance", "N", "Eq. 3.22"),
    )

    def balance(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Axle loads, per-axle traction and drawbar pull after the fixed-point sweeps."""
        weight = values["mass"] * vehicle.GRAVITY
        slip, slope = values["slip"], values["slope"]
        front_slip = slip if values["drive"] == "4wd" else 0.0 * slip
        aero = vehicle.aerodynamic_resistance(values["speed"], values["drag_coefficient"],
                                              values["frontal_area"])
        pull = 0.0 * slip
        for _ in range(FIXED_POINT_SWEEPS):
            wf, wr = vehicle.axle_loads(weight, values["cog_to_front"], values["wheelbase"],
                                        values["cog_height"], slope, pull, values["drawbar_height"])
            front, rear = _axle(values, "front", wf, front_slip), _axle(values, "rear", wr, slip)
            gross = rear["gross_traction_coefficient"] * wr
            if values["drive"] == "4wd":
                gross = gross + front["gross_traction_coefficient"] * wf
            resist = front["motion_resistance_coefficient"] * wf
            # towed (2wd) front wheels: no thrust, motion resistance 1/B_n + 0.04 at zero slip
            resist = resist + rear["motion_resistance_coefficient"] * wr
            # Eq. 3.2 at a = 0 solved for the drawbar pull
            pull = gross - resist - aero - weight * B.sin(slope)
        return {"weight": weight, "front_load": wf, "rear_load": wr, "front": front, "rear": rear,
                "gross": gross, "pull": pull, "aero": aero}

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        s = self.balance(values)
        return {
            "drawbar_pull": s["pull"],
            "tractive_efficiency": traction.tractive_efficiency(s["gross"], s["pull"], values["slip"]),
            "drawbar_pull_coefficient": s["pull"] / s["weight"],
            "front_axle_load": s["front_load"],
            "rear_axle_load": s["rear_load"],
            "front_load_fraction": s["front_load"] / (s["front_load"] + s["rear_load"]),
            "front_net_traction_coefficient": s["front"]["net_traction_coefficient"],
            "rear_net_traction_coefficient": s["rear"]["net_traction_coefficient"],
            "gross_traction": s["gross"],
            "aerodynamic_resistance": s["aero"],
        }

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        check = DomainCheck(values, n)
        low = np.minimum(outputs["front_axle_load"], outputs["rear_axle_load"])
        with np.errstate(invalid="ignore"):
            check.require(low > 0, low, "an axle is unloaded: the tractor tips over (Eq. 3.7) or the "
                                        "CoG is outside the wheelbase")
        return check.result()
