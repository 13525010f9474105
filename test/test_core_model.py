"""Ship model, frames and plant integrator (pure core, no ROS)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from ship_core.frames import (measured_yaw, ned_to_enu_pose, quaternion_from_yaw, wrap_angle,
                              yaw_from_quaternion)
from ship_core.limits import ActuatorLimits
from ship_core.model import accelerations, inverse_dynamics, ShipParams
from ship_plant.plant import Current, Disturbance, make_derivative, Plant, ShipState

P = ShipParams()
RNG = np.random.default_rng(7)


def matrix_form(p, nu, tau_u, tau_r):
    """nu_dot = M^-1 (tau - C(nu) nu - D nu) with the matrices of eq. (3) written out."""
    u, v, r = nu
    m = np.diag([p.m11, p.m22, p.m33])
    c = np.array([[0, 0, -p.m22 * v], [0, 0, p.m11 * u], [p.m22 * v, -p.m11 * u, 0]])
    d = np.diag([p.d11, p.d22, p.d33])
    return np.linalg.solve(m, np.array([tau_u, 0.0, tau_r]) - c @ nu - d @ nu)


@pytest.mark.parametrize('seed', range(5))
def test_accelerations_equal_the_matrix_form_of_eq3(seed):
    nu = RNG.normal(size=3)
    tau_u, tau_r = RNG.normal(size=2) * 50
    np.testing.assert_allclose(accelerations(P, *nu, tau_u, tau_r),
                               matrix_form(P, nu, tau_u, tau_r), rtol=1e-12, atol=1e-12)


def test_inverse_dynamics_inverts_the_model():
    u, v, r, du, dr = RNG.normal(size=5)
    tau_u, tau_r = inverse_dynamics(P, u, v, r, du, dr)
    a = accelerations(P, u, v, r, tau_u, tau_r)
    np.testing.assert_allclose([a[0], a[2]], [du, dr], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize('yaw', [0.0, 1.0, -2.5, math.pi, 3 * math.pi / 2, 7.0])
def test_quaternion_round_trip_and_wrap(yaw):
    q = quaternion_from_yaw(yaw)
    assert math.isclose(sum(c * c for c in q), 1.0, rel_tol=1e-15)
    assert abs(wrap_angle(yaw_from_quaternion(*q) - yaw)) < 1e-12
    assert -math.pi < measured_yaw(yaw) <= math.pi


def test_ned_to_enu_pose():
    # 10 m north, 5 m east, heading east (90 deg clockwise from north) -> yaw 0 in ENU.
    x, y, yaw = ned_to_enu_pose(10.0, 5.0, math.pi / 2)
    assert (x, y) == (5.0, 10.0) and abs(yaw) < 1e-15
    assert math.isclose(ned_to_enu_pose(0.0, 0.0, 0.0)[2], math.pi / 2)


def test_wrap_angle_interval():
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(math.pi) == math.pi
    assert math.isclose(wrap_angle(2 * math.pi + 0.1), 0.1)
    assert math.isclose(wrap_angle(-3 * math.pi / 2), math.pi / 2)


def _reference_solution(dist, state0, tau, t_end):
    f = make_derivative(P, dist)
    sol = solve_ivp(lambda t, s: f(t, s, *tau), (0, t_end), state0, rtol=1e-12, atol=1e-12,
                    method='DOP853')
    return sol.y[:, -1]


@pytest.mark.parametrize('dist', [Disturbance(), Disturbance(drag_u=0.05, drag_v=0.05),
                                  Disturbance(current=Current(0.2, 1.0, 0.05, 100.0),
                                              force_y=3.0, moment_z=-1.0)])
def test_rk4_converges_with_fourth_order(dist):
    s0 = ShipState(0.12, 2.5, 0.3, 0.2, -0.05, 0.1)
    tau = (30.0, 5.0)
    exact = _reference_solution(dist, s0.as_tuple(), tau, 10.0)
    errors = []
    for substeps in (1, 2, 4):
        plant = Plant(P, s0, period=0.5, substeps=substeps, disturbance=dist)
        for _ in range(20):
            plant.step(*tau)
        errors.append(np.abs(np.array(plant.state) - exact).max())
    assert errors[2] < 1e-5
    # Halving the step divides the error by ~16 for a 4th-order method.
    assert errors[0] / errors[1] > 12 and errors[1] / errors[2] > 12


def test_drag_lowers_the_steady_surge_speed():
    for drag, expected in ((0.0, 70.0 / P.d11), (0.05, 70.0 / (P.d11 + 0.05))):
        plant = Plant(P, ShipState(), 0.1, disturbance=Disturbance(drag_u=drag))
        for _ in range(3000):
            plant.step(70.0, 0.0)
        assert math.isclose(plant.state[3], expected, rel_tol=1e-9)


def test_ship_drifts_with_a_constant_current():
    cur = Current(speed=0.1, direction=0.7)
    vx, vy = 0.1 * math.cos(0.7), 0.1 * math.sin(0.7)
    psi = 0.3  # start at rest relative to the water: nu = R^T V_c
    u0 = math.cos(psi) * vx + math.sin(psi) * vy
    v0 = -math.sin(psi) * vx + math.cos(psi) * vy
    plant = Plant(P, ShipState(0, 0, psi, u0, v0, 0), 0.1, disturbance=Disturbance(current=cur))
    for _ in range(1000):
        plant.step(0.0, 0.0)
    x, y, psi_end, _, _, r = plant.state
    np.testing.assert_allclose([x, y, psi_end, r], [vx * 100, vy * 100, psi, 0.0], atol=1e-9)


def test_saturation_clips_and_reports():
    lim = ActuatorLimits(tau_u_max=10.0, tau_r_max=2.0)
    assert lim.clip(20.0, -5.0) == (10.0, -2.0, True)
    assert lim.clip(5.0, 1.0) == (5.0, 1.0, False)
    plant = Plant(P, ShipState(), 0.1, limits=lim)
    assert plant.step(1e6, -1e6) == (10.0, -2.0, True)


@pytest.mark.parametrize('bad', [float('nan'), float('inf'), -float('inf')])
def test_plant_refuses_non_finite_commands(bad):
    plant = Plant(P, ShipState(1, 2, 3, 0.1, 0.2, 0.3), 0.1)
    before = plant.state
    with pytest.raises(ValueError, match='non-finite'):
        plant.step(bad, 0.0)
    assert plant.state == before and plant.k == 0
