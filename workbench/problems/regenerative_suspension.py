"""Regenerative-suspension family: a quarter car whose damper is an electromagnetic harvester.

Book Sec. 3.3.1, Eq. 3.85–3.91 (quarter car, damping matrix corrected, see docs/models.md) and
Ch. 4, Eq. 4.1–4.4 (damper power on random roads), on an ISO 8608 road at several speeds. The
damper is a permanent-magnet motor driven through a ball screw into its coil and a load
resistance (Karnopp 1989; Gupta, Mulcahy & Wang 2006), optionally in parallel with a passive
viscous damper: ``c = c_eq + c_p`` with ``c_eq = (k_e r)² / (η_m (R_c + R_L))``,
``r = 2π / lead`` (``workbench.models.energy``). The motor's rotor inertia, which adds an
inertance ``J r²`` across the suspension, is not modelled: the harvester is an ideal linear damper
as in Zuo & Zhang (2013, J. Vib. Acoust. 135(1) 011002).

Every response is exact from the Lyapunov equations of ``workbench.models.ride`` and
``workbench.models.energy``, solved once at unit road-velocity PSD: on an ISO 8608 road (waviness 2)
the road velocity is white with ``S_v = 4π² G_d(n0) n0² V``, the covariances are linear in
``S_v``, so at speed ``V`` every variance and mean power is ``S_v(V)`` times the unit one and the
worst speed for an RMS response is the fastest.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from workbench.figures import LinePlot, curves_of
from workbench.models import backend as bk
from workbench.models import energy, ride, road
from workbench.models.vehicle import GRAVITY
from workbench.problems import speed_sweep
from workbench.problems.base import (
    NON_NEGATIVE,
    POSITIVE,
    TYRE_LOAD_RATIO_LIMIT,
    Domain,
    Family,
    Output,
    Parameter,
    Problem,
)

EFFICIENCY = Domain(0.0, 1.0, lower_open=True)
"""(0, 1]: a transmission passes some, at most all, of the mechanical power to the rotor."""


#: Speeds (m/s) of the power-against-speed figure: the range of the book's Fig. 4.10.
SWEEP_SPEEDS = np.linspace(5.0, 60.0, 12)


def speed_psds(values: Mapping[str, Any]) -> np.ndarray:
    """One-sided road-velocity PSD ``S_v`` (m²/s² per Hz) at each of the spec's speeds."""
    road_class = str(values["road_class"])
    return np.array([road.iso8608_velocity_psd(road_class, v) for v in speed_sweep.speeds(values)])


class RegenerativeSuspension(Family):
    name = "regenerative_suspension"
    description = ("Quarter car with an electromagnetic (ball-screw motor) regenerative damper on an ISO "
                   "8608 road at several speeds: harvested power against comfort, travel and road holding")
    equations = ("Eq. 3.85–3.91 (quarter car), Eq. 4.1–4.4 (damper power), ISO 8608, ISO 2631-1 Wk; "
                 "c_eq = (k_e r)²/(η_m (R_c + R_L)) (Karnopp 1989; Gupta et al. 2006)")
    parameters = (
        Parameter("sprung_mass", 400.0, "kg", "sprung (body) mass per corner, m2 in Eq. 3.85",
                  domain=POSITIVE),
        Parameter("unsprung_mass", 50.0, "kg", "unsprung (wheel) mass, m1 in Eq. 3.85", domain=POSITIVE),
        Parameter("spring_stiffness", 20000.0, "N/m", "suspension spring rate k_s (k2)", domain=POSITIVE),
        Parameter("tyre_stiffness", 200000.0, "N/m", "tyre vertical stiffness k_t (k1)", domain=POSITIVE),
        Parameter("motor_constant", 0.0603, "N*m/A",
                  "motor torque (= back-emf) constant k_e, N·m/A = V·s/rad", domain=POSITIVE),
        Parameter("screw_lead", 0.01, "m", "ball-screw lead (travel per rotor turn); ratio r = 2π/lead. "
                  "A rack of pinion radius ρ and step-up gear G is the lead 2πρ/G", domain=POSITIVE),
        Parameter("coil_resistance", 1.16, "ohm", "motor terminal (coil) resistance R_c", domain=POSITIVE),
        Parameter("load_resistance", 2.0, "ohm", "electrical load resistance R_L (the harvesting circuit)",
                  domain=POSITIVE),
        Parameter("mechanical_efficiency", 0.9, "", "ball-screw efficiency η_m: the rotor receives η_m "
                  "of the mechanical power", domain=EFFICIENCY),
        Parameter("passive_damping", 0.0, "N*s/m", "viscous damper c_p in parallel with the harvester",
                  domain=NON_NEGATIVE),
        Parameter("road_class", "C", "", "ISO 8608 road class", tuple("ABCDEFGH")),
        *speed_sweep.PARAMETERS,
    )
    outputs = (
        Output("load_power", "W", "electrical power into the load R_L, speed-weighted mean"),
        Output("load_power_worst", "W", "smallest load power over the speeds (the slowest: power ∝ V)"),
        Output("load_power_best", "W", "largest load power over the speeds (the fastest)"),
        Output("absorbed_power", "W", "mechanical power into the harvester c_eq E[v²], speed-weighted mean"),
        Output("suspension_power", "W", "power dissipated by harvester and passive damper "
               "(c_eq + c_p) E[v²], speed-weighted mean; = k_t S_v / 4 for every suspension "
               "(Zuo & Zhang 2013)"),
        Output("coil_loss", "W", "heat in the coil R_c E[i²], speed-weighted mean"),
        Output("transmission_loss", "W", "ball-screw loss (1 − η_m) c_eq E[v²], speed-weighted mean"),
        Output("electrical_efficiency", "", "share of the rotor's power delivered to the load, "
               "R_L / (R_c + R_L)"),
        Output("harvest_ratio", "", "load power / suspension power: the share of the road's input harvested"),
        Output("equivalent_damping", "N*s/m", "harvester damping c_eq = (k_e r)² / (η_m (R_c + R_L))"),
        Output("total_damping", "N*s/m", "suspension damping c_eq + c_p"),
        Output("accel_wk_rms_worst", "m/s^2", "ISO 2631-1 Wk-weighted RMS body acceleration at the "
               "fastest speed"),
        Output("travel_3sigma_worst", "m", "3 x RMS suspension travel at the fastest speed"),
        Output("tyre_load_ratio_worst", "", "RMS dynamic tyre load / static wheel load at the fastest speed",
               limit=TYRE_LOAD_RATIO_LIMIT),
        Output("rotor_speed_3sigma_worst", "rad/s", "3 x RMS rotor speed r σ_v at the fastest speed"),
        Output("current_rms_worst", "A", "RMS coil current k_e r σ_v / (R_c + R_L) at the fastest speed"),
    )

    def validate(self, parameters: Mapping[str, Any], variables: Sequence[str]) -> None:
        speed_sweep.check(parameters, variables)

    def _inside(self, values: Mapping[str, Any]) -> tuple[dict[str, Any], Any]:
        """``values`` with NumPy entries outside their declared domain replaced by the parameter's
        default (the energy model refuses them), and the mask of the points left as they were
        (``True`` when all are). :meth:`Problem.evaluate` reports those points outside with a reason."""
        safe, kept = dict(values), True
        for p in self.parameters:
            v = values[p.name]
            if p.choices or p.parse is not None or bk.is_symbolic(v):
                continue
            inside = p.domain.contains(v)
            if not np.all(inside):
                safe[p.name], kept = np.where(inside, v, p.default), kept & inside
        return safe, kept

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        v, kept = self._inside(values)
        ms, mu, ks, kt = v["sprung_mass"], v["unsprung_mass"], v["spring_stiffness"], v["tyre_stiffness"]
        k_e, eta = v["motor_constant"], v["mechanical_efficiency"]
        r_c, r_l = v["coil_resistance"], v["load_resistance"]
        ratio = energy.ball_screw_ratio(v["screw_lead"])
        c_eq = energy.regenerative_damping(k_e, ratio, r_c, r_l, eta)
        c = c_eq + v["passive_damping"]
        # unit road-velocity PSD: every variance and mean power below is linear in S_v
        rms = ride.random_rms(ms, mu, ks, c, kt, 1.0)
        v2 = energy.damper_velocity_variance(ms, mu, ks, c, kt, 1.0)
        power = energy.regenerative_powers(k_e, ratio, r_c, r_l, v2, eta)
        psd = speed_psds(v)
        mean = float(np.dot(speed_sweep.weights(v), psd))
        top = float(psd.max())
        out = {
            "load_power": mean * power["load"],
            "load_power_worst": float(psd.min()) * power["load"],
            "load_power_best": top * power["load"],
            "absorbed_power": mean * power["absorbed"],
            "suspension_power": mean * c * v2,
            "coil_loss": mean * power["coil"],
            "transmission_loss": mean * power["transmission"],
            "electrical_efficiency": r_l / (r_c + r_l),
            "harvest_ratio": power["load"] / (c * v2),
            "equivalent_damping": c_eq,
            "total_damping": c,
            "accel_wk_rms_worst": np.sqrt(top) * rms["accel_wk_rms"],
            "travel_3sigma_worst": 3.0 * np.sqrt(top) * rms["travel_rms"],
            "tyre_load_ratio_worst": np.sqrt(top) * rms["tyre_load_rms"] / ((ms + mu) * GRAVITY),
            "rotor_speed_3sigma_worst": 3.0 * ratio * bk.sqrt(top * v2),
            "current_rms_worst": k_e * ratio * bk.sqrt(top * v2) / (r_c + r_l),
        }
        if kept is not True:
            out = {k: np.where(kept, x, np.nan) for k, x in out.items()}
        return out

    def figures(self, problem: Problem, x_best: Mapping[str, float]) -> list[LinePlot]:
        """Mean load power against the load resistance, the rest of each design held (baseline and
        optimised); with a passive damper ``c_p > 0`` its peak is at
        ``R_L* = √(R_c (R_c + (k_e r)²/(η_m c_p)))``."""
        grid = float({**problem.parameters, **x_best}["coil_resistance"]) * np.logspace(-1, 2, 200)
        curves = {}
        for label, x in (("baseline", problem.baseline()), ("optimised", x_best)):
            if x is not None:
                values = {**problem.parameters, **x, "load_resistance": grid}
                curves[label] = self.model(values)["load_power"]
        return [LinePlot("Mean harvested power into the load against the load resistance R_L",
                         curves_of(grid, curves), xlabel="load resistance (Ω)", ylabel="load power (W)",
                         xscale="log", yscale="linear"),
                self.power_against_speed(problem, x_best)]

    def power_against_speed(self, problem: Problem, x_best: Mapping[str, float]) -> LinePlot:
        """The suspension's and the load's mean power over 5–60 m/s on the spec's road class (the sweep
        of the book's Fig. 4.10), baseline and optimised: both are linear in ``S_v ∝ V``, so each design's
        unit-PSD powers scale by ``S_v(V)``."""
        speeds = SWEEP_SPEEDS
        road_class = str(problem.parameters["road_class"])
        scale = np.array([road.iso8608_velocity_psd(road_class, v) for v in speeds])
        curves = {}
        for label, x in (("baseline", problem.baseline()), ("optimised", x_best)):
            if x is not None:
                values = {**problem.parameters, **x}
                out = self.model(values)
                mean = float(np.dot(speed_sweep.weights(values), speed_psds(values)))
                curves[f"{label}: suspension (dampers)"] = scale * float(out["suspension_power"]) / mean
                curves[f"{label}: load (harvested)"] = scale * float(out["load_power"]) / mean
        return LinePlot(f"Mean power dissipated in the suspension and delivered to the load against speed, "
                        f"ISO 8608 class {road_class} (the sweep of the book's Fig. 4.10)",
                        curves_of(speeds, curves), xlabel="speed (m/s)", ylabel="mean power (W)",
                        xscale="linear", yscale="linear")
