"""Terramechanics families: the Wong–Reece rigid wheel and Mohr–Coulomb soil thrust.

``rigid_wheel``: a rigid wheel on a catalogue soil at a given vertical load and
slip (book Sec. 3.2, Eq. 3.45–3.64; sinkage solved from Fz = W). ``soil_thrust``:
the maximum thrust ``A c + W tan(phi)`` of a uniform contact (Eq. 1.7–1.8) on
level ground or a slope, with the tractor stability height of Ch. 6 problem 4.
See docs/terramechanics.md.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from workbench.figures import Curve, Figure, LinePlot, series_style
from workbench.models import backend as bk
from workbench.models import soils, terrain, wheel
from workbench.models.vehicle import GRAVITY
from workbench.problems.base import (
    FRICTION_ANGLE,
    NON_NEGATIVE,
    OPEN_FRACTION,
    POSITIVE,
    SLOPE,
    DomainCheck,
    Family,
    Output,
    Parameter,
    Problem,
)
from workbench.problems.design_space import design_space_contours, shown_as


class RigidWheel(Family):
    name = "rigid_wheel"
    description = ("Rigid wheel on deformable soil (Wong–Reece) at a given vertical load and "
                   "slip: sinkage, drawbar pull, torque, tractive efficiency")
    equations = ("Eq. 3.45–3.64 (Wong–Reece rigid wheel), 3.58 (Bekker), 3.52–3.53 "
                 "(Janosi–Hanamoto, Mohr–Coulomb), 3.48 (slip)")
    parameters = (
        Parameter("soil", "dry_sand", "", "catalogue soil (Wong, Table 2.1)", tuple(soils.SOILS)),
        Parameter("radius", 0.4, "m", "wheel radius r", domain=POSITIVE),
        Parameter("width", 0.3, "m", "wheel width b (the b of Bekker's k_c / b)", domain=POSITIVE),
        Parameter("load", 3000.0, "N", "vertical load W carried by the wheel", domain=POSITIVE),
        Parameter("slip", 0.15, "", "longitudinal slip s = 1 - V / (r omega), Eq. 3.48",
                  domain=OPEN_FRACTION),
        Parameter("shear_modulus", soils.DEFAULT_SHEAR_MODULUS, "m",
                  "Janosi–Hanamoto shear deformation modulus K", domain=POSITIVE),
        Parameter("a0", 0.4, "", "theta_m = (a0 + a1 s) theta_f: constant part", domain=NON_NEGATIVE),
        Parameter("a1", 0.15, "", "theta_m = (a0 + a1 s) theta_f: slip part", domain=NON_NEGATIVE),
        Parameter("c3", 0.0, "", "exit angle theta_r = c3 theta_f", domain=NON_NEGATIVE),
    )
    outputs = (
        Output("drawbar_pull", "N", "net traction DP = thrust - compaction resistance, Eq. 3.62"),
        Output("torque", "N*m", "driving torque T = r² b ∫ tau"),
        Output("sinkage", "m", "sinkage z at which Fz = W, Eq. 3.64"),
        Output("tractive_efficiency", "", "DP r (1 - s) / T: drawbar power / input power"),
        Output("motion_resistance", "N", "compaction resistance r b ∫ sigma sin, Eq. 3.62"),
        Output("gross_thrust", "N", "shear thrust r b ∫ tau cos, Eq. 3.62"),
        Output("traction_coefficient", "", "DP / W"),
        Output("entry_angle", "rad", "theta_f = arccos(1 - z / r)"),
        Output("exit_angle", "rad", "theta_r = c3 theta_f"),
        Output("max_stress_angle", "rad", "theta_m = (a0 + a1 s) theta_f"),
    )

    @staticmethod
    def _soil(values: Mapping[str, Any]) -> wheel.WongReece:
        s = soils.SOILS[values["soil"]]
        return wheel.WongReece.bekker(values["width"], s.k_c, s.k_phi, s.n, s.c, s.phi,
                                      values["shear_modulus"], a0=values["a0"],
                                      a1=values["a1"], c3=values["c3"])

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        soil = self._soil(values)
        r, b, s, load = values["radius"], values["width"], values["slip"], values["load"]
        z = wheel.sinkage(load, s, r, b, soil)
        out = wheel.forces(z, s, r, b, soil)
        return {
            "drawbar_pull": out["drawbar_pull"],
            "torque": out["torque"],
            "sinkage": z,
            "tractive_efficiency": wheel.tractive_efficiency(out["drawbar_pull"], out["torque"],
                                                             s, r),
            "motion_resistance": out["motion_resistance"],
            "gross_thrust": out["gross_thrust"],
            "traction_coefficient": out["drawbar_pull"] / load,
            "entry_angle": out["entry_angle"],
            "exit_angle": out["exit_angle"],
            "max_stress_angle": out["max_stress_angle"],
        }

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        check = DomainCheck(values, n)
        s = check.array("slip")
        # the load must fit below the largest sinkage the model accepts
        with np.errstate(all="ignore"):
            cap = np.broadcast_to(wheel.load_capacity(s, values["radius"], values["width"],
                                                      self._soil(values)), (n,))
        load = check.array("load")
        check.require(load < cap, load / cap - 1.0,
                      lambda i: f"no sinkage below {wheel.MAX_SINKAGE_RATIO:g} r carries load "
                                f"{load[i]:g} N (capacity {cap[i]:.4g} N): the wheel sinks to its axle")
        return check.result()

    def figures(self, problem: Problem, x_best: Mapping[str, float]) -> list[Figure]:
        """Tractive efficiency and the forces over slip at the design ``x_best`` (and the baseline's,
        when the spec has one), each design's own slip marked; then the objective over the plane of
        pairs of decision variables (:func:`design_space_contours`)."""
        if not x_best:
            return []
        designs = {"optimum": dict(x_best)}
        if (baseline := problem.baseline()) is not None:
            designs["baseline"] = baseline
        slips = np.linspace(SLIP_CURVE[0], max(SLIP_CURVE[1], _upper(problem, "slip")), SLIP_POINTS)
        curves, own = self.slip_sweep(problem, designs, slips)
        percent = 100 * slips
        colors = {f"{name} design": series_style(name).color for name in designs}
        efficiency = {f"{name} design": Curve(percent, 100 * np.where(out["drawbar_pull"] > 0,
                                                                      out["tractive_efficiency"], np.nan))
                      for name, out in curves.items()}
        efficiency |= {name: Curve([100 * out["slip"]], [100 * out["tractive_efficiency"]], "highlight")
                       for name, out in own.items()}
        forces = {f"{label}, optimum design": Curve(percent, curves["optimum"][key] / 1e3)
                  for key, label in _FORCES.items()}
        if "baseline" in curves:
            forces["drawbar pull, baseline design"] = Curve(percent, curves["baseline"]["drawbar_pull"] / 1e3)
        limits = [limit for c in problem.constraints if c.name == "drawbar_pull"
                  for limit in (c.lower, c.upper, c.equal) if limit is not None]
        forces |= {f"drawbar pull limit {limit / 1e3:g} kN": Curve(percent[[0, -1]], [limit / 1e3] * 2,
                                                                  "reference") for limit in limits}
        forces |= {name: Curve([100 * out["slip"]], [out["drawbar_pull"] / 1e3], "highlight")
                   for name, out in own.items()}
        force_colors = {f"drawbar pull, {name} design": colors[f"{name} design"] for name in designs}
        loads = " and ".join(f"the {name}'s load {out['load'] / 1e3:.4g} kN (its slip "
                             f"{100 * out['slip']:.3g} % marked)" for name, out in own.items())
        baseline_pull = ", and the baseline's drawbar pull" if "baseline" in own else ""
        return [
            LinePlot(f"Tractive efficiency DP r (1 - s) / T over slip at {loads}; drawn where the drawbar "
                     "pull is positive (below, the wheel does not pull and the efficiency is negative). "
                     "Wong–Reece model, Eq. 3.45–3.64.", efficiency, xlabel="slip s (%)",
                     ylabel="tractive efficiency (%)", xscale="linear", yscale="linear", colors=colors),
            LinePlot("Drawbar pull = gross thrust - motion resistance (Eq. 3.62) over slip at the optimum's "
                     f"load{baseline_pull}; each design's slip marked.", forces, xlabel="slip s (%)",
                     ylabel="force (kN)", xscale="linear", yscale="linear", colors=force_colors),
            *design_space_contours(problem, x_best, shown=_SHOWN),
        ]

    def slip_sweep(self, problem: Problem, designs: Mapping[str, Mapping[str, float]], slips: np.ndarray
                   ) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, dict[str, float]]]:
        """The model over ``slips`` at each design's other values, and at each design's own slip, in one
        NumPy batch.

        Parameters
        ----------
        problem
            The problem whose fixed parameters hold; ``slip`` may be one of them or a variable.
        designs
            Name to decision-variable values (SI).
        slips
            ``(m,)`` slips in ``(0, 1)``.

        Returns
        -------
        curves, at
            Design to output to its ``(m,)`` values over ``slips``; design to output to its value at
            the design's own slip. Both also hold ``"load"`` and ``"slip"``; NaN outside the model's
            domain (:meth:`domain`).
        """
        m, k = len(slips), len(designs)
        points = [{**problem.parameters, **d} for d in designs.values()]
        n = k * (m + 1)  # each design's curve, then every design at its own slip
        values: dict[str, Any] = dict(problem.parameters)
        for name in {*problem.variable_names, "load", "slip"}:
            at = np.array([float(p[name]) for p in points])
            values[name] = np.r_[np.tile(slips, k) if name == "slip" else np.repeat(at, m), at]
        with np.errstate(all="ignore"):
            out = {key: np.broadcast_to(np.asarray(v, dtype=float), (n,))
                   for key, v in self.model(values).items()}
        outside = self.domain(values, n, out)[0] > 0
        out = {key: np.where(outside, np.nan, v) for key, v in out.items()} | {
            "load": values["load"], "slip": values["slip"]}
        curves = {name: {key: v[i * m:(i + 1) * m] for key, v in out.items()}
                  for i, name in enumerate(designs)}
        at = {name: {key: float(v[k * m + i]) for key, v in out.items()} for i, name in enumerate(designs)}
        return curves, at


_FORCES = {"drawbar_pull": "drawbar pull", "gross_thrust": "gross thrust",
           "motion_resistance": "motion resistance"}
SLIP_CURVE = (0.01, 0.7)
"""Slip range of the efficiency and force curves (widened to the slip variable's upper bound)."""
SLIP_POINTS = 277
"""Slip points of the curves: a step of 0.25 % over 1–70 %."""
_SHOWN = {"slip": (100.0, "%"), "tractive_efficiency": (100.0, "%"), "sinkage": (100.0, "cm"),
          "shear_modulus": (100.0, "cm")}
"""Quantities a figure shows in other units than SI: name to (factor, unit)."""


def _shown(name: str, unit: str) -> tuple[float, str]:
    """(factor, unit) a figure shows the quantity ``name`` of SI unit ``unit`` in."""
    return shown_as(name, unit, _SHOWN)


def _upper(problem: Problem, name: str) -> float:
    """The upper bound of decision variable ``name``, or -inf when it is not one."""
    return next((v.upper for v in problem.variables if v.name == name), -np.inf)


def _words(name: str) -> str:
    return name.replace("_", " ")


class SoilThrust(Family):
    name = "soil_thrust"
    description = ("Maximum thrust of a uniform contact, H = A c + W tan(phi), on level ground or "
                   "a slope; traction coefficient and tractor stability hitch height")
    equations = "Eq. 1.7–1.8 (Mohr–Coulomb maximum thrust), 3.7–3.19 (slope, hitch moment)"
    parameters = (
        Parameter("contact_area", 0.72, "m^2", "contact area A (length × width)", domain=POSITIVE),
        Parameter("load", 2400.0 * GRAVITY, "N", "weight W = m g carried by the contact "
                  "(a spec may write \"2400 kgf\")", domain=POSITIVE),
        Parameter("cohesion", 15000.0, "Pa", "soil–soil cohesion c: the shear surface of a "
                  "track or lugged tyre", domain=NON_NEGATIVE),
        Parameter("friction_angle", float(np.radians(30.0)), "rad",
                  "soil–soil angle of shearing resistance phi", domain=FRICTION_ANGLE),
        Parameter("adhesion", 0.0, "Pa", "soil–tyre adhesion c_a: the shear surface of a smooth "
                  "tyre", domain=NON_NEGATIVE),
        Parameter("tyre_friction_angle", float(np.radians(20.0)), "rad",
                  "soil–tyre angle of friction phi_a", domain=FRICTION_ANGLE),
        Parameter("slope", 0.0, "rad", "slope angle alpha (climbing)", domain=SLOPE),
        Parameter("hitch_distance", 0.54, "m", "x': horizontal distance from the rear contact "
                  "to the centre of mass (tipping moment arm)", domain=NON_NEGATIVE),
    )
    outputs = (
        Output("gross_traction", "N", "H: the largest thrust beyond holding the vehicle on the slope"),
        Output("traction_coefficient", "", "H / (normal load on the contact)"),
        Output("normal_load", "N", "m g cos(alpha) - H sin(alpha) on the slope, m g level"),
        Output("contact_pressure", "Pa", "W / A, uniform"),
        Output("maximum_thrust", "N", "A c + W tan(phi), level, soil–soil: track or lugged tyre "
               "(Eq. 1.8)"),
        Output("smooth_thrust", "N", "A c_a + W tan(phi_a), level, soil–tyre: smooth tyre (Eq. 1.8)"),
        Output("stability_height", "m", "y' = W x' / (A c + W tan(phi)): hitch height at which "
               "the maximum thrust lifts the front wheels (Ch. 6 problem 4)"),
    )

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        area, c, phi = values["contact_area"], values["cohesion"], values["friction_angle"]
        weight = values["load"]
        a = values["slope"]
        tan_phi = bk.tan(phi)
        # Along the slope: H cos a + W sin a = A c + (W cos a - H sin a) tan phi  (Ch. 6 problem 1b)
        h = (area * c + weight * (bk.cos(a) * tan_phi - bk.sin(a))) / (bk.cos(a) + bk.sin(a) * tan_phi)
        normal = weight * bk.cos(a) - h * bk.sin(a)
        thrust = terrain.maximum_thrust(area, weight, c, phi)
        return {
            "gross_traction": h,
            "traction_coefficient": h / normal,
            "normal_load": normal,
            "contact_pressure": weight / area,
            "maximum_thrust": thrust,
            "smooth_thrust": terrain.maximum_thrust(area, weight, values["adhesion"],
                                                    values["tyre_friction_angle"]),
            "stability_height": weight * values["hitch_distance"] / thrust,
        }

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        return DomainCheck(values, n).result()
