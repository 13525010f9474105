"""Backstepping controller: exact derivatives, closed-loop error dynamics (pure core)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from ship_controller.backstepping import BacksteppingController, Gains
from ship_core.limits import ActuatorLimits
from ship_core.model import ShipParams
from ship_planner.paths import Sinusoid
from ship_planner.planner import (gamma_rate, initial_gamma, path_kinematics, reference_at,
                                  ReferenceInitial)
from ship_plant.plant import Disturbance, make_derivative

P = ShipParams()
PATH = Sinusoid()
INIT = ReferenceInitial(u_r=0.3, v_r=0.03)


def continuous_loop(derivative, t_end=30.0, state0=(0.12, 2.5, 0.0, 0.0, 0.0, 0.0)):
    """Run the loop with the law evaluated continuously (no hold), integrated tightly."""
    ctl = BacksteppingController(P, Gains(derivative=derivative))
    f = make_derivative(P, Disturbance())

    def command(t, z):
        ref = reference_at(P, path_kinematics(PATH, t), t, z[0])
        return ctl.compute(*z[1:], ref)

    def rhs(t, z):
        c = command(t, z)
        return [gamma_rate(P, path_kinematics(PATH, t), z[0]), *f(t, z[1:], c.tau_u, c.tau_r)]

    z0 = [initial_gamma(P, PATH, 0.0, INIT), *state0]
    sol = solve_ivp(rhs, (0.0, t_end), z0, rtol=1e-12, atol=1e-12, dense_output=True,
                    method='DOP853')

    def diag(t):
        return command(t, sol.sol(t)).diag

    diag.reference = lambda t: reference_at(P, path_kinematics(PATH, t), t, sol.sol(t)[0])
    return diag


def fd(series, t, h=1e-4):
    return (np.asarray(series(t + h)) - np.asarray(series(t - h))) / (2 * h)


TIMES = [0.5, 1.5, 4.0, 9.0, 17.0, 28.0]


@pytest.fixture(scope='module')
def exact_loop():
    return continuous_loop('exact')


@pytest.mark.parametrize('t', TIMES)
def test_virtual_control_derivatives_match_finite_differences(exact_loop, t):
    d = exact_loop(t)
    num = fd(lambda s: [exact_loop(s).alpha_u, exact_loop(s).alpha_v, exact_loop(s).alpha_r], t)
    np.testing.assert_allclose(num, [d.alpha_u_d, d.alpha_v_d, d.alpha_r_d],
                               rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize('t', TIMES)
def test_exact_law_gives_the_designed_error_dynamics(exact_loop, t):
    """(38): z_u' = -c1 z_u - (R^T X_e)_1 + f_u; (48): z_r' = -c z_r - (psi_e - mu u z_v)."""
    g, mu = Gains(), P.m11 / P.m22
    d = exact_loop(t)
    r_r = exact_loop.reference(t).r
    z_u_d, z_r_d = fd(lambda s: [exact_loop(s).z_u, exact_loop(s).z_r], t)
    ex = -d.alpha_u / (g.k + g.k1)  # alpha_u = -kappa (R^T X_e)_1
    f_u = mu * d.z_v * r_r - g.c4 * d.z_u * d.z_v ** 2
    sigma = -d.alpha_r / g.cr  # alpha_r = -c_r (psi_e - mu u z_v)
    assert abs(z_u_d - (-g.c1 * d.z_u - ex + f_u)) < 1e-6
    assert abs(z_r_d - (-g.c * d.z_r - sigma)) < 1e-6


def test_printed_derivatives_break_the_error_dynamics():
    """With the printed (35)/(47) the z_r dynamics of (48) do not hold while the ship turns."""
    g = Gains()
    loop = continuous_loop('printed', t_end=5.0)
    worst = 0.0
    for t in (0.5, 1.0, 2.0, 4.0):
        d = loop(t)
        z_r_d = fd(lambda s: loop(s).z_r, t)
        worst = max(worst, abs(z_r_d - (-g.c * d.z_r + d.alpha_r / g.cr)))
    assert worst > 1e-3


def test_zero_error_gives_the_feedforward():
    ctl = BacksteppingController(P)
    g0 = initial_gamma(P, PATH, 0.0, INIT)
    for t in (0.0, 37.0, 120.0):
        ref = reference_at(P, path_kinematics(PATH, t), t, g0)
        c = ctl.compute(ref.x, ref.y, ref.psi, ref.u, ref.v, ref.r, ref)
        assert math.isclose(c.tau_u, ref.tau_u, rel_tol=1e-12, abs_tol=1e-12)
        assert math.isclose(c.tau_r, ref.tau_r, rel_tol=1e-12, abs_tol=1e-12)
        assert c.diag.v4 == 0.0


def test_heading_error_is_wrapped():
    ctl = BacksteppingController(P)
    ref = reference_at(P, path_kinematics(PATH, 0.0), 0.0, initial_gamma(P, PATH, 0.0, INIT))
    a = ctl.compute(ref.x, ref.y, ref.psi + 0.1, ref.u, ref.v, ref.r, ref)
    b = ctl.compute(ref.x, ref.y, ref.psi + 0.1 + 2 * math.pi, ref.u, ref.v, ref.r, ref)
    assert math.isclose(a.diag.psi_e, 0.1, rel_tol=1e-12)
    assert math.isclose(b.diag.psi_e, 0.1, rel_tol=1e-9)
    assert math.isclose(a.tau_r, b.tau_r, rel_tol=1e-9)


def test_limits_clip_the_command_and_report_it():
    ctl = BacksteppingController(P, limits=ActuatorLimits(tau_u_max=50.0, tau_r_max=20.0))
    ref = reference_at(P, path_kinematics(PATH, 0.0), 0.0, initial_gamma(P, PATH, 0.0, INIT))
    c = ctl.compute(0.12, 2.5, 0.0, 0.0, 0.0, 0.0, ref)
    assert c.saturated and abs(c.tau_u) <= 50.0 and abs(c.tau_r) <= 20.0
    assert abs(c.diag.tau_r) > 20.0  # the law's own output is kept in the diagnostics
