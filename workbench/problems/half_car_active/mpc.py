"""Constrained MPC of the active half car: :mod:`workbench.control.mpc` on the pitch-plane car.

The prediction model (:func:`prediction_model`) is the car of
:func:`workbench.models.pitch_plane.actuated_state_space` (with its passive dampers; the two actuator
forces act beside them, as in the LTI designs' plants) discretised exactly at the MPC interval ``dt``,
the forces held over each interval (zero-order hold). The forces reach the accelerations directly,
which a :class:`~workbench.control.mpc.DiscreteModel` (``z = C x``) cannot express, so its state is the
car's state and the force held over the last interval, ``ξ_j = (x_j, f_j)`` with ``f_{j+1} = u_j``::

    x_{j+1} = Φ x_j + Γ_u u_j + Γ_w w_j,   f_{j+1} = u_j,   z_j = C x_j + D_u f_j

so ``z_j`` is each output just before the MPC's update at step ``j`` (an acceleration jumps there);
``f`` is in kN in the state (:data:`FORCE_UNIT`).
The road velocities ``w`` (front, rear) are the measured disturbance, held over each interval
(``E0 = Γ_w``); the family measures its MPC without preview (the road ahead is predicted as zero,
``ControlSetup.mpc_preview = False``). Outputs :data:`MODEL_OUTPUTS` in SI; the inputs are the forces in N.

The closed loop (:func:`simulate_mpc`) propagates the car exactly on a finer grid ``h`` (a whole number
of steps per MPC interval and per wheelbase delay ``L / V``, so the rear wheel's road is exactly the
front one's), the MPC acting every ``dt`` from the measured state and the force it applied last.
"""

from __future__ import annotations

import math
import time
from dataclasses import astuple, dataclass

import numpy as np

from workbench.control.mpc import DiscreteModel, LinearMpc, MpcDesign
from workbench.models import pitch_plane, ride
from workbench.problems.half_car_active.plant import HalfCar

__all__ = ["FORCE_UNIT", "MODEL_OUTPUTS", "MpcRun", "grid", "prediction_model", "simulate_mpc"]

#: Outputs of :func:`prediction_model`: the car's (m/s², rad/s², m/s², m, m, N, N) and the held forces (N).
MODEL_OUTPUTS = ("heave_accel", "pitch_accel", "seat_accel", "travel_front", "travel_rear", "tyre_load_front",
                 "tyre_load_rear", "effort_front", "effort_rear")
_CAR_OUTPUTS = MODEL_OUTPUTS[:7]
#: The held forces' unit in the model's state (N): kN, so that the QP's variables (the states among
#: them) are of like size (m, m/s, kN); in N OSQP needs several times the iterations on the road.
FORCE_UNIT = 1000.0
_ROAD, _FORCE = slice(0, 2), slice(2, 4)  # columns of pitch_plane.ACTUATED_INPUTS


def _car(car: HalfCar) -> tuple[np.ndarray, ...]:
    return tuple(np.asarray(m, dtype=float) for m in pitch_plane.actuated_state_space(*astuple(car)))


def _output_rows(C: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(C_z, D_z)``: :data:`MODEL_OUTPUTS` from the car's state and its four inputs."""
    rows = [pitch_plane.OUTPUTS.index(name) for name in _CAR_OUTPUTS]
    effort = np.zeros((2, D.shape[1]))
    effort[:, _FORCE] = np.eye(2)
    return np.vstack([C[rows], np.zeros((2, C.shape[1]))]), np.vstack([D[rows], effort])


def prediction_model(car: HalfCar, dt: float) -> DiscreteModel:
    """The MPC's prediction model at the interval ``dt`` (module docstring): states
    ``(pitch_plane.STATES, f_front, f_rear)`` (the forces in kN), inputs the two forces (N), the road
    velocities (front, rear) as the disturbance held over the interval, outputs :data:`MODEL_OUTPUTS`."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"the MPC interval dt = {dt!r} s must be finite and > 0")
    A, B, C, D = _car(car)
    phi, gamma = ride.discretise(A, B, dt)
    n = A.shape[0]
    Cz, Dz = _output_rows(C, D)
    return DiscreteModel(A=np.block([[phi, np.zeros((n, 2))], [np.zeros((2, n + 2))]]),
                         B=np.vstack([gamma[:, _FORCE], np.eye(2) / FORCE_UNIT]),
                         C=np.hstack([Cz, FORCE_UNIT * Dz[:, _FORCE]]),
                         outputs=MODEL_OUTPUTS, E0=np.vstack([gamma[:, _ROAD], np.zeros((2, 2))]),
                         F=Dz[:, _ROAD])


def grid(interval: float, delay: float, largest: float) -> int:
    """The fewest sub-steps ``m`` of ``interval`` (s) with ``interval / m <= largest`` whose step divides
    ``delay`` (s) too; ``ValueError`` (one line) if none does down to a step of ``largest / 20``."""
    fewest = max(1, math.ceil(interval / largest - 1e-9))
    for m in range(fewest, 20 * fewest + 1):
        lag = delay * m / interval
        if abs(lag - round(lag)) <= 1e-6 * max(lag, 1.0):
            return m
    raise ValueError(f"the MPC interval {interval:g} s and the wheelbase delay L / V = {delay:g} s have no "
                     "common step; choose dt dividing L / V")


@dataclass(frozen=True)
class MpcRun:
    """A closed-loop run of :func:`simulate_mpc` on the grid ``h``.

    Attributes
    ----------
    t
        Time (s), ``(N,)``.
    signals
        :data:`MODEL_OUTPUTS` → ``(N,)`` at each sample, the forces applied from it on.
    step_time
        Wall time of each MPC step (s).
    iterations
        OSQP iterations per MPC step.
    failures
        MPC steps where OSQP did not report ``solved``; the previous plan's next input was applied.
    """

    t: np.ndarray
    signals: dict[str, np.ndarray]
    step_time: np.ndarray
    iterations: np.ndarray
    failures: int


def simulate_mpc(design: MpcDesign, car: HalfCar, road_velocity: np.ndarray, h: float) -> MpcRun:
    """The MPC ``design`` on the car, from rest, on road velocities ``(N, 2)`` (front, rear; m/s) held
    over each step ``h`` (s); ``design.dt`` must be a whole number of steps ``h``.

    The car is propagated exactly (zero-order hold of the road velocities and the forces); every
    ``design.dt`` the MPC solves its QP from the state ``(x, f)`` (the force applied last) with the road
    ahead predicted as zero.
    """
    m = round(design.dt / h)
    if m < 1 or abs(m * h - design.dt) > 1e-9 * design.dt:
        raise ValueError(f"the MPC interval {design.dt:g} s is not a whole number of steps h = {h:g} s")
    w = np.asarray(road_velocity, dtype=float)
    mpc = LinearMpc(prediction_model(car, design.dt), design.options)
    A, B, C, D = _car(car)
    phi, gamma = ride.discretise(A, B, h)
    Cz, Dz = _output_rows(C, D)
    n_steps, n = w.shape[0], A.shape[0]
    x, u = np.zeros(n), np.zeros(2)
    y = np.empty((n_steps, len(MODEL_OUTPUTS)))
    step_time, iterations, failures = [], [], 0
    plan, since = None, 0
    for k in range(n_steps):
        if k % m == 0:
            start = time.perf_counter()
            new = mpc.step(np.concatenate([x, u / FORCE_UNIT]), u)
            step_time.append(time.perf_counter() - start)
            iterations.append(new.iterations)
            if new.solved:
                plan, since = new, 0
                u = new.u[0].copy()
            else:
                failures += 1
                since += 1
                if plan is not None:
                    u = plan.u[min(since, plan.u.shape[0] - 1)].copy()
        inputs = np.concatenate([w[k], u])
        y[k] = Cz @ x + Dz @ inputs
        x = phi @ x + gamma @ inputs
    return MpcRun(h * np.arange(n_steps), {name: y[:, i] for i, name in enumerate(MODEL_OUTPUTS)},
                  np.asarray(step_time), np.asarray(iterations), failures)
