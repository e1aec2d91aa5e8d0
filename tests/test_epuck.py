import numpy as np

from swarmforage import epuck


def test_eq2_hand_values_code_convention():
    # Vx = 0.05 m/s, omega = 1 rad/s: (2*0.05 +- 0.051) / 0.041
    left, right = epuck.wheel_speeds(np.array(0.05), np.array(1.0))
    assert np.isclose(left, (0.1 + 0.051) / 0.041)
    assert np.isclose(right, (0.1 - 0.051) / 0.041)


def test_eq2_text_convention_swaps_wheels():
    left, right = epuck.wheel_speeds(np.array(0.05), np.array(1.0), left_gets_plus=False)
    assert np.isclose(right, (0.1 + 0.051) / 0.041)
    assert np.isclose(left, (0.1 - 0.051) / 0.041)


def test_clamp_at_max_wheel_speed():
    w = epuck.wheel_speeds(np.array([0.127, 0.0]), np.array([20.0, -50.0]))
    assert np.all(np.abs(w) <= 6.24)
    assert w[0, 0] == 6.24 and w[1, 1] == 6.24 and w[1, 0] == -6.24


def test_body_velocity_inverts_eq2():
    vx, omega = np.array(0.03), np.array(0.7)
    v, w = epuck.body_velocity(epuck.wheel_speeds(vx, omega))
    assert np.isclose(v, vx)
    # Code convention: positive omega turns clockwise, i.e. negative world turn rate.
    assert np.isclose(w, -omega)
