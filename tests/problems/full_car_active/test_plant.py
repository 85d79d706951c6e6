"""The full-car plants: the inertia LFT against the perturbed car, the warp split against the unreduced car,
the road model against the two-track CSD, and the weighted open loop against the car solved directly with
python-control's Padé delay."""

from __future__ import annotations

import control
import numpy as np
import pytest

from workbench.models import full_car, road_tracks
from workbench.problems import full_car_ride
from workbench.problems.full_car_active import family
from workbench.problems.full_car_active import plant as P

VALUES = {p.name: p.default for p in family.FullCarActive.parameters}
CAR = full_car_ride.car(VALUES)
SPREADS = (0.2, 0.15, 0.25)
OMEGA = np.array([0.3, 2.0, 7.5, 20.0, 63.0, 150.0])  # rad/s: below, at and above the body and wheel modes


def _closed_upper(core: control.StateSpace, delta: np.ndarray) -> tuple[np.ndarray, ...]:
    """``F_u(core, Δ)`` by the formula: ``w_Δ = (I − Δ D11)⁻¹ Δ (C1 x + D12 u)``."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (core.A, core.B, core.C, core.D))
    k = delta.shape[0]
    gain = np.linalg.solve(np.eye(k) - delta @ D[:k, :k], delta)
    C1, D12 = C[:k], D[:k, k:]
    return (A + B[:, :k] @ gain @ C1, B[:, k:] + B[:, :k] @ gain @ D12, C[k:] + D[k:, :k] @ gain @ C1,
            D[k:, k:] + D[k:, :k] @ gain @ D12)


@pytest.mark.parametrize("deltas", [(1.0, -1.0, 0.5), (-0.7, 0.3, -1.0)])
def test_closing_the_lft_gives_the_perturbed_car(deltas: tuple[float, float, float]) -> None:
    """``F_u(car_lft, diag(δ))`` equals ``actuated_state_space`` of the car at ``m_s (1 + s δ)`` etc.
    (same state coordinates, so the matrices compare directly; round-off of a 15-state solve: 1e-9
    relative to the largest entry); a wrong sign of one Δ column misses by the perturbation itself."""
    core = P.car_lft(CAR, SPREADS)
    n = len(P.INERTIA_BLOCKS)
    A, B, C, D = _closed_upper(core, np.diag(deltas))
    A0, B0, C0, D0 = (np.asarray(m, dtype=float) for m in full_car.actuated_state_space(
        P.perturbed(CAR, deltas, SPREADS)))
    rows = slice(0, len(full_car.OUTPUTS))
    for got, want in ((A, A0), (B, B0), (C[rows], C0), (D[rows], D0)):
        assert np.max(np.abs(got - want)) <= 1e-9 * np.max(np.abs(want))
    wrong = control.ss(core.A, core.B.copy(), core.C, core.D.copy())
    wrong.B[:, 1] *= -1  # the pitch moment's column with the wrong sign
    wrong.D[:, 1] *= -1
    Aw, _, _, _ = _closed_upper(wrong, np.diag(deltas))
    shift = np.max(np.abs(A0 - np.asarray(full_car.actuated_state_space(CAR)[0])))  # what Δ changes
    assert np.max(np.abs(Aw - A0)) > 1e-2 * shift
    assert core.D[:n, :n] == pytest.approx(-np.diag(SPREADS), abs=1e-12)  # D11 = −diag(s)


def test_the_warp_split_reproduces_the_unreduced_car() -> None:
    """``lᵀ A = 0``, ``A p = 0``, ``lᵀ B_F = 0``; the reduced car (Hurwitz) with ``ξ = lᵀ B_road ṙ / jω``
    has the unreduced car's frequency response from the road velocities and forces (solves at six
    frequencies: 1e-9 relative)."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in full_car.actuated_state_space(CAR))
    split = P.warp_split(CAR)
    scale = np.max(np.abs(A))
    assert np.max(np.abs(split.left @ A)) < 1e-12 * scale and np.max(np.abs(A @ split.right)) < 1e-12 * scale
    assert np.max(np.abs(split.left @ B[:, 4:])) < 1e-15
    red = P.reduced_car(control.ss(A, B, C, D), split)
    assert np.max(np.linalg.eigvals(red.A).real) < -1.0  # the body modes' damping, −1.16 1/s
    for w in OMEGA:
        full = C @ np.linalg.solve(1j * w * np.eye(15) - A, B) + D
        reduced = red.C @ np.linalg.solve(1j * w * np.eye(14) - red.A, red.B) + red.D
        xi = np.r_[split.warp_input / (1j * w), np.zeros(4)]
        got = reduced[:, 1:] + np.outer(reduced[:, 0], xi)
        assert np.max(np.abs(got - full)) <= 1e-9 * np.max(np.abs(full))


def test_road_model_has_the_two_track_csd_with_first_order_coherency() -> None:
    """``(1/π) G Gᴴ`` of the road model (unit two-sided white inputs → one-sided per rad/s) has the ISO 8608
    track PSD on its diagonal (1e-12), the left/right coherency ``ω_c² / (ω² + ω_c²)``, which is ½ where
    the isotropic one is (1e-10), and the Padé delay front to rear, within its 2.9e-5 up to 5 Hz."""
    v = {**VALUES, "speed": 20.0}
    rm = family.road_model(v)
    model = P.road_model(rm, P.warp_split(CAR))
    track = 0.5 * (VALUES["front_track"] + VALUES["rear_track"])
    spectrum = road_tracks.iso8608_road("C")
    omega = 2 * np.pi * np.array([0.1, 0.5, 1.0, 2.0, 5.0])
    exact = road_tracks.velocity_csd(omega, 20.0, spectrum, "full", track_width=track, wheelbase=2.814,
                                     model="identical")
    for k, w in enumerate(omega):
        G = model(1j * w)[:4]
        S = G @ G.conj().T / np.pi
        assert np.diag(S).real == pytest.approx(np.diag(exact[k]).real, rel=1e-12)
        assert S[0, 1].real / S[0, 0].real == pytest.approx(rm.coherency(w), rel=1e-10)
        assert abs(S[2, 0] / S[0, 0] - np.exp(-1j * w * rm.delay)) < 2.9e-5
    n_half = rm.cutoff / (2 * np.pi * 20.0)
    assert road_tracks.coherency(spectrum, n_half, track)[()] == pytest.approx(0.5, abs=1e-10)
    assert rm.coherency(rm.cutoff) == pytest.approx(0.5, abs=1e-15)


def _weights(measurements: tuple[str, ...] = ("travel_FL", "travel_RR", "roll_rate")) -> P.FullCarWeights:
    v = {**VALUES, "measurements": ", ".join(measurements)}
    return family.weights(v)


@pytest.mark.parametrize("delayed", [True, False])
def test_open_loop_equals_the_car_solved_directly(delayed: bool) -> None:
    """``P``'s road → weighted outputs and force → measurements equal the unreduced car
    (``actuated_state_space``, solved at each ω) times the road shaping and the weights, the rear road
    through ``control.pade`` of the same order (1e-8 relative); without the delay it misses by far more."""
    v = {**VALUES, "speed": 20.0}
    rm = family.road_model(v)
    w = _weights()
    G = P.generalised_plant(CAR, rm, w)
    A, B, C, D = (np.asarray(m, dtype=float) for m in full_car.actuated_state_space(CAR))
    num, den = control.pade(rm.delay, rm.pade_order)
    pade = control.tf(num, den)
    g, wc = np.sqrt(rm.intensity / 2), rm.cutoff
    o = {name: k for k, name in enumerate(full_car.OUTPUTS)}
    weights = dict(zip(P.PERFORMANCE, w.performance(), strict=True))
    worst = 0.0
    for x in OMEGA:
        s = 1j * x
        H = C @ np.linalg.solve(s * np.eye(15) - A, B) + D
        R = complex(pade(s)) if delayed else 1.0
        mean, half = g * (s + np.sqrt(2) * wc) / (s + wc), g * s / (s + wc)
        road = np.array([[mean, half], [mean, -half], [R * mean, R * half], [R * mean, -R * half]])
        P_of = G(s)
        for row in ("heave_accel", "roll_accel", "travel_FR", "tyre_load_RL"):
            wgt = weights[row]
            wgt = complex(wgt(s)) if isinstance(wgt, control.TransferFunction) else wgt
            want = wgt * H[o[row], :4] @ road
            got = P_of[G.output_labels.index(f"weighted_{row}"), :2]
            worst = max(worst, float(np.max(np.abs(got - want)) / np.max(np.abs(want))))
        # force → measured travel and roll rate (no road, no weights)
        got = P_of[G.output_labels.index("travel_FL"), 5:]
        assert got == pytest.approx(H[o["travel_FL"], 4:], rel=1e-8, abs=1e-14)
    if delayed:
        assert worst < 1e-8
    else:
        assert worst > 1e-2


def test_pade_error_of_the_default_order() -> None:
    """The module docstring's figures: order 6 at L = 2.814 m, V = 20 m/s is within 2.9e-5 of e^{-jωτ} up to
    5 Hz (and worse than 1e-2 at 10 Hz: the reason the metrics use the exact delay)."""
    tau = 2.814 / 20.0
    num, den = control.pade(tau, P.PADE_ORDER)
    pade = control.tf(num, den)
    omega = 2 * np.pi * np.linspace(0.01, 5.0, 400)
    err = np.abs(np.array([complex(pade(1j * x)) for x in omega]) - np.exp(-1j * omega * tau))
    assert err.max() < 2.9e-5
    assert abs(complex(pade(2j * np.pi * 10.0)) - np.exp(-2j * np.pi * 10.0 * tau)) > 1e-2


def test_bad_plant_inputs_raise_one_line() -> None:
    with pytest.raises(ValueError, match="spread of sprung_mass"):
        P.car_lft(CAR, (1.0, 0.2, 0.2))
    with pytest.raises(ValueError, match="pade_order"):
        P.RoadModel(1e-4, 10.0, 0.1, 0)
    with pytest.raises(ValueError, match="unknown measurement"):
        P.road_plant(CAR, ("yaw_rate",))
