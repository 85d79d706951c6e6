"""Single-tyre traction by the WES (cone-index) approach.

Book Sec. 3.1.2–3.1.3: mobility numbers (Eq. 3.33, 3.37, 3.40; the Brixius
wheel numeric ``B_n = (CI b d / W)(1 + 5 δ/h)/(1 + 3 b/d)`` of Brixius 1987,
ASAE 87-1622, corrected from the book's printed form), thrust coefficients
(Eq. 3.42), the motion-resistance relation of each model (Eq. 3.33, 3.38,
Brixius 1987), net traction and tractive efficiency; the Taghavifar–Mardani
rolling-resistance regression (Eq. 3.35) is reported alongside.
``workbench.models.traction`` holds the math.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from workbench.models import rolling_resistance as rr
from workbench.models import traction
from workbench.problems.base import NON_NEGATIVE, POSITIVE, SLIP, DomainCheck, Family, Output, Parameter

TYRE_PARAMETERS = ("tyre_width", "tyre_diameter", "section_height", "deflection")


class WesTraction(Family):
    name = "wes_traction"
    description = "One tyre on soft soil by the WES cone-index approach: traction, resistance, efficiency"
    equations = ("Eq. 3.33, 3.35, 3.37, 3.38, 3.40 (Brixius B_n corrected), 3.41, 3.42; "
                 "Brixius (1987) motion resistance")
    parameters = (
        Parameter("wheel_load", 3500.0, "N", "vertical wheel load W", domain=POSITIVE),
        Parameter("slip", 0.15, "", "longitudinal slip s (fraction), Eq. 3.48", domain=SLIP),
        Parameter("tyre_width", 0.22, "m", "tyre section width b", domain=POSITIVE),
        Parameter("tyre_diameter", 0.82, "m", "overall unloaded tyre diameter d", domain=POSITIVE),
        Parameter("section_height", 0.143, "m", "tyre section height h", domain=POSITIVE),
        Parameter("deflection", 0.02, "m", "tyre deflection δ under load", domain=POSITIVE),
        Parameter("cone_index", 600e3, "Pa", "soil cone index CI", domain=POSITIVE),
        Parameter("inflation_pressure", 131e3, "Pa",
                  "tyre inflation pressure P (used by the Eq. 3.35 regression only)", domain=POSITIVE),
        Parameter("speed", 0.5, "m/s", "forward speed V (used by the Eq. 3.35 regression only)",
                  domain=NON_NEGATIVE),
        Parameter("model", "brixius", "", "thrust model of Eq. 3.42 with its motion resistance",
                  traction.THRUST_MODELS),
    )
    outputs = (
        Output("net_traction_coefficient", "", "NT/W = GT/W - MR/W (drawbar pull coefficient)"),
        Output("gross_traction_coefficient", "", "GT/W, thrust coefficient μ of Eq. 3.42"),
        Output("motion_resistance_coefficient", "", "MR/W of the chosen model"),
        Output("drawbar_pull", "N", "net traction NT = (NT/W) W"),
        Output("gross_traction", "N", "gross traction GT = μ W"),
        Output("motion_resistance", "N", "motion resistance MR = (MR/W) W"),
        Output("tractive_efficiency", "", "TE = (NT/W)/(GT/W) (1 - s)"),
        Output("mobility_number", "", "B_n (Brixius), c_n (Wismer–Luth) or N_CI (Dwyer)"),
        Output("rolling_resistance_regression", "N",
               "Taghavifar–Mardani soil-bin regression RR(W, P, V), Eq. 3.35"),
        Output("tractive_efficiency_soil_bin", "",
               "TE = (GT - RR)/GT (1 - s) with the soil-bin rolling resistance RR(W, P, V) of Eq. 3.35 "
               "for the motion resistance: the book's Sec. 5.3 tractive power efficiency over load, speed "
               "and slip"),
    )

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        load = values["wheel_load"]
        out = traction.wes_traction(values["model"], load, values["slip"], values["tyre_width"],
                                    values["tyre_diameter"], values["section_height"],
                                    values["deflection"], values["cone_index"])
        gross = out["gross_traction_coefficient"] * load
        rolling = rr.taghavifar_mardani_rolling_resistance(load, values["inflation_pressure"],
                                                           values["speed"])
        return {
            **out,
            "drawbar_pull": out["net_traction_coefficient"] * load,
            "gross_traction": gross,
            "motion_resistance": out["motion_resistance_coefficient"] * load,
            "rolling_resistance_regression": rolling,
            "tractive_efficiency_soil_bin": (gross - rolling) / gross * (1.0 - values["slip"]),
        }

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        check = DomainCheck(values, n)
        ratio = check.array("deflection") / check.array("section_height")
        check.require(ratio < 1, ratio - 1, "deflection must be smaller than the section height")
        gross = outputs["gross_traction_coefficient"]
        with np.errstate(invalid="ignore"):
            check.require(gross > 0, gross,
                          "gross traction coefficient <= 0: the model's mobility number is too low")
        return check.result()
