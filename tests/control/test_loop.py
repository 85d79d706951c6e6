"""The actuated quarter car and its closed loop against python-control's own interconnection."""

import control
import numpy as np
import pytest

from workbench.control.interconnect import actuator_nominal
from workbench.control.loop import LOOP_OUTPUTS, actuated_quarter_car, closed_loop
from workbench.control.plant import QuarterCarParams, quarter_car

OMEGA = (0.3, 4.0, 22.97, 56.27, 300.0)


@pytest.mark.parametrize("params", [QuarterCarParams.reference(), QuarterCarParams.book()])
def test_actuated_car_is_the_car_in_series_with_the_actuator(params):
    g, car, act = actuated_quarter_car(params), quarter_car(params), actuator_nominal()
    for w in OMEGA:
        G, Gc, a = g(1j * w), car(1j * w), complex(act(1j * w))
        np.testing.assert_allclose(G[:3, 0], Gc[:, 0], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(G[:3, 1], Gc[:, 1] * a, rtol=1e-12, atol=1e-14)
        assert G[4, 1] == pytest.approx(a, rel=1e-12)
        # tyre deflection xw - r = xb - sd - r
        assert G[3, 0] == pytest.approx(Gc[0, 0] - Gc[1, 0] - 1.0, rel=1e-12, abs=1e-14)


def test_passive_loop_moves_with_a_constant_road():
    np.testing.assert_allclose(closed_loop(None).dcgain().ravel(), [1, 0, 0, 0, 0], atol=1e-12)


def test_closed_loop_matches_python_control_interconnect():
    k = control.ss([[-10.0]], [[1.0, 0.2]], [[3.0]], [[0.5, -0.1]])
    g = actuated_quarter_car()
    plant = control.ss(g.A, g.B, g.C, g.D, inputs=["r", "u"], outputs=list(LOOP_OUTPUTS))
    ctrl = control.ss(k.A, k.B, k.C, k.D, inputs=["sd", "ab"], outputs=["u"])
    ref = control.interconnect([plant, ctrl], inplist=["r"], outlist=list(LOOP_OUTPUTS))
    cl = closed_loop(k)
    for w in OMEGA:
        np.testing.assert_allclose(cl(1j * w), ref(1j * w), rtol=1e-10, atol=1e-12)


def test_controller_of_the_wrong_shape_is_refused():
    with pytest.raises(ValueError, match="2 inputs"):
        closed_loop(control.ss([], [], [], [[1.0]]))
