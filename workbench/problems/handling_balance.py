"""Handling balance: CoG position and axle cornering stiffnesses against the cornering limit (Sec. 3.4.1).

The linear single-track model (``workbench.models.bicycle``, Eq. 3.107–3.111) gives
the understeer gradient, the characteristic (or critical) speed and the yaw
response from the axle cornering stiffnesses and the CoG position; the
steady-state cornering limit (``workbench.models.cornering_limit``) gives the
largest lateral acceleration from the axle loads, the lateral load transfer and
load-sensitive tyre grip, and which axle saturates first.

The CoG is placed by ``cog_to_front`` at a fixed ``wheelbase`` (not by a ballast
mass): the question is the weight distribution, and a ballast would also change
the mass, the yaw inertia and the CoG height, mixing the limit's dependence on
the distribution with its dependence on the mass. The two forms give the same
``l_f`` for a given distribution.

The stiffnesses set the linear gradient and not the limit; the CoG position
moves both, which is what couples them: moving the CoG back unloads the front
tyres (more grip per newton, less load transferred off them) until both axles
saturate together, while keeping the linear understeer then needs stiffer rear
tyres than may be available.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from workbench.models import backend as bk
from workbench.models import bicycle
from workbench.models import cornering_limit as cl
from workbench.models.vehicle import GRAVITY
from workbench.problems.base import (
    FRACTION,
    NON_NEGATIVE,
    POSITIVE,
    Domain,
    DomainCheck,
    EngineeringLimit,
    Family,
    Output,
    Parameter,
)

NEUTRAL_STEER = 1e-12
"""``|K|`` floor (rad s²/m) of the characteristic speed: a neutral-steer car gets ``sqrt(L / 1e-12)``
(about 1.6e6 m/s, effectively infinite) instead of an infinite value, which would put it outside the
domain."""

LOAD_SENSITIVITY = Domain(0.0, 1.0, upper_open=True)
"""[0, 1): ``μ(F_z) = μ_0 (1 - k (F_z - F_z0)/F_z0)`` stays positive up to twice the nominal load."""


def vehicle(values: Mapping[str, Any]) -> cl.CorneringVehicle:
    """The family's vehicle as the cornering-limit model takes it."""
    lf = values["cog_to_front"]
    roll, front_share = values["roll_stiffness"], values["roll_stiffness_front_share"]
    return cl.CorneringVehicle(
        mass=values["mass"], sprung_mass=values["sprung_mass"], cog_to_front=lf,
        cog_to_rear=values["wheelbase"] - lf, cog_height=values["cog_height"], track=values["track"],
        roll_centre_height_front=values["roll_centre_height_front"],
        roll_centre_height_rear=values["roll_centre_height_rear"],
        roll_stiffness_front=roll * front_share, roll_stiffness_rear=roll * (1.0 - front_share),
        wheel_radius=values["wheel_radius"])


def tyre(values: Mapping[str, Any]) -> cl.TyreGrip:
    """The family's tyre grip law."""
    return cl.TyreGrip(values["friction"], values["load_sensitivity"], values["nominal_load"])


def _bicycle(values: Mapping[str, Any]) -> tuple[Any, Any, Any, Any, Any, Any]:
    """``(m, I_z, l_f, l_r, C_f, C_r)``, the leading arguments of :mod:`workbench.models.bicycle`."""
    lf = values["cog_to_front"]
    return (values["mass"], values["yaw_inertia"], lf, values["wheelbase"] - lf,
            values["cornering_stiffness_front"], values["cornering_stiffness_rear"])


class HandlingBalance(Family):
    name = "handling_balance"
    description = ("Passenger car in steady cornering: CoG position, axle cornering stiffnesses and roll "
                   "stiffness split against the linear understeer gradient and the cornering limit")
    equations = ("Eq. 3.107–3.111 (linear single track: understeer gradient, gains, yaw mode); steady "
                 "cornering limit with lateral load transfer (Eq. 3.119 in steady roll) and load-sensitive "
                 "tyre grip (Pacejka 2006, Sec. 4.3.2)")
    parameters = (
        Parameter("mass", 1573.0, "kg", "vehicle mass m (Rajamani's sedan)", domain=POSITIVE),
        Parameter("sprung_mass", 1400.0, "kg", "sprung mass m_s < m", domain=POSITIVE),
        Parameter("yaw_inertia", 2873.0, "kg*m^2", "yaw moment of inertia I_z", domain=POSITIVE),
        Parameter("wheelbase", 2.68, "m", "wheelbase L = l_f + l_r", domain=POSITIVE),
        Parameter("cog_to_front", 1.1, "m", "CoG distance behind the front axle l_f (inside the wheelbase)",
                  domain=POSITIVE),
        Parameter("cog_height", 0.55, "m", "CoG height h of the whole vehicle", domain=POSITIVE),
        Parameter("track", 1.55, "m", "track w, front and rear", domain=POSITIVE),
        Parameter("roll_centre_height_front", 0.10, "m", "front roll-centre height h_rcf",
                  domain=NON_NEGATIVE),
        Parameter("roll_centre_height_rear", 0.10, "m", "rear roll-centre height h_rcr", domain=NON_NEGATIVE),
        Parameter("wheel_radius", 0.31, "m", "wheel radius R: the unsprung mass's height", domain=POSITIVE),
        Parameter("roll_stiffness", 80e3, "N*m/rad", "total suspension roll stiffness k_φ = k_φf + k_φr",
                  domain=POSITIVE),
        Parameter("roll_stiffness_front_share", 0.625, "", "front share k_φf / k_φ of the roll stiffness",
                  domain=FRACTION),
        Parameter("cornering_stiffness_front", 160e3, "N/rad", "front axle cornering stiffness C_f (both "
                  "tyres)", domain=POSITIVE),
        Parameter("cornering_stiffness_rear", 160e3, "N/rad", "rear axle cornering stiffness C_r (both "
                  "tyres)", domain=POSITIVE),
        Parameter("friction", 0.9, "", "tyre-road friction μ_0 at the nominal load (dry road)",
                  domain=POSITIVE),
        Parameter("load_sensitivity", 0.1, "", "k of μ(F_z) = μ_0 (1 - k (F_z - F_z0)/F_z0)",
                  domain=LOAD_SENSITIVITY),
        Parameter("nominal_load", 1573.0 * GRAVITY / 4, "N", "nominal tyre load F_z0 of the grip law",
                  domain=POSITIVE),
        Parameter("speed", 25.0, "m/s", "forward speed V of the linear gains", domain=POSITIVE),
        Parameter("target_understeer_gradient", 1.761e-3, "rad*s^2/m", "target K of understeer_error",
                  domain=POSITIVE),
    )
    outputs = (
        Output("understeer_gradient", "rad*s^2/m", "K = m (C_r l_r - C_f l_f) / (L C_f C_r)",
               limit=EngineeringLimit(lower=0.0, why="an oversteering car (K < 0) is unstable above its "
                                      "critical speed sqrt(L / |K|)",
                                      source="Gillespie (1992), Fundamentals of Vehicle Dynamics, ch. 6")),
        Output("understeer_gradient_per_g", "rad", "K g: steer per g of lateral acceleration (write a "
               "limit as '1 deg')"),
        Output("understeer_error", "", "((K - K_target) / K_target)²"),
        Output("characteristic_speed", "m/s", "sqrt(L / |K|): the characteristic speed of an understeering "
               "car, the critical speed of an oversteering one (|K| floored at 1e-12 rad*s^2/m)"),
        Output("yaw_rate_gain", "1/s", "steady r / δ = V / (L + K V²) at the speed"),
        Output("yaw_natural_frequency", "rad/s", "yaw-mode natural frequency at the speed"),
        Output("yaw_damping_ratio", "", "yaw-mode damping ratio at the speed"),
        Output("limit_lateral_acceleration", "m/s^2", "largest steady lateral acceleration, "
               "min(front_axle_limit, rear_axle_limit)"),
        Output("front_axle_limit", "m/s^2", "lateral acceleration at which the front axle saturates"),
        Output("rear_axle_limit", "m/s^2", "lateral acceleration at which the rear axle saturates"),
        Output("limit_balance", "", "(rear_axle_limit - front_axle_limit) / g: > 0 the front saturates first "
               "(limit understeer, stable), < 0 the rear (a spin)",
               limit=EngineeringLimit(lower=0.0, why="the rear axle saturates first: limit oversteer, "
                                      "the car spins at the limit instead of running wide",
                                      source="Milliken & Milliken (1995), Race Car Vehicle Dynamics, SAE")),
        Output("static_front_share", "", "static front-axle load / weight, l_r / L"),
        Output("load_transfer_front_share", "", "front share of the lateral load transfer, "
               "T_f / (T_f + T_r)"),
    )

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        m, iz, lf, lr, cf, cr = _bicycle(values)
        speed = values["speed"]
        K = bicycle.understeer_gradient(m, lf, lr, cf, cr)
        omega, zeta = bicycle.yaw_mode(m, iz, lf, lr, cf, cr, speed)
        car, grip = vehicle(values), tyre(values)
        front, rear = cl.axle_limits(car, grip)
        transfer_front, transfer_rear = cl.load_transfer(car)
        target = values["target_understeer_gradient"]
        return {
            "understeer_gradient": K,
            "understeer_gradient_per_g": K * GRAVITY,
            "understeer_error": ((K - target) / target) ** 2,
            "characteristic_speed": bk.sqrt(values["wheelbase"] / bk.maximum(abs(K), NEUTRAL_STEER)),
            "yaw_rate_gain": bicycle.yaw_rate_gain(m, lf, lr, cf, cr, speed),
            "yaw_natural_frequency": omega,
            "yaw_damping_ratio": zeta,
            "limit_lateral_acceleration": bk.minimum(front, rear),
            "front_axle_limit": front,
            "rear_axle_limit": rear,
            "limit_balance": (rear - front) / GRAVITY,
            "static_front_share": lr / values["wheelbase"],
            "load_transfer_front_share": transfer_front / (transfer_front + transfer_rear),
        }

    def validate(self, parameters: Mapping[str, Any], variables: Sequence[str]) -> None:
        if "cog_to_front" in parameters and "wheelbase" in parameters \
                and not parameters["cog_to_front"] < parameters["wheelbase"]:
            raise ValueError(f"cog_to_front = {parameters['cog_to_front']:g} m must be below wheelbase = "
                             f"{parameters['wheelbase']:g} m (the CoG between the axles)")
        if "sprung_mass" in parameters and "mass" in parameters \
                and not parameters["sprung_mass"] < parameters["mass"]:
            raise ValueError(f"sprung_mass = {parameters['sprung_mass']:g} kg must be below mass = "
                             f"{parameters['mass']:g} kg")

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        check = DomainCheck(values, n)
        lf, wheelbase = check.array("cog_to_front"), check.array("wheelbase")
        check.require(lf < wheelbase, lf - wheelbase,
                      lambda i: f"the CoG ({lf[i]:.4g} m behind the front axle) is not ahead of the rear "
                                f"axle (wheelbase {wheelbase[i]:.4g} m)")
        with np.errstate(all="ignore"):  # a CoG outside the wheelbase already has its reason
            rules = cl.validity(vehicle(values), tyre(values))
        for holds, amount, reason in rules:
            check.require(holds, amount, reason)
        K, speed = outputs["understeer_gradient"], check.array("speed")
        stability = 1.0 + K * speed**2 / wheelbase
        check.require(stability > 0, stability,
                      lambda i: f"oversteering above its critical speed ({speed[i]:.4g} m/s > "
                                f"{outputs['characteristic_speed'][i]:.4g} m/s): the yaw mode is unstable")
        return check.result()
