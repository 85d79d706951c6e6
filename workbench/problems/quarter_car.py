"""Quarter-car ride family: passive suspension on an ISO 8608 random road.

Book Sec. 3.3.1, Eq. 3.85–3.91 (damping matrix corrected, see docs/models.md),
road Eq. 2.59–2.67 and ISO 8608; RMS responses are exact, from one Lyapunov
equation driven by white road velocity (``workbench.models.ride``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from workbench.figures import LinePlot, curves_of
from workbench.models import quarter_car, ride, road
from workbench.models.vehicle import GRAVITY
from workbench.problems.base import (
    POSITIVE,
    RIDE_FREQUENCY_LIMIT,
    STATIC_DEFLECTION_LIMIT,
    TYRE_LOAD_RATIO_LIMIT,
    DomainCheck,
    Family,
    Output,
    Parameter,
    Problem,
)


class QuarterCarRide(Family):
    name = "quarter_car_ride"
    description = "Passive quarter car on an ISO 8608 random road: exact RMS ride responses"
    equations = "Eq. 3.85–3.91 (quarter car), 2.59–2.67 (road PSD), ISO 8608, ISO 2631-1 Wk"
    parameters = (
        Parameter("sprung_mass", 400.0, "kg", "sprung (body) mass per corner, m2 in Eq. 3.85",
                  domain=POSITIVE),
        Parameter("unsprung_mass", 50.0, "kg", "unsprung (wheel) mass, m1 in Eq. 3.85", domain=POSITIVE),
        Parameter("spring_stiffness", 20000.0, "N/m", "suspension spring rate k_s (k2)", domain=POSITIVE),
        Parameter("damping", 1500.0, "N*s/m", "suspension damper rate c_s (c2)", domain=POSITIVE),
        Parameter("tyre_stiffness", 200000.0, "N/m", "tyre vertical stiffness k_t (k1)", domain=POSITIVE),
        Parameter("speed", 20.0, "m/s", "forward speed over the road", domain=POSITIVE),
        Parameter("road_class", "C", "", "ISO 8608 road class", tuple("ABCDEFGH")),
    )
    outputs = (
        Output("accel_rms", "m/s^2", "RMS body acceleration (unweighted)"),
        Output("accel_wk_rms", "m/s^2", "ISO 2631-1 Wk frequency-weighted RMS body acceleration"),
        Output("travel_rms", "m", "RMS suspension travel (deflection)"),
        Output("travel_3sigma", "m", "3 x RMS suspension travel, compared with the rattle space"),
        Output("tyre_load_rms", "N", "RMS dynamic tyre load"),
        Output("tyre_load_ratio", "", "RMS dynamic tyre load / static wheel load",
               limit=TYRE_LOAD_RATIO_LIMIT),
        Output("body_frequency", "Hz", "body-bounce natural frequency, Eq. 3.90", limit=RIDE_FREQUENCY_LIMIT),
        Output("wheel_frequency", "Hz", "wheel-hop natural frequency, Eq. 3.90"),
        Output("static_deflection", "m", "static spring deflection under the sprung weight",
               limit=STATIC_DEFLECTION_LIMIT),
    )

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        ms, mu = values["sprung_mass"], values["unsprung_mass"]
        ks, cs, kt = values["spring_stiffness"], values["damping"], values["tyre_stiffness"]
        psd = road.iso8608_velocity_psd(values["road_class"], values["speed"])
        rms = ride.random_rms(ms, mu, ks, cs, kt, psd)
        static = (ms + mu) * GRAVITY
        w1, w2 = quarter_car.natural_frequencies(ms, mu, ks, kt)
        return {
            **rms,
            "travel_3sigma": 3.0 * rms["travel_rms"],
            "tyre_load_ratio": rms["tyre_load_rms"] / static,
            "body_frequency": w1 / (2 * np.pi),
            "wheel_frequency": w2 / (2 * np.pi),
            "static_deflection": ms * GRAVITY / ks,
        }

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        return DomainCheck(values, n).result()

    def figures(self, problem: Problem, x_best: Mapping[str, float]) -> list[LinePlot]:
        """Body-acceleration transmissibility of the baseline and the optimised design (log-log)."""
        freq = np.logspace(-1, np.log10(50.0), 400)
        curves = {}
        for label, x in (("baseline", problem.baseline()), ("optimised", x_best)):
            if x is None:
                continue
            v = {**problem.parameters, **x}
            h = ride.transmissibility(v["sprung_mass"], v["unsprung_mass"], v["spring_stiffness"],
                                      v["damping"], v["tyre_stiffness"], freq)
            curves[label] = h["accel"]
        return [LinePlot("Body-acceleration transmissibility |a_s / z_r| (1/s²) vs frequency",
                         curves_of(freq, curves), xlabel="frequency (Hz)", ylabel="|a_s / z_r| (1/s²)")]

