"""Paths, reference planner (both formulations) and feedforward (pure core, no ROS)."""

from dataclasses import dataclass
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from ship_core.config import ConfigError
from ship_core.frames import wrap_angle
from ship_core.model import ShipParams
from ship_planner.paths import Circle, Line, Path, Sinusoid
from ship_planner.planner import (check_feasible, gamma_rate, initial_gamma, path_kinematics,
                                  Planner, PlannerError, reference_at, ReferenceInitial,
                                  SwitchedPlanner)
from ship_plant.plant import Disturbance, make_derivative

P = ShipParams()
PAPER_INIT = ReferenceInitial(u_r=0.3, v_r=0.03)
PATHS = [Sinusoid(), Line(speed=0.4, heading=0.5), Circle(radius=15.0, speed=0.3),
         Circle(radius=30.0, speed=0.5, clockwise=True, phase=1.0)]


def fd(f, t, h=1e-4):
    return (np.asarray(f(t + h)) - np.asarray(f(t - h))) / (2 * h)


@pytest.mark.parametrize('path', PATHS, ids=lambda p: p.kind)
def test_path_derivatives_match_finite_differences(path):
    for t in (0.0, 13.7, 101.0):
        d = np.array(path.derivatives(t))
        num = fd(path.derivatives, t)
        # Each derivative is the finite difference of the one before it.
        np.testing.assert_allclose(num[[0, 1, 2, 4, 5, 6]], d[[1, 2, 3, 5, 6, 7]],
                                   rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize('path', PATHS, ids=lambda p: p.kind)
def test_path_kinematics_derivatives_eq_5_to_8(path):
    for t in (3.0, 52.0, 200.0):
        k = path_kinematics(path, t)
        num = fd(lambda s: [path_kinematics(path, s).vp, path_kinematics(path, s).vp_d,
                            np.unwrap([path_kinematics(path, t).beta,
                                       path_kinematics(path, s).beta])[1],
                            path_kinematics(path, s).beta_d], t)
        np.testing.assert_allclose(num, [k.vp_d, k.vp_dd, k.beta_d, k.beta_dd],
                                   rtol=1e-5, atol=1e-9)


def test_paper_initial_reference_and_corrected_heading():
    ref = Planner(P, Sinusoid(), 0.02, init=PAPER_INIT).reference()
    assert math.isclose(ref.u, 0.3) and math.isclose(ref.v, 0.03)
    # The printed psi_r(0) = 1.3175 rad contradicts (11)-(12); consistent value:
    assert math.isclose(ref.psi, math.atan2(0.3, 0.03) - math.atan2(0.03, 0.3), rel_tol=1e-12)
    assert abs(ref.psi - 1.3175) > 0.05
    assert math.isclose(ref.r, 0.2, abs_tol=1e-4)  # the printed r_r(0) = 0.2 rad/s


def _gamma_solution(path, t_end, init=PAPER_INIT):
    g0 = initial_gamma(P, path, 0.0, init)
    return solve_ivp(lambda t, g: [gamma_rate(P, path_kinematics(path, t), g[0])],
                     (0.0, t_end), [g0], rtol=1e-12, atol=1e-13, dense_output=True,
                     method='DOP853')


def test_reference_satisfies_the_sway_equation_and_its_derivatives():
    path = Sinusoid()
    sol = _gamma_solution(path, 200.0)

    def ref(t):
        return reference_at(P, path_kinematics(path, t), t, sol.sol(t)[0])

    for t in np.linspace(1.0, 199.0, 25):
        r = ref(t)
        # Sway of eq. (4) with no sway force: m22 v' + d22 v + m11 u r = 0.
        assert abs(P.m22 * r.dv + P.d22 * r.v + P.m11 * r.u * r.r) < 1e-12
        num = fd(lambda s: [ref(s).u, ref(s).v, ref(s).r, np.unwrap([r.psi, ref(s).psi])[1]],
                 t, h=1e-3)
        np.testing.assert_allclose(num, [r.du, r.dv, r.dr, r.r], rtol=1e-5, atol=1e-8)


def _agreement(path, t_a, span, init=PAPER_INIT, formula_sign=1.0):
    """Max |u_r|, |v_r| difference between the formulations over [t_a, t_a + span]."""
    h = 0.002
    pl = Planner(P, path, h, init=init)
    while pl.t < t_a - 1e-9:
        pl.advance()
    r0 = pl.reference()
    sw = SwitchedPlanner(P, path, r0.u, 1 if r0.v > 0 else -1, t0=pl.t)
    if formula_sign != 1.0:
        rate = sw.u_r_rate
        sw.u_r_rate = lambda t, u: formula_sign * rate(t, u)
    err = 0.0
    for _ in range(int(span / h)):
        pl.advance()
        sw.advance(h)
        try:
            u, v, _ = sw.velocities()
        except PlannerError:  # ran into v_r = 0 where the reference does not
            return math.inf, r0.v
        ref = pl.reference()
        err = max(err, abs(u - ref.u), abs(v - ref.v))
    return err, r0.v


@pytest.mark.parametrize('t_a', [5.0, 150.0, 250.0])
def test_switched_and_regular_formulations_agree(t_a):
    # Arcs of both signs of v_r, away from its zero crossings (t = 105.2 s, 209.9 s, ...).
    err, v_r = _agreement(Sinusoid(), t_a, 40.0)
    assert err < 1e-6, (err, v_r)


def test_printed_eq_19_fails_on_ccw_arcs():
    # The paper's (19) is the negative of the correct s = -1 case: on a CCW arc (v_r < 0)
    # the printed formula drives u_r into v_p (a false v_r = 0) within seconds.
    err, v_r = _agreement(Sinusoid(), 150.0, 10.0, formula_sign=-1.0)
    assert v_r < 0 and err > 1e-3


def _open_loop_error(path, t_end, tau_rr_printed=False):
    """Feedforward only, plant started on the reference: max position error over t_end."""
    f = make_derivative(P, Disturbance())
    g0 = initial_gamma(P, path, 0.0, PAPER_INIT)
    r0 = reference_at(P, path_kinematics(path, 0.0), 0.0, g0)

    def rhs(t, z):
        k = path_kinematics(path, t)
        ref = reference_at(P, k, t, z[0])
        tau_r = ref.tau_r
        if tau_rr_printed:  # eq. (20) as printed
            tau_r = P.m33 * ref.dr - (P.m11 - P.m22) / P.m33 * ref.r * ref.u + P.d33 * ref.r
        return [gamma_rate(P, k, z[0]), *f(t, z[1:], ref.tau_u, tau_r)]

    z0 = [g0, r0.x, r0.y, r0.psi, r0.u, r0.v, r0.r]
    ts = np.linspace(0.0, t_end, 601)
    sol = solve_ivp(rhs, (0.0, t_end), z0, t_eval=ts, rtol=1e-11, atol=1e-12, method='DOP853')
    err = [math.hypot(sol.y[1, i] - path.derivatives(t)[0], sol.y[2, i] - path.derivatives(t)[4])
           for i, t in enumerate(ts)]
    return max(err)


def test_open_loop_feedforward_reproduces_the_reference():
    assert _open_loop_error(Sinusoid(), 60.0) < 1e-4


def test_printed_tau_rr_does_not_reproduce_the_reference():
    assert _open_loop_error(Sinusoid(), 60.0, tau_rr_printed=True) > 1e-2


def test_planner_rk4_matches_a_tight_integration():
    sol = _gamma_solution(Sinusoid(), 450.0)
    pl = Planner(P, Sinusoid(), 0.02, init=PAPER_INIT)
    worst = 0.0
    while pl.k < 22500:
        if pl.k % 500 == 0:
            worst = max(worst, abs(pl.gamma - sol.sol(pl.t)[0]))
        pl.advance()
    assert worst < 1e-8


def test_equilibrium_start_has_no_sway_transient():
    path = Circle(radius=20.0, speed=0.3)
    g0 = initial_gamma(P, path, 0.0, ReferenceInitial(equilibrium=True))
    assert abs(gamma_rate(P, path_kinematics(path, 0.0), g0)) < 1e-12


@dataclass(frozen=True)
class Stopping(Path):
    """x = t^2 / 2 - 10 t: the speed reaches zero at t = 10 s."""

    kind = 'stopping'

    def derivatives(self, t):
        return 0.5 * t * t - 10 * t, t - 10.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0


@pytest.mark.parametrize('params, path, message', [
    (ShipParams(m11=250.0), Sinusoid(), 'm11 = m22'),
    (ShipParams(m11=300.0), Sinusoid(), 'unstable for forward motion'),
    (P, Stopping(), 'falls below'),
    (P, Sinusoid(speed_x=0.001, amplitude=10.0, omega=0.03), 'decelerates too hard'),
])
def test_infeasible_references_are_rejected(params, path, message):
    with pytest.raises(ConfigError, match=message):
        check_feasible(params, path, 0.0, 100.0)


def test_inconsistent_initial_velocities_are_rejected():
    with pytest.raises(ConfigError, match=r'must equal the path speed'):
        initial_gamma(P, Sinusoid(), 0.0, ReferenceInitial(u_r=0.3, v_r=0.1))


def test_reference_heading_is_wrapped():
    pl = Planner(P, Circle(radius=10.0, speed=0.5), 0.1, init=ReferenceInitial(equilibrium=True))
    heads = []
    for _ in range(2000):
        heads.append(pl.reference().psi)
        pl.advance()
    assert all(-math.pi < h <= math.pi for h in heads)
    assert max(abs(wrap_angle(b - a)) for a, b in zip(heads, heads[1:])) < 0.1
