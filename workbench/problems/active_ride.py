"""Parameters the active half car and the active full car declare alike.

Both families (:mod:`workbench.problems.half_car_active`, :mod:`workbench.problems.full_car_active`)
weight their performance channels the same way and read noisy travel, rate and acceleration sensors;
these are the declarations they share (names, defaults, units, domains), so a spec written for one
reads the same in the other.
"""

from __future__ import annotations

from workbench.problems.base import POSITIVE, Parameter, weight_parser

__all__ = ["design_weights", "sensor_noises"]


def design_weights(*, roll: bool) -> tuple[Parameter, ...]:
    """The shaping weights of heave, pitch (and ``roll``) acceleration and of the actuator effort, the
    travel limit and the force limit."""
    body = [("heave_weight", "2*(s/10 + 1)/(s/60 + 1)", "W_h per m/s² of heave acceleration"),
            ("pitch_weight", "1/(s/30 + 1)", "W_θ per rad/s² of pitch acceleration")]
    if roll:
        body.append(("roll_weight", "1/(s/30 + 1)", "W_φ per rad/s² of roll acceleration"))
    return (*(Parameter(name, default, "", text, parse=weight_parser(name)) for name, default, text in body),
            Parameter("effort_weight", "(s/50 + 1)/(s/500 + 1)", "", "shape of W_u (1 at the force limit)",
                      parse=weight_parser("effort_weight")),
            Parameter("travel_limit", 0.08, "m", "travel limit s_max: weight 1 / s_max", domain=POSITIVE),
            Parameter("max_force", 2000.0, "N", "actuator force limit F_max: W_u = effort_weight / F_max",
                      domain=POSITIVE))


def sensor_noises(rates: str) -> tuple[Parameter, ...]:
    """The sensor noise sizes of the travels, of the heave velocity and the body ``rates`` (their names,
    for the description), and of the accelerometers."""
    return (Parameter("travel_noise", 1e-4, "m", "travel sensor noise", domain=POSITIVE),
            Parameter("velocity_noise", 1e-3, "m/s", f"heave-velocity and {rates} sensor noise (m/s, rad/s)",
                      domain=POSITIVE),
            Parameter("acceleration_noise", 0.05, "m/s^2", "accelerometer noise (m/s², rad/s²)",
                      domain=POSITIVE))
