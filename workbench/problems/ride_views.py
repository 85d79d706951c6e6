"""Ride views of a linear car: the seat-acceleration PSD on a road and the body transmissibilities.

One computation for every ride family: the passive full car (:mod:`workbench.problems.full_car_ride`)
and the closed loop of each LTI design of the active half and full car (the controller closed on the
family's road plant, :func:`workbench.control.stationary.closed_loop_matrices`). A :class:`RoadLoop` is
any state space driven by its wheels' road elevations (m) or road velocities (m/s); its response per
metre of elevation is ``H(jω)`` (elevation inputs) or ``jω H(jω)`` (velocity inputs).

- **Transmissibility** of a road pattern ``p`` (the elevation at each wheel per unit of the pattern):
  ``|h(jω) p|`` with ``h`` the output's row; of a closed loop (:func:`views`) the complex ``h(jω) p``
  too, drawn as a Bode diagram. The patterns (:func:`road_patterns`) are *heave*, the same
  elevation ``r`` under every wheel (``|z̈ / r|``), *pitch*, ``r_front = −θ_r L/2`` and ``r_rear = +θ_r
  L/2`` (``θ_r = (r_rear − r_front) / L``, nose-down like the body's ``θ``; ``|θ̈ / θ_r|``), and for four
  wheels *roll*, ``r = ±φ_r t`` left and right at each axle of half track ``t`` (``φ_r = (r_left −
  r_right) / track``; ``|φ̈ / φ_r|``). A car's accelerations follow a slow road, so the heave
  transmissibility falls like ``ω²`` at low frequency.
- **PSD** of an output on a road with the wheels' elevation CSD ``S_r(ω)`` (one-sided per rad/s,
  :func:`workbench.models.road_tracks.displacement_csd`): ``S_y = Re{h S_r hᴴ}``
  (:func:`workbench.models.spectral.psd`), per Hz ``2π S_y`` at ``f = ω / 2π``, and ISO 2631-1 weighted
  ``2π S_y |W(j2πf)|²`` (:func:`iso_weighted`), so its integral over ``f`` is the weighted variance.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from workbench.figures import BodePlot, LinePlot, curves_of
from workbench.models import iso2631, spectral

if TYPE_CHECKING:
    from workbench.control.stationary import LinearPlant
    from workbench.result import ControllerRecord

__all__ = ["FREQ", "PATTERNS", "ElevationCsd", "RideViews", "RoadLoop", "closed_loop", "iso_weighted",
           "pattern_responses", "plots", "psd", "road_patterns", "transmissibilities", "views"]

#: The views' frequency grid (Hz): 400 points, log-spaced over 0.1–50 Hz.
FREQ = np.logspace(np.log10(0.1), np.log10(50.0), 400)
FREQ.setflags(write=False)
#: The road patterns of :func:`road_patterns`, in order.
PATTERNS = ("heave", "pitch", "roll")
ElevationCsd = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True, eq=False)
class RoadLoop:
    """``ẋ = A x + B r``, ``y = C x + D r``: a car (or a closed loop) driven by the road at its wheels.

    ``road`` says what ``r`` is: ``"elevation"`` (m) or ``"velocity"`` (m/s, the elevations' time
    derivatives); ``outputs`` names the rows of ``C``. ``A`` may keep integrators (a full car's road
    warp) as long as no output's response per metre of elevation has a pole at 0.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    outputs: tuple[str, ...]
    road: Literal["elevation", "velocity"]

    def __post_init__(self) -> None:
        if self.road not in ("elevation", "velocity"):
            raise ValueError(f"road {self.road!r} is not one of elevation, velocity")
        for name in ("A", "B", "C", "D"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        if self.C.shape[0] != len(self.outputs):
            raise ValueError(f"{len(self.outputs)} output names for {self.C.shape[0]} rows of C")

    def row(self, output: str) -> int:
        """The row of ``output``; ``ValueError`` (one line) naming the outputs for another name."""
        if output not in self.outputs:
            raise ValueError(f"unknown output {output!r}; allowed: {', '.join(self.outputs)}")
        return self.outputs.index(output)

    def elevation_response(self, outputs: Sequence[str], freq: np.ndarray) -> np.ndarray:
        """``(n_f, len(outputs), n_wheels)``: the outputs per metre of each wheel's elevation at ``freq``
        (Hz)."""
        import control

        from workbench.control.robust import frequency_response

        rows = [self.row(o) for o in outputs]
        omega = 2 * np.pi * np.asarray(freq, dtype=float)
        H = frequency_response(control.ss(self.A, self.B, self.C[rows], self.D[rows]), omega)
        return H * (1j * omega)[:, None, None] if self.road == "velocity" else H


def closed_loop(plant: LinearPlant, controller: ControllerRecord) -> RoadLoop:
    """``u = K y`` (``controller``) closed on ``plant``, whose disturbance inputs are the wheels' road
    velocities (a family's road plant): :func:`~workbench.control.stationary.closed_loop_matrices`, the
    plant's performance outputs."""
    from workbench.control.stationary import closed_loop_matrices

    A, B, C = closed_loop_matrices(plant, controller.A, controller.B, controller.C, controller.D)
    return RoadLoop(A, B, C, np.zeros((C.shape[0], B.shape[1])), plant.outputs, "velocity")


def road_patterns(wheelbase: float, half_tracks: tuple[float, float] | None = None) -> dict[str, np.ndarray]:
    """The elevation at each wheel per unit of each pattern (module docstring): wheels ``(front, rear)``
    for ``half_tracks = None``, else ``(FL, FR, RL, RR)`` with the front and rear half tracks ``t_f, t_r``
    (m) and a roll pattern."""
    L = float(wheelbase)
    if half_tracks is None:
        return {"heave": np.ones(2), "pitch": np.array([-L / 2, L / 2])}
    tf, tr = (float(t) for t in half_tracks)
    return {"heave": np.ones(4), "pitch": np.array([-L / 2, -L / 2, L / 2, L / 2]),
            "roll": np.array([tf, -tf, tr, -tr])}


def pattern_responses(loop: RoadLoop, outputs: Mapping[str, str], patterns: Mapping[str, np.ndarray],
                      freq: np.ndarray) -> dict[str, np.ndarray]:
    """The complex ``h(jω) p`` on ``freq`` (Hz) for each pattern name to output ``outputs`` (e.g.
    ``{"heave": "heave_accel"}``) with the pattern ``patterns[name]``."""
    names = list(outputs)
    H = loop.elevation_response([outputs[n] for n in names], freq)
    return {n: H[:, i, :] @ np.asarray(patterns[n], dtype=float) for i, n in enumerate(names)}


def transmissibilities(loop: RoadLoop, outputs: Mapping[str, str], patterns: Mapping[str, np.ndarray],
                       freq: np.ndarray) -> dict[str, np.ndarray]:
    """``|h(jω) p|`` of :func:`pattern_responses`."""
    return {n: np.abs(h) for n, h in pattern_responses(loop, outputs, patterns, freq).items()}


def psd(loop: RoadLoop, output: str, elevation_csd: ElevationCsd, freq: np.ndarray) -> np.ndarray:
    """One-sided PSD per Hz of ``output`` on ``freq`` (Hz) on a road whose wheels' elevations have the CSD
    ``elevation_csd(ω)`` (one-sided per rad/s, ``(n_ω, n_wheels, n_wheels)``). ``ValueError`` for a loop
    that is not stable (:func:`spectral.psd`)."""
    i = loop.row(output)

    def csd(omega: np.ndarray) -> np.ndarray:
        s = elevation_csd(omega)
        return omega[:, None, None] ** 2 * s if loop.road == "velocity" else s

    omega = 2 * np.pi * np.asarray(freq, dtype=float)
    return 2 * np.pi * spectral.psd(loop.A, loop.B, loop.C[i:i + 1], loop.D[i:i + 1], csd, omega)[..., 0]


def iso_weighted(spectrum: np.ndarray, freq: np.ndarray, weighting: str = "Wk") -> np.ndarray:
    """A PSD on ``freq`` (Hz) through the ISO 2631-1 frequency weighting ``weighting``: ``S |W(j2πf)|²``."""
    return np.asarray(spectrum) * np.abs(iso2631.frequency_weighting(weighting, freq)) ** 2


@dataclass(frozen=True, eq=False)
class RideViews:
    """One design's views on ``freq`` (Hz) of a car on ``wheels`` wheels: the vertical seat acceleration
    PSD, unweighted (``seat``) and Wk-weighted (``seat_wk``), ((m/s²)²/Hz), the transmissibility of
    each pattern (1/s²) and, when known, its complex response ``h(jω) p`` (1/s²; None: magnitudes only)."""

    freq: np.ndarray
    wheels: int
    seat: np.ndarray
    seat_wk: np.ndarray
    transmissibility: Mapping[str, np.ndarray]
    response: Mapping[str, np.ndarray] | None = None


def views(loop: RoadLoop, seat: str, body: Mapping[str, str], patterns: Mapping[str, np.ndarray],
          elevation_csd: ElevationCsd, freq: np.ndarray = FREQ) -> RideViews:
    """The :class:`RideViews` of ``loop``: the PSD of its output ``seat`` on the road ``elevation_csd``
    (Wk-weighted, ISO 2631-1 vertical seated), the complex response and transmissibility of each pattern
    to its body acceleration ``body[pattern]``."""
    seat_psd = psd(loop, seat, elevation_csd, freq)
    response = pattern_responses(loop, body, patterns, freq)
    magnitude = {n: np.abs(h) for n, h in response.items()}
    return RideViews(np.asarray(freq, dtype=float), loop.B.shape[1], seat_psd,
                     iso_weighted(seat_psd, freq, "Wk"), magnitude, response)


_TRANSMISSIBILITY = {  # pattern: (name, ratio, what the pattern is)
    "heave": ("Heave", "z̈ / r", "the same road elevation under {wheels}"),
    "pitch": ("Pitch", "θ̈ / θ_r", "road pitch θ_r = (r_rear − r_front) / L"),
    "roll": ("Roll", "φ̈ / φ_r", "road roll φ_r = (r_left − r_right) / track, both axles"),
}


def plots(designs: Mapping[str, RideViews], road: str, *, unweighted: bool = True, note: str = "",
          colors: Mapping[str, str] | None = None) -> list[LinePlot | BodePlot]:
    """The figures of the designs' views (all on one ``freq`` and car): the Wk-weighted seat PSD on
    ``road`` (e.g. ``"at 20 m/s"``), the unweighted one if ``unweighted``, then one transmissibility per
    pattern: a Bode diagram over ω = 2π f (rad/s) when the views have their complex responses, else the
    magnitude over f; ``note`` ends every caption."""
    first = next(iter(designs.values()))
    freq = first.freq
    wheels = "all four wheels" if first.wheels == 4 else "both wheels"
    psd_axes = {"xlabel": "frequency (Hz)", "ylabel": "PSD ((m/s²)²/Hz)", "colors": colors}
    out: list[LinePlot | BodePlot] = [
        LinePlot(f"Wk-weighted vertical seat acceleration PSD {road} (ISO 2631-1){note}",
                 curves_of(freq, {d: v.seat_wk for d, v in designs.items()}), **psd_axes)]
    if unweighted:
        out.append(LinePlot(f"Unweighted vertical seat acceleration PSD {road}{note}",
                            curves_of(freq, {d: v.seat for d, v in designs.items()}), **psd_axes))
    for name in PATTERNS:
        if name not in first.transmissibility:
            continue
        title, ratio, pattern = _TRANSMISSIBILITY[name]
        pattern = pattern.format(wheels=wheels)
        if first.response is not None:
            out.append(BodePlot(f"{title} transmissibility {ratio}, {pattern}: magnitude and phase over "
                                f"ω = 2π f{note}", 2 * np.pi * freq,
                                {d: v.response[name] for d, v in designs.items()}, unit="s⁻²",
                                colors=colors))
        else:
            out.append(LinePlot(f"{title} transmissibility |{ratio}|, {pattern}{note}",
                                curves_of(freq, {d: v.transmissibility[name] for d, v in designs.items()}),
                                xlabel="frequency (Hz)", ylabel=f"|{ratio}| (1/s²)", colors=colors))
    return out
