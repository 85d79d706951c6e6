"""Full-car ride family: the passive 7-DOF car on a two-track ISO 8608 road at several speeds.

Book Sec. 3.3.4, Eq. 3.100–3.106 (rear roll signs corrected, anti-roll bars added, see
docs/models.md), driven at its four wheels by a two-track road: one ISO 8608 class for both tracks,
the isotropic left/right coherency of Dodds & Robson (1973) and Kamash & Robson (1978), and the rear
wheels repeating the front ones ``L / V`` later (``workbench.models.road_tracks``). Comfort is the
ISO 2631-1 vibration total value at the seat (Clause 8.2, Eq. 9). The statistics are sums over one
fixed frequency grid (``spectral.grid_variances``): the same function for a NumPy population and for
CasADi, so every solver optimises the same numbers; ``grid_error`` compares them with adaptive
quadrature over the whole frequency axis.

The book gives no full-car data; the default car is the passenger car of Ikenaga, Lewis, Campos &
Davis (2000), "Active suspension control of ground vehicle based on a full-vehicle model", Proc.
American Control Conference, 4019–4024, without anti-roll bars, and the seat point (the driver of a
left-hand-drive car) is an assumption.

Every damper is a regenerative electromagnetic one (``workbench.models.energy``: a permanent-magnet
motor on a ball screw into its coil and a load resistance; Karnopp 1989; Gupta, Mulcahy & Wang 2006;
Zuo & Zhang 2013), one motor and screw at all four corners, optionally beside a passive viscous part
``c_p`` per axle. The harvester supplies the rest of the damping the corner asks for,
``c_eq = c − c_p``: its load is set to ``R_L = R_c (c_sc / c_eq − 1)``, with ``c_sc = (k_e r)² / (η_m R_c)``
the short-circuit damping (``R_L = 0``). So the ride is the passive car's whatever the harvester, and
the harvested power is ``η_m c_eq E[v²] (1 − c_eq / c_sc)`` per corner. A corner that asks for more
than ``c_p + c_sc`` (``R_L < 0``), or for no more than ``c_p``, is outside the model's domain.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache
from itertools import permutations
from typing import Any

import numpy as np

from workbench.figures import LinePlot, curves_of
from workbench.models import backend as bk
from workbench.models import energy, full_car, iso2631, road_tracks, spectral
from workbench.models.vehicle import GRAVITY
from workbench.problems import ride_views as rv
from workbench.problems import speed_sweep
from workbench.problems.base import (
    NON_NEGATIVE,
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
from workbench.problems.regenerative_suspension import EFFICIENCY

#: The grid: 7-point Gauss–Legendre rules on 8 panels per decade from 0.05 Hz to 1 kHz, plus one node
#: for the band below it (PSDs rising like ω²: travel ≈ m ω ṙ / k_s and tyre load ≈ m ω ṙ while the
#: car follows the road) and one for the band above it (PSDs falling like ω⁻²: the tyre load ≈ k_t ṙ /
#: jω once the wheel no longer follows the road; at 80 Hz the tail would still be 3.4 % of its
#: variance). Measured against adaptive quadrature: RMS values within 2e-6 at the spec's baseline and
#: 2e-5 at its optimum, 4e-3 at the corners of its design box (dampers of 500 N s/m on 50 kN/m springs:
#: damping ratios near 0.05, resonance peaks narrower than a panel).
F_MIN, F_MAX = 0.05, 1000.0
PANELS_PER_DECADE, NODES = 8, 7
LOW_SLOPE, TAIL_DECAY = 2.0, 2.0

# ISO 2631-1 seated axes (iso2631.SEATED_AXES: weighting, Clause 8.2 comfort factor) and their rows
_SEAT_AXES = (("seat_z", "seat_accel_z"), ("seat_x", "seat_accel_x"), ("seat_y", "seat_accel_y"),
              ("seat_rx", "roll_accel"), ("seat_ry", "pitch_accel"))
_CORNER_ROWS = tuple(f"{kind}_{c}" for kind in ("travel", "tyre_load", "damper_velocity")
                     for c in full_car.CORNERS)
#: The output rows the family integrates, in order: rows of :data:`full_car.OUTPUTS`, then the body
#: pitch and roll relative to the axles, ``θ - (w_rear - w_front) / L = (Δ_rear - Δ_front) / L`` and
#: the mean over the axles of ``φ - (w_L - w_R) / 2t = (Δ_L - Δ_R) / 2t`` (the anti-roll bar twist),
#: with ``w`` and ``Δ`` the mean wheel heights and travels of an axle or side.
ROWS = tuple(row for _, row in _SEAT_AXES) + _CORNER_ROWS + ("pitch_to_axles", "roll_to_axles")
_INDEX = {name: i for i, name in enumerate(ROWS)}
# parameters that set the road input (delay L / V, coherence across the track): fixed data of the grid
_ROAD_GEOMETRY = ("cog_to_front_axle", "cog_to_rear_axle", "front_track", "rear_track")
#: The damper-power figure's speed sweep (m/s): :meth:`FullCarRide.figures`.
FIGURE_SPEEDS = np.linspace(5.0, 60.0, 23)


# ----------------------------------------------------------------------- fixed grid data
@lru_cache(maxsize=1)
def _grid() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(omega, weights, output_weights)``: the fixed grid and ``|W(jω)|²`` per row of :data:`ROWS`."""
    omega, weights = spectral.frequency_grid(F_MIN, F_MAX, PANELS_PER_DECADE, NODES, tail_decay=TAIL_DECAY,
                                             low_slope=LOW_SLOPE)
    out = np.ones((omega.size, len(ROWS)))
    f = omega / (2 * np.pi)
    for axis, row in _SEAT_AXES:
        out[:, _INDEX[row]] = np.abs(iso2631.frequency_weighting(iso2631.SEATED_AXES[axis].weighting, f)) ** 2
    for a in (omega, weights, out):
        a.setflags(write=False)
    return omega, weights, out


@lru_cache(maxsize=64)
def _csd(speed: float, road_class: str, coherence: str, track_width: float, wheelbase: float) -> np.ndarray:
    """Road-velocity CSD at the four wheels (FL, FR, RL, RR) on the grid, one-sided per rad/s."""
    omega = _grid()[0]
    s = road_tracks.velocity_csd(omega, speed, road_tracks.iso8608_road(road_class), "full",
                                 track_width=track_width, wheelbase=wheelbase, model=coherence)
    s.setflags(write=False)
    return s


def car(values: Mapping[str, Any]) -> full_car.FullCarParams:
    """The :class:`full_car.FullCarParams` of a parameter mapping (track widths halved)."""
    v = values
    return full_car.FullCarParams(
        ms=v["sprung_mass"], iy=v["pitch_inertia"], ix=v["roll_inertia"], a=v["cog_to_front_axle"],
        b=v["cog_to_rear_axle"], tf=0.5 * v["front_track"], tr=0.5 * v["rear_track"],
        ksf=v["spring_stiffness_front"], ksr=v["spring_stiffness_rear"], csf=v["damping_front"],
        csr=v["damping_rear"], muf=v["unsprung_mass_front"], mur=v["unsprung_mass_rear"],
        ktf=v["tyre_stiffness_front"], ktr=v["tyre_stiffness_rear"], karf=v["antiroll_stiffness_front"],
        karr=v["antiroll_stiffness_rear"], seat_x=v["seat_x"], seat_y=v["seat_y"], seat_h=v["seat_height"])


def system(values: Mapping[str, Any]) -> tuple[Any, Any, Any, Any]:
    """``(A, B, C, D)`` of the passive full car with the output rows :data:`ROWS` (NumPy batch or CasADi)."""
    A, B, C, D = full_car.state_space(car(values))
    T = _rows_of_outputs(values)
    return A, B, bk.mtimes(T, C), bk.mtimes(T, D)


def _rows_of_outputs(values: Mapping[str, Any]) -> np.ndarray:
    """``T`` with ``ROWS = T · OUTPUTS`` (the geometry is fixed: :meth:`FullCarRide.validate`)."""
    T = np.zeros((len(ROWS), len(full_car.OUTPUTS)))
    col = {name: j for j, name in enumerate(full_car.OUTPUTS)}
    for i, row in enumerate(ROWS[:-2]):
        T[i, col[row]] = 1.0
    L = float(values["cog_to_front_axle"]) + float(values["cog_to_rear_axle"])
    tf, tr = 0.5 * float(values["front_track"]), 0.5 * float(values["rear_track"])
    for c, pitch, roll in zip(full_car.CORNERS, (-0.5 / L, -0.5 / L, 0.5 / L, 0.5 / L),
                              (0.25 / tf, -0.25 / tf, 0.25 / tr, -0.25 / tr), strict=True):
        T[-2, col[f"travel_{c}"]], T[-1, col[f"travel_{c}"]] = pitch, roll
    return T


def road_input(values: Mapping[str, Any], speed: float) -> np.ndarray:
    """The wheels' road-velocity CSD at ``speed`` on the grid; the left/right coherence uses the mean
    track width ``(B_f + B_r) / 2`` (the rear wheels are taken to run in the front wheels' tracks)."""
    track = 0.5 * (float(values["front_track"]) + float(values["rear_track"]))
    wheelbase = float(values["cog_to_front_axle"]) + float(values["cog_to_rear_axle"])
    return _csd(float(speed), str(values["road_class"]), str(values["coherence"]), track, wheelbase)


def variances(values: Mapping[str, Any], speed: float) -> Any:
    """Grid variances of :data:`ROWS` at ``speed`` (seat rows ISO-weighted): NumPy ``(..., p)`` or a CasADi
    column."""
    omega, weights, out = _grid()
    A, B, C, D = system(values)
    return spectral.grid_variances(A, B, C, D, road_input(values, speed), omega, weights, out)


def _row(var: Any, name: str) -> Any:
    i = _INDEX[name]
    return var[i] if bk.is_symbolic(var) else var[..., i]


def _rms(variance: Any) -> Any:
    """``√variance``; a variance that is zero in exact arithmetic (roll on identical tracks) can come out
    a round-off below zero, which is clipped."""
    return bk.sqrt(bk.maximum(variance, 0.0))


def _largest(parts: Sequence[Any]) -> Any:
    out = parts[0]
    for p in parts[1:]:
        out = bk.maximum(out, p)
    return out


def sprung_corner_weights(values: Mapping[str, Any]) -> tuple[Any, Any]:
    """Sprung weight (N) on each front and each rear spring: ``m_s g b / 2L``, ``m_s g a / 2L``."""
    ms, a, b = values["sprung_mass"], values["cog_to_front_axle"], values["cog_to_rear_axle"]
    return GRAVITY * ms * b / (2 * (a + b)), GRAVITY * ms * a / (2 * (a + b))


def static_corner_loads(values: Mapping[str, Any]) -> tuple[Any, Any]:
    """Static load (N) on each front and each rear tyre: the sprung corner weight plus ``m_u g``."""
    front, rear = sprung_corner_weights(values)
    return front + GRAVITY * values["unsprung_mass_front"], rear + GRAVITY * values["unsprung_mass_rear"]


def _circuit(values: Mapping[str, Any]) -> tuple[Any, Any, Any, Any]:
    """``(k_e, r, R_c, η_m)`` of the corners' harvester (one motor and screw at all four corners)."""
    return (values["motor_constant"], energy.ball_screw_ratio(values["screw_lead"]),
            values["coil_resistance"], values["mechanical_efficiency"])


def short_circuit_damping(values: Mapping[str, Any]) -> Any:
    """The most damping the harvester gives, ``c_sc = (k_e r)² / (η_m R_c)`` at ``R_L = 0`` (N s/m)."""
    k_e, ratio, r_c, eta = _circuit(values)
    return energy.regenerative_damping(k_e, ratio, r_c, 0.0, eta)


def harvester_damping(values: Mapping[str, Any], axle: str) -> Any:
    """What the harvester of a corner of ``axle`` (``"front"``, ``"rear"``) supplies: ``c_eq = c − c_p``."""
    return values[f"damping_{axle}"] - values[f"passive_damping_{axle}"]


def load_resistance(values: Mapping[str, Any], axle: str) -> Any:
    """The load ``R_L`` (Ω) at which the harvester of ``axle`` gives ``c_eq``: ``c_eq = (k_e r)² / (η_m (R_c +
    R_L))`` solved, ``R_L = R_c (c_sc / c_eq − 1)``; negative where the corner asks for more than ``c_sc``."""
    return values["coil_resistance"] * (short_circuit_damping(values) / harvester_damping(values, axle) - 1.0)


def _in_circuit(values: Mapping[str, Any]) -> tuple[dict[str, Any], Any]:
    """Each axle's ``R_L`` for the circuit (NumPy points with ``R_L < 0`` or ``c_eq <= 0`` set to ``R_c``,
    which :func:`energy.regenerative_powers` accepts) and the mask of the points left as they were
    (``True``: all)."""
    loads, kept = {}, True
    for axle in ("front", "rear"):
        r_l = load_resistance(values, axle)
        if not bk.is_symbolic(r_l):
            ok = (np.asarray(r_l) >= 0.0) & (np.asarray(harvester_damping(values, axle)) > 0.0)
            r_l, kept = np.where(ok, r_l, values["coil_resistance"]), kept & ok
        loads[axle] = r_l
    return loads, kept


def corner_powers(values: Mapping[str, Any], var: Any, loads: Mapping[str, Any]) -> dict[str, Any]:
    """Mean powers (W) of one axle's two corners from the variances ``var`` of one speed: ``damper_<axle>``
    ``Σ c E[v²]`` (Eq. 4.1–4.2, harvester and passive part) and ``load_<axle>``, the electrical power into the
    loads ``R_L = loads[axle]`` (:func:`energy.regenerative_powers`)."""
    k_e, ratio, r_c, eta = _circuit(values)
    out = {}
    for axle in ("front", "rear"):
        v2 = sum(_row(var, f"damper_velocity_{c}") for c in full_car.CORNERS if c[0] == axle[0].upper())
        out[f"damper_{axle}"] = values[f"damping_{axle}"] * v2
        out[f"load_{axle}"] = energy.regenerative_powers(k_e, ratio, r_c, loads[axle], v2, eta)["load"]
    return out


class FullCarRide(Family):
    name = "full_car_ride"
    description = ("Passive 7-DOF full car on a two-track ISO 8608 road at several speeds: ISO 2631-1 seat "
                   "comfort, tyre loads, travels and attitude, and the power its regenerative dampers "
                   "harvest")
    equations = ("Eq. 3.100–3.106 (full car, rear roll signs corrected, anti-roll bars added), ISO 8608 "
                 "two-track road with isotropic coherence, ISO 2631-1 Eq. 9 (vibration total value), "
                 "Eq. 4.1–4.2 (damper power); c_eq = (k_e r)²/(η_m (R_c + R_L)) (Karnopp 1989; Gupta et al. "
                 "2006)")
    parameters = (
        Parameter("sprung_mass", 1460.0, "kg", "sprung (body) mass m_s", domain=POSITIVE),
        Parameter("pitch_inertia", 2460.0, "kg*m^2", "body pitch inertia I_y about the CoG", domain=POSITIVE),
        Parameter("roll_inertia", 460.0, "kg*m^2", "body roll inertia I_x about the CoG", domain=POSITIVE),
        Parameter("cog_to_front_axle", 1.011, "m", "CoG to front axle a (fixed: sets the road delay)",
                  domain=POSITIVE),
        Parameter("cog_to_rear_axle", 1.803, "m", "CoG to rear axle b (fixed: sets the road delay)",
                  domain=POSITIVE),
        Parameter("front_track", 1.522, "m", "front track width 2 t_f (fixed: sets the road coherence)",
                  domain=POSITIVE),
        Parameter("rear_track", 1.510, "m", "rear track width 2 t_r (fixed: sets the road coherence)",
                  domain=POSITIVE),
        Parameter("spring_stiffness_front", 19960.0, "N/m", "spring rate of each front corner k_sf",
                  domain=POSITIVE),
        Parameter("spring_stiffness_rear", 17500.0, "N/m", "spring rate of each rear corner k_sr",
                  domain=POSITIVE),
        Parameter("damping_front", 1290.0, "N*s/m", "damper rate of each front corner c_sf", domain=POSITIVE),
        Parameter("damping_rear", 1620.0, "N*s/m", "damper rate of each rear corner c_sr", domain=POSITIVE),
        Parameter("unsprung_mass_front", 40.0, "kg", "unsprung mass of each front wheel m_uf",
                  domain=POSITIVE),
        Parameter("unsprung_mass_rear", 35.5, "kg", "unsprung mass of each rear wheel m_ur",
                  domain=POSITIVE),
        Parameter("tyre_stiffness_front", 175500.0, "N/m", "vertical stiffness of each front tyre k_tf",
                  domain=POSITIVE),
        Parameter("tyre_stiffness_rear", 175500.0, "N/m", "vertical stiffness of each rear tyre k_tr",
                  domain=POSITIVE),
        Parameter("antiroll_stiffness_front", 0.0, "N*m/rad", "front anti-roll bar, torsional k_φf",
                  domain=NON_NEGATIVE),
        Parameter("antiroll_stiffness_rear", 0.0, "N*m/rad", "rear anti-roll bar, torsional k_φr",
                  domain=NON_NEGATIVE),
        Parameter("motor_constant", 0.0603, "N*m/A", "harvester motor torque (= back-emf) constant k_e, "
                  "every corner", domain=POSITIVE),
        Parameter("screw_lead", 0.005, "m", "harvester ball-screw lead, every corner; ratio r = 2π/lead",
                  domain=POSITIVE),
        Parameter("coil_resistance", 1.16, "ohm", "harvester motor terminal (coil) resistance R_c",
                  domain=POSITIVE),
        Parameter("mechanical_efficiency", 0.9, "", "ball-screw efficiency η_m: the rotor receives η_m of "
                  "the mechanical power", domain=EFFICIENCY),
        Parameter("passive_damping_front", 0.0, "N*s/m", "viscous part c_p of each front damper, beside the "
                  "harvester (which supplies the rest, c_sf − c_p)", domain=NON_NEGATIVE),
        Parameter("passive_damping_rear", 0.0, "N*s/m", "viscous part c_p of each rear damper, beside the "
                  "harvester", domain=NON_NEGATIVE),
        Parameter("seat_x", -0.3, "m", "seat point ahead of the CoG"),
        Parameter("seat_y", 0.37, "m", "seat point left of the centre line"),
        Parameter("seat_height", 0.4, "m", "seat point above the pitch and roll axes"),
        Parameter("road_class", "C", "", "ISO 8608 road class of both tracks", tuple("ABCDEFGH")),
        Parameter("coherence", "isotropic", "", "left/right track coherence (isotropic: Kamash & Robson "
                  "1978)", road_tracks.COHERENCE_MODELS),
        *speed_sweep.PARAMETERS,
    )
    outputs = (
        Output("seat_vtv", "m/s^2", "ISO 2631-1 comfort vibration total value at the seat (Wk z, Wd x/y, "
               "We roll 0.63 and pitch 0.40 m/rad), speed-weighted mean"),
        Output("seat_vtv_worst", "m/s^2", "largest seat vibration total value over the speeds"),
        Output("seat_az_wk_rms", "m/s^2", "Wk-weighted RMS vertical seat acceleration, speed-weighted mean"),
        Output("tyre_load_ratio_worst", "", "largest RMS dynamic tyre load / static corner load over the "
               "corners and speeds", limit=TYRE_LOAD_RATIO_LIMIT),
        Output("travel_3sigma_worst", "m", "3 x the largest RMS suspension travel over the corners and "
               "speeds"),
        Output("pitch_rms_worst", "rad", "largest RMS body pitch relative to the axles, "
               "(Δ_rear − Δ_front) / L, over the speeds"),
        Output("roll_rms_worst", "rad", "largest RMS body roll relative to the axles (mean anti-roll bar "
               "twist, (Δ_L − Δ_R) / 2t) over the speeds"),
        Output("damper_power", "W", "mean power dissipated in the four dampers, Σ c E[v²], at the first "
               "speed"),
        Output("harvested_power", "W", "electrical power into the four harvesters' loads, "
               "Σ η_m R_L/(R_c + R_L) c_eq E[v²], speed-weighted mean"),
        Output("harvested_power_front", "W", "harvested power of the two front corners, speed-weighted mean"),
        Output("harvested_power_rear", "W", "harvested power of the two rear corners, speed-weighted mean"),
        Output("suspension_power", "W", "power dissipated by the four dampers (harvesters and passive "
               "parts), Σ c E[v²], speed-weighted mean"),
        Output("harvest_ratio", "", "harvested power / suspension power"),
        Output("load_resistance_front", "ohm", "load R_L that makes a front harvester give c_sf − c_p, "
               "R_c ((k_e r)²/(η_m R_c) / (c_sf − c_p) − 1)"),
        Output("load_resistance_rear", "ohm", "load R_L of a rear harvester, as for the front"),
        Output("rotor_speed_3sigma_front", "rad/s", "3 x the largest RMS rotor speed r σ_v of the front "
               "corners over the speeds"),
        Output("rotor_speed_3sigma_rear", "rad/s", "3 x the largest RMS rotor speed of the rear corners over "
               "the speeds (one output per axle: the two axles' damper velocities are close, and a max of "
               "both would put a kink where a rotor-speed limit binds)"),
        Output("static_deflection_worst", "m", "largest static spring deflection under the sprung weight, "
               "m_s g b / (2 L k_sf) front, m_s g a / (2 L k_sr) rear", limit=STATIC_DEFLECTION_LIMIT),
        Output("heave_frequency", "Hz", "undamped natural frequency of the heave-dominated body mode",
               per_design=True, limit=RIDE_FREQUENCY_LIMIT),
        Output("pitch_frequency", "Hz", "undamped natural frequency of the pitch-dominated body mode",
               per_design=True, limit=RIDE_FREQUENCY_LIMIT),
        Output("roll_frequency", "Hz", "undamped natural frequency of the roll-dominated body mode",
               per_design=True),
        Output("grid_error", "", "largest relative error of an RMS value of the fixed frequency grid against "
               "adaptive quadrature over 0 < ω < ∞, over the rows and speeds", per_design=True),
    )

    def validate(self, parameters: Mapping[str, Any], variables: Sequence[str]) -> None:
        for name in variables:
            if name in _ROAD_GEOMETRY:
                raise ValueError(f"{name} sets the road input (rear delay L/V, left/right coherence) on the "
                                 "fixed frequency grid, so it must be a fixed parameter, not a decision "
                                 "variable")
        speed_sweep.check(parameters, variables)
        circuit = ("motor_constant", "screw_lead", "coil_resistance", "mechanical_efficiency")
        fixed = {k: parameters[k] for k in circuit if k in parameters and k not in variables}
        for axle in ("front", "rear"):
            names = (f"damping_{axle}", f"passive_damping_{axle}")
            if len(fixed) < 4 or any(n in variables or n not in parameters for n in names):
                continue
            c, c_p = (float(parameters[n]) for n in names)
            c_sc = float(short_circuit_damping(fixed))
            if not c_p < c <= c_p + c_sc:
                raise ValueError(_beyond_harvester(axle, c, c_p, c_sc))

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        speeds, shares = speed_sweep.speeds(values), speed_sweep.weights(values)
        per_speed = [variances(values, speed) for speed in speeds]
        k2 = {axis: iso2631.multiplying_factor(axis) ** 2 for axis, _ in _SEAT_AXES}
        vtv = [_rms(sum(k2[axis] * _row(var, row) for axis, row in _SEAT_AXES)) for var in per_speed]  # Eq. 9
        az = [_rms(_row(var, "seat_accel_z")) for var in per_speed]
        static = dict(zip("FR", static_corner_loads(values), strict=True))
        corners = full_car.CORNERS
        damping = {"F": values["damping_front"], "R": values["damping_rear"]}
        weight_front, weight_rear = sprung_corner_weights(values)
        return {
            "seat_vtv": sum(w * a for w, a in zip(shares, vtv, strict=True)),
            "seat_vtv_worst": _largest(vtv),
            "seat_az_wk_rms": sum(w * a for w, a in zip(shares, az, strict=True)),
            "tyre_load_ratio_worst": _rms(_largest([_row(var, f"tyre_load_{c}") / static[c[0]] ** 2
                                                    for var in per_speed for c in corners])),
            "travel_3sigma_worst": 3.0 * _rms(_largest([_row(var, f"travel_{c}") for var in per_speed
                                                        for c in corners])),
            "pitch_rms_worst": _rms(_largest([_row(var, "pitch_to_axles") for var in per_speed])),
            "roll_rms_worst": _rms(_largest([_row(var, "roll_to_axles") for var in per_speed])),
            "damper_power": sum(damping[c[0]] * _row(per_speed[0], f"damper_velocity_{c}") for c in corners),
            **self._harvest(values, per_speed, shares),
            "static_deflection_worst": bk.maximum(weight_front / values["spring_stiffness_front"],
                                                  weight_rear / values["spring_stiffness_rear"]),
        }

    @staticmethod
    def _harvest(values: Mapping[str, Any], per_speed: Sequence[Any],
                 shares: Sequence[float]) -> dict[str, Any]:
        """The harvesting outputs from the variances at each speed (NaN at NumPy points outside the circuit's
        domain: :meth:`domain` says why)."""
        loads, kept = _in_circuit(values)
        powers = [corner_powers(values, var, loads) for var in per_speed]
        mean = {k: sum(w * p[k] for w, p in zip(shares, powers, strict=True)) for k in powers[0]}
        harvested = mean["load_front"] + mean["load_rear"]
        suspension = mean["damper_front"] + mean["damper_rear"]
        ratio = _circuit(values)[1]
        rotor = {axle: 3.0 * ratio * _rms(_largest([_row(var, f"damper_velocity_{c}") for var in per_speed
                                                    for c in full_car.CORNERS if c[0] == axle[0].upper()]))
                 for axle in ("front", "rear")}
        out = {
            "harvested_power": harvested, "harvested_power_front": mean["load_front"],
            "harvested_power_rear": mean["load_rear"], "suspension_power": suspension,
            "harvest_ratio": harvested / suspension,
            "rotor_speed_3sigma_front": rotor["front"], "rotor_speed_3sigma_rear": rotor["rear"],
        }
        if kept is not True:
            out = {k: np.where(kept, x, np.nan) for k, x in out.items()}
        return {**out, "load_resistance_front": load_resistance(values, "front"),
                "load_resistance_rear": load_resistance(values, "rear")}

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        """Each axle's damping within what its harvester and passive part can give, ``c_p < c <= c_p + c_sc``
        (``R_L >= 0``)."""
        check = DomainCheck(values, n)
        c_sc = np.broadcast_to(np.asarray(short_circuit_damping(values), dtype=float), (n,))
        for axle in ("front", "rear"):
            c, c_p = check.array(f"damping_{axle}"), check.array(f"passive_damping_{axle}")
            check.require((c > c_p) & (c <= c_p + c_sc), np.maximum(c_p - c, c - c_p - c_sc) / (c_p + c_sc),
                          lambda i, a=axle, c=c, c_p=c_p: _beyond_harvester(a, c[i], c_p[i], c_sc[i]))
        return check.result()

    def finish(self, problem: Problem, result: Any) -> Any:
        """Add the body-mode natural frequencies and the grid's error at the design (NumPy, once per
        finished design; an error the adaptive quadrature cannot bound is left undefined)."""
        if result.status == "failed" or not result.x:
            return result
        values = {**problem.parameters, **result.x}
        try:
            error = float(np.max(np.abs(grid_error(values))))
        except (spectral.QuadratureError, ValueError):
            error = None
        result.outputs = {**result.outputs, **natural_frequencies(values), "grid_error": error}
        return result

    def figures(self, problem: Problem, x_best: Mapping[str, float]) -> list[LinePlot]:
        """ISO-weighted seat acceleration PSD at the first speed, the heave, pitch and roll acceleration
        transmissibilities, and the damper and harvested powers against speed (:data:`FIGURE_SPEEDS`), for
        the baseline and the optimised design."""
        designs = {label: {**problem.parameters, **x} for label, x in
                   (("baseline", problem.baseline()), ("optimised", x_best)) if x is not None}
        speed = speed_sweep.speeds(problem.parameters)[0]
        views = {label: ride_views(v, speed) for label, v in designs.items()}
        return [*rv.plots(views, f"at {speed:g} m/s", unweighted=False), *power_figures(designs)]


def _beyond_harvester(axle: str, c: float, c_p: float, c_sc: float) -> str:
    """Why a corner's damping ``c`` is outside what its harvester (short-circuit ``c_sc``) and passive part
    give."""
    if c <= c_p:
        return (f"damping_{axle} = {c:g} N*s/m must exceed passive_damping_{axle} = {c_p:g} N*s/m: the "
                "harvester supplies the rest, c - c_p > 0")
    return (f"damping_{axle} = {c:g} N*s/m needs a load resistance R_L < 0: the harvester gives at most its "
            f"short-circuit damping (k_e r)^2/(eta_m R_c) = {c_sc:.6g} N*s/m, so the corner allows at most "
            f"passive_damping_{axle} + {c_sc:.6g} = {c_p + c_sc:.6g} N*s/m (a shorter screw_lead or a larger "
            "motor_constant gives more)")


def power_speed_sweep(values: Mapping[str, Any],
                      speeds: Sequence[float] = FIGURE_SPEEDS) -> dict[str, np.ndarray]:
    """Mean powers (W) of one design (NumPy) at each of ``speeds``: ``damper_front``, ``damper_rear`` (both
    corners of the axle, ``Σ c E[v²]``) and ``load_front``, ``load_rear`` (harvested), as
    :func:`corner_powers` (the full car's form of the book's Fig. 4.10 sweep, ``energy.power_speed_sweep``).
    NaN for a design outside the harvester's domain (``R_L < 0``)."""
    loads, kept = _in_circuit(values)
    rows = [corner_powers(values, np.asarray(variances(values, v), dtype=float).ravel(), loads)
            for v in speeds]
    return {k: np.where(kept, np.array([float(np.squeeze(r[k])) for r in rows]), np.nan) for k in rows[0]}


def power_figures(designs: Mapping[str, Mapping[str, Any]]) -> list[LinePlot]:
    """The damper power per axle and in total, and the total harvested power, against speed for each design
    (label to parameter values)."""
    damper, harvested = {}, {}
    for label, v in designs.items():
        p = power_speed_sweep(v)
        damper |= {f"{label}, total": p["damper_front"] + p["damper_rear"], f"{label}, front axle":
                   p["damper_front"], f"{label}, rear axle": p["damper_rear"]}
        harvested |= {f"{label}, total": p["load_front"] + p["load_rear"], f"{label}, front axle":
                      p["load_front"], f"{label}, rear axle": p["load_rear"]}
    span = f"{FIGURE_SPEEDS[0]:g}–{FIGURE_SPEEDS[-1]:g} m/s"
    return [
        LinePlot(f"Mean power dissipated in the dampers, Σ c E[v²], against speed ({span}), per axle (two "
                 "corners) and in total", curves_of(FIGURE_SPEEDS, damper), xlabel="speed (m/s)",
                 ylabel="damper power (W)", xscale="linear", yscale="linear"),
        LinePlot(f"Mean electrical power into the harvesters' loads against speed ({span}), per axle and in "
                 "total", curves_of(FIGURE_SPEEDS, harvested), xlabel="speed (m/s)",
                 ylabel="harvested power (W)", xscale="linear", yscale="linear"),
    ]


# ----------------------------------------------------------------------- per-design metrics
def natural_frequencies(values: Mapping[str, Any]) -> dict[str, float]:
    """Heave-, pitch- and roll-dominated body modes (Hz) of ``det(K − ω² M) = 0``: of the modes, the
    three whose kinetic energy lies most in heave, pitch and roll (one mode each, the assignment with
    the largest total share). NumPy only."""
    p = car(values)
    m = np.diag(np.asarray(full_car.mass_matrix(p), dtype=float))
    scale = 1.0 / np.sqrt(m)
    lam, u = np.linalg.eigh(scale[:, None] * np.asarray(full_car.stiffness_matrix(p), dtype=float) * scale)
    share = u ** 2  # the kinetic-energy share of each coordinate in each mass-normalised mode
    best = max(permutations(range(lam.size), 3), key=lambda j: sum(share[d, j[d]] for d in range(3)))
    return {f"{dof}_frequency": float(np.sqrt(lam[j]) / (2 * np.pi))
            for dof, j in zip(("heave", "pitch", "roll"), best, strict=True)}


def grid_error(values: Mapping[str, Any], rtol: float = 1e-7) -> np.ndarray:
    """Relative error of each RMS value of :data:`ROWS` on the fixed grid against
    :func:`reference_variances`, per speed: ``(n_speeds, len(ROWS))`` (half the variance's error)."""
    out = []
    for speed in speed_sweep.speeds(values):
        grid = np.asarray(variances(values, speed), dtype=float).ravel()
        exact = reference_variances(values, speed, rtol).value
        out.append(np.sqrt(grid / exact) - 1.0)
    return np.array(out)


def displacement_system(values: Mapping[str, Any]) -> tuple[np.ndarray, ...]:
    """The rows :data:`ROWS` driven by the road *elevations* (m), NumPy, one design: a Hurwitz
    realisation for :func:`spectral.psd` and :func:`spectral.output_variances`.

    :func:`full_car.state_space` is driven by road velocities and has the road-warp integrator (one
    eigenvalue at 0); with elevations in, the states are ``(q, q̇)`` (:data:`full_car.COORDINATES`),
    ``M q̈ + C q̇ + K q = K_r r``, and the outputs are the same rows: the velocity form's state is
    ``x = (S q − r, G q, q̇)`` (``S`` picks the wheels, ``G`` the travels), so ``C_r = C [[S, 0], [G, 0],
    [0, I]]`` and ``D_r = −C[:, :4]``. Its transfer function is ``s`` times the velocity form's.
    """
    p = car(values)
    M, Cd, K, Kr = (np.asarray(f(p), dtype=float) for f in (
        full_car.mass_matrix, full_car.damping_matrix, full_car.stiffness_matrix, full_car.road_input_matrix))
    _, _, C, _ = (np.asarray(m, dtype=float) for m in system(values))
    n = M.shape[0]
    Minv = np.diag(1.0 / np.diag(M))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ Cd]])
    B = np.vstack([np.zeros((n, 4)), Minv @ Kr])
    G = np.asarray(full_car.actuator_input_matrix(p), dtype=float).T  # Δ = G q
    S = np.eye(n)[3:]                                                  # w = S q
    P = np.block([[S, np.zeros((4, n))], [G, np.zeros((4, n))], [np.zeros((n, n)), np.eye(n)]])
    return A, B, C @ P, -C[:, :4]


def elevation_csd(values: Mapping[str, Any], speed: float) -> Any:
    """The wheels' (FL, FR, RL, RR) road-elevation CSD at ``speed``, a function of ω (one-sided per
    rad/s): the spec's class and coherence over the mean track, the rear wheels ``L / V`` behind (as
    :func:`road_input`)."""
    v = values
    track = 0.5 * (float(v["front_track"]) + float(v["rear_track"]))
    wheelbase = float(v["cog_to_front_axle"]) + float(v["cog_to_rear_axle"])
    road = road_tracks.iso8608_road(str(v["road_class"]))

    def csd(w: np.ndarray) -> np.ndarray:
        return road_tracks.displacement_csd(w, speed, road, "full", track_width=track, wheelbase=wheelbase,
                                            model=str(v["coherence"]))

    return csd


def _weighted(realisation: tuple[np.ndarray, ...], i: int) -> tuple[np.ndarray, ...]:
    """Row ``i`` of ``realisation``, with its ISO 2631-1 weighting filter in series for a seat row."""
    A, B, C, D = realisation
    axis = next((a for a, row in _SEAT_AXES if row == ROWS[i]), None)
    if axis is None:
        return A, B, C[i:i + 1], D[i:i + 1]
    Aw, Bw, Cw, _ = iso2631.weighting_state_space(iso2631.SEATED_AXES[axis].weighting)
    n, nw = A.shape[0], Aw.shape[0]
    return (np.block([[A, np.zeros((n, nw))], [Bw @ C[i:i + 1], Aw]]), np.vstack([B, Bw @ D[i:i + 1]]),
            np.hstack([np.zeros((1, n)), Cw]), np.zeros((1, B.shape[1])))


def reference_variances(values: Mapping[str, Any], speed: float,
                        rtol: float = 1e-7) -> spectral.SpectralResult:
    """The variances of :data:`ROWS` over ``0 < ω < ∞`` by adaptive, error-estimated quadrature
    (:func:`spectral.output_variances` on :func:`displacement_system`, the ISO weightings as their
    state-space filters in series with the seat rows): the reference for the fixed grid. ``value``,
    ``error`` and ``evaluations`` have one entry per row, ``band`` one row per row."""
    realisation = displacement_system(values)
    csd = elevation_csd(values, speed)
    delay = (float(values["cog_to_front_axle"]) + float(values["cog_to_rear_axle"])) / speed
    rows = [spectral.output_variances(*_weighted(realisation, i), csd, rtol=rtol, breakpoints=(1.0 / delay,))
            for i in range(len(ROWS))]
    return spectral.SpectralResult(value=np.concatenate([r.value for r in rows]),
                                   error=np.concatenate([r.error for r in rows]),
                                   band=np.stack([r.band for r in rows]),
                                   evaluations=np.array([r.evaluations for r in rows]))


#: The body accelerations of :data:`full_car.OUTPUTS` each road pattern (:func:`ride_views.road_patterns`)
#: drives in :func:`transmissibility`.
BODY_ROWS = {"heave": "heave_accel", "pitch": "pitch_accel", "roll": "roll_accel"}


def road_patterns(values: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """The heave, pitch and roll road patterns at the wheels (FL, FR, RL, RR) of the car of ``values``."""
    p = car(values)
    return rv.road_patterns(p.a + p.b, (p.tf, p.tr))


def velocity_loop(values: Mapping[str, Any]) -> rv.RoadLoop:
    """:func:`full_car.state_space` (road velocities in, :data:`full_car.OUTPUTS`) as a :class:`RoadLoop`."""
    return rv.RoadLoop(*(np.asarray(m, dtype=float) for m in full_car.state_space(car(values))),
                       outputs=full_car.OUTPUTS, road="velocity")


def seat_psd(values: Mapping[str, Any], speed: float, freq: np.ndarray,
             weighting: str | None = "Wk") -> np.ndarray:
    """Vertical seat acceleration PSD ((m/s²)²/Hz, one-sided) at ``speed`` on ``freq`` (Hz), through the ISO
    2631-1 ``weighting`` (None: unweighted): :func:`ride_views.psd` of :func:`displacement_system`."""
    loop = rv.RoadLoop(*displacement_system(values), outputs=ROWS, road="elevation")
    s = rv.psd(loop, "seat_accel_z", elevation_csd(values, speed), freq)
    return s if weighting is None else rv.iso_weighted(s, freq, weighting)


def transmissibility(values: Mapping[str, Any],
                     freq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``|z̈ / r|``, ``|θ̈ / θ_r|``, ``|φ̈ / φ_r|`` (1/s²) on ``freq`` (Hz) for the road patterns heave
    (``r`` under every wheel), pitch (``r_front = −θ_r L/2``, ``r_rear = +θ_r L/2``) and roll
    (``r = ±φ_r t`` left/right at each axle): :func:`ride_views.transmissibilities` of
    :func:`velocity_loop`."""
    h = rv.transmissibilities(velocity_loop(values), BODY_ROWS, road_patterns(values), freq)
    return h["heave"], h["pitch"], h["roll"]


def ride_views(values: Mapping[str, Any], speed: float, freq: np.ndarray = rv.FREQ) -> rv.RideViews:
    """The seat PSD (unweighted and Wk) at ``speed`` and the heave, pitch and roll transmissibilities of the
    passive car of ``values``: :func:`seat_psd` and :func:`transmissibility`."""
    seat = seat_psd(values, speed, freq, weighting=None)
    trans = dict(zip(BODY_ROWS, transmissibility(values, freq), strict=True))
    return rv.RideViews(np.asarray(freq, dtype=float), 4, seat, rv.iso_weighted(seat, freq, "Wk"), trans)
