"""Robust tracking law: exact derivatives, estimator, guidance, bounds, filter (pure core)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from ship_controller.backstepping import BacksteppingController, LAW_RAISED
from ship_controller.robust import (crab_reference, EstimatorState, lumped_force,
                                    robust_law, RobustController, RobustGains, soft_clip,
                                    yaw_bounds, ZERO_ESTIMATE)
from ship_core.config import ConfigError
from ship_core.frames import wrap_angle
from ship_core.limits import ActuatorLimits
from ship_core.model import ShipParams
from ship_core.reference import Reference
from ship_planner.paths import Line, Sinusoid
from ship_planner.planner import (gamma_rate, initial_gamma, path_kinematics, Planner,
                                  reference_at, ReferenceInitial)
from ship_plant.environment import OdometryNoise, OdometrySensor
from ship_plant.plant import (Current, Disturbance, make_derivative, Plant,
                              ShipState)

P = ShipParams()
PATH = Sinusoid()
INIT = ReferenceInitial(u_r=0.3, v_r=0.03)
LIMITS = ActuatorLimits()
# The design model of the exact-derivative test: a constant current and constant body forces,
# known to the law exactly (the estimator frozen at the truth).
VX, VY = 0.06, -0.04
BU, BV, BR = 3.0, -2.0, 0.5
FROZEN = EstimatorState(VX, VY, BU, BV, BR, 0.01, -0.02, 0.0, 0.0, *(0.0,) * 6, False)
#: The derivative checks run with the paper's sway virtual control at half weight, so that
#: alpha_v and its rate are exercised too (the default weight is 0: alpha_v = 0).
CHECKED = RobustGains(sway_position_weight=0.5)


def continuous_loop(gains=CHECKED, t_end=30.0, state0=(0.12, 2.5, 0.3, 0.1, 0.0, 0.0)):
    """Run the law continuously (no hold) on the plant in current V and forces b, tightly.

    ODE state: planner sideslip, the crab offsets, the ship state.
    """
    dist = Disturbance(current=Current(speed=math.hypot(VX, VY), direction=math.atan2(VY, VX)),
                       force_x=BU, force_y=BV, moment_z=BR)
    f = make_derivative(P, dist)

    def evaluate(t, z):
        ref = reference_at(P, path_kinematics(PATH, t), t, z[0])
        x, y = z[3], z[4]
        crab = crab_reference(P, gains, ref, VX, VY, z[1], z[2], x - ref.x, y - ref.y,
                              FROZEN.integral_x, FROZEN.integral_y)
        est = FROZEN._replace(course_offset=z[1], sideslip_offset=z[2])
        return ref, crab, robust_law(P, gains, LIMITS, *z[3:], ref, crab, ref.dr, est)

    def rhs(t, z):
        _, crab, c = evaluate(t, z)
        return [gamma_rate(P, path_kinematics(PATH, t), z[0]), crab.course_offset_d,
                crab.sideslip_offset_d, *f(t, z[3:], c.tau_u, c.tau_r)]

    z0 = [initial_gamma(P, PATH, 0.0, INIT), 0.2, 0.0, *state0]
    sol = solve_ivp(rhs, (0.0, t_end), z0, rtol=1e-12, atol=1e-12, dense_output=True,
                    method='DOP853')
    return lambda t: evaluate(t, sol.sol(t))


def fd(series, t, h=1e-4):
    return (np.asarray(series(t + h)) - np.asarray(series(t - h))) / (2 * h)


TIMES = [0.5, 1.5, 4.0, 9.0, 17.0, 28.0]


@pytest.fixture(scope='module')
def loop():
    return continuous_loop()


@pytest.mark.parametrize('t', TIMES)
def test_virtual_control_derivatives_match_finite_differences(loop, t):
    d = loop(t)[2].diag
    num = fd(lambda s: [loop(s)[2].diag.alpha_u, loop(s)[2].diag.alpha_v,
                        loop(s)[2].diag.alpha_r], t)
    np.testing.assert_allclose(num, [d.alpha_u_d, d.alpha_v_d, d.alpha_r_d],
                               rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize('t', TIMES)
def test_crab_reference_derivatives_match_finite_differences(loop, t):
    """psi_c' = r_c, u_w' = du_w, v_w' = dv_w, and the crab satisfies the sway equation."""
    crab = loop(t)[1]
    h = 1e-4
    psi_d = wrap_angle(loop(t + h)[1].psi - loop(t - h)[1].psi) / (2 * h)
    u_d, v_d = fd(lambda s: [loop(s)[1].u, loop(s)[1].v], t)
    np.testing.assert_allclose([psi_d, u_d, v_d], [crab.r, crab.du, crab.dv],
                               rtol=1e-5, atol=1e-7)
    sway = P.m22 * crab.dv + P.d22 * crab.v + P.m11 * crab.u * crab.r
    assert abs(sway) < 1e-9


@pytest.mark.parametrize('t', TIMES)
def test_exact_law_gives_the_designed_surge_error_dynamics(loop, t):
    """z_u' = -c1 z_u - (R^T X_e)_1 + f_u, in water-relative variables, under current."""
    g, mu = CHECKED, P.m11 / P.m22
    _, crab, c = loop(t)
    d = c.diag
    z_u_d = fd(lambda s: loop(s)[2].diag.z_u, t)
    ex = -d.alpha_u / (g.k + g.k1)
    f_u = mu * d.z_v * crab.r - g.c4 * d.z_u * d.z_v ** 2
    assert abs(z_u_d - (-g.c1 * d.z_u - ex + f_u)) < 1e-6


#: The robust law with every addition to the paper's law switched off.
AS_PAPER = RobustGains(guidance_gain=0.0, observer_gain=0.0, observer_gain_r=0.0,
                       current_gain=0.0, sway_position_weight=1.0, approach_speed=1e9,
                       align_surge=False, astern_speed=1e9, velocity_filter=math.inf,
                       pose_filter=math.inf, yaw_rate_max=1e9, yaw_accel_max=1e12)


def test_without_estimates_it_is_the_papers_exact_law():
    """V_hat = 0, b_hat = 0, no guidance, filter, bounds: BacksteppingController's command."""
    gains = AS_PAPER
    paper = BacksteppingController(P)
    g0 = initial_gamma(P, PATH, 0.0, INIT)
    rng = np.random.default_rng(3)
    for t in (0.0, 37.0, 120.0):
        ref = reference_at(P, path_kinematics(PATH, t), t, g0)
        ctl = RobustController(P, gains)
        for _ in range(3):
            state = np.array([ref.x, ref.y, ref.psi, ref.u, ref.v, ref.r])
            state += rng.normal(0.0, [0.5, 0.5, 0.2, 0.05, 0.02, 0.05])
            a = paper.compute(*state, ref)
            b = ctl.compute(*state, ref)
            np.testing.assert_allclose([b.tau_u, b.tau_r], [a.tau_u, a.tau_r],
                                       rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(b.diag, a.diag, rtol=1e-9, atol=1e-9)


def closed_loop(path, dist, seconds, gains=RobustGains(), limits=LIMITS, init=INIT,
                state=ShipState(x=0.12, y=2.5), every=None):
    """Run plant, planner and the robust law at 50 Hz; return the controller (and samples)."""
    dt = 0.02
    plant = Plant(P, state, dt, disturbance=dist, limits=limits)
    planner = Planner(P, path, dt, init=init)
    ctl = RobustController(P, gains, limits, dt=dt)
    seen = []
    for k in range(int(round(seconds / dt))):
        ref = planner.reference()
        c = ctl.compute(*plant.state, ref)
        if every is not None:
            seen.append(every(ctl, c, ref, plant))
        plant.step(c.tau_u, c.tau_r)
        planner.advance()
    return ctl, seen, plant, planner


@pytest.mark.parametrize('direction', [-2.5, 0.0, 1.0, 2.2])
def test_observer_converges_to_a_constant_current(direction):
    vx, vy = 0.08 * math.cos(direction), 0.08 * math.sin(direction)
    dist = Disturbance(current=Current(speed=0.08, direction=direction))
    ctl, _, plant, planner = closed_loop(PATH, dist, 200.0)
    e = ctl.estimate
    x, y, psi, u, v, r = plant.state
    # Across the hull the water is the current estimate (it needs the crab angle) ...
    assert abs(-math.sin(psi) * (e.current_x - vx) + math.cos(psi) * (e.current_y - vy)) < 2e-3
    # ... and what the estimate leaves along the hull is in the surge force estimate: the
    # estimator explains the current's forces in every degree of freedom.
    truth = lumped_force(P, psi, u, v, r, vx, vy)
    g_hat = lumped_force(P, psi, u, v, r, e.current_x, e.current_y)
    np.testing.assert_allclose([g_hat[0] + e.bias_u, g_hat[1] + e.bias_v, g_hat[2] + e.bias_r],
                               truth, atol=0.05)
    ref = planner.reference()
    assert math.hypot(plant.state[0] - ref.x, plant.state[1] - ref.y) < 0.01


def test_observer_explains_constant_forces():
    """Constant body forces on a straight path are explained by the estimator.

    The yaw moment and the surge force are estimated as such (they need thrust), the sway
    force as the equivalent current across the hull (it needs a crab angle).
    """
    path = Line(speed=0.3, heading=0.4)
    dist = Disturbance(force_x=4.0, force_y=3.0, moment_z=1.0)
    ctl, _, plant, planner = closed_loop(path, dist, 300.0,
                                         init=ReferenceInitial(equilibrium=True),
                                         state=ShipState(x=0.5, y=-0.5, psi=0.4))
    e = ctl.estimate
    x, y, psi, u, v, r = plant.state
    g_hat = lumped_force(P, psi, u, v, r, e.current_x, e.current_y)
    g_0 = lumped_force(P, psi, u, v, r, 0.0, 0.0)
    explained = (g_hat[0] - g_0[0] + e.bias_u, g_hat[1] - g_0[1] + e.bias_v,
                 g_hat[2] - g_0[2] + e.bias_r)
    np.testing.assert_allclose(explained, (4.0, 3.0, 1.0), atol=0.05)
    # The current estimate is the sway force's equivalent current (3 N / d22), the surge
    # force is not booked as current (it would add 4 N / d11 = 0.057 m/s).
    assert abs(math.hypot(e.current_x, e.current_y) - 3.0 / P.d22) < 2e-3
    ref = planner.reference()
    assert math.hypot(x - ref.x, y - ref.y) < 0.01


def test_anti_windup_keeps_the_integral_bounded_under_tight_limits():
    """Saturated for long: the integral is frozen while saturated and never exceeds its cap."""
    gains = RobustGains(ki=0.01, integral_radius=50.0, integral_max=0.05)
    limits = ActuatorLimits(tau_u_max=8.0, tau_r_max=1.0)
    dist = Disturbance(current=Current(speed=0.1, direction=2.0))

    def sample(ctl, c, ref, plant):
        return c.saturated, ctl.estimate

    ctl, seen, _, _ = closed_loop(PATH, dist, 150.0, gains, limits, every=sample)
    saturated = [s for s, _ in seen]
    assert sum(saturated) > 100  # the limits do bind
    frozen = 0
    for (was_saturated, before), (_, after) in zip(seen, seen[1:]):
        assert math.hypot(after.integral_x, after.integral_y) <= gains.integral_max + 1e-12
        assert all(math.isfinite(v) for v in after[:9])
        assert math.hypot(after.current_x, after.current_y) <= gains.current_max + 1e-12
        if was_saturated:  # frozen: the same level I, on the path's normal of the sample
            assert not after.integrating
            assert math.hypot(after.integral_x, after.integral_y) == pytest.approx(
                math.hypot(before.integral_x, before.integral_y), abs=1e-15)
            frozen += 1
    assert frozen > 100
    assert any(s.integrating for _, s in seen)  # it does integrate when not saturated


def test_the_law_is_deterministic_and_a_failed_call_changes_nothing():
    dist = Disturbance(current=Current(speed=0.05, direction=1.0))
    runs = []
    for _ in range(2):
        _, seen, _, _ = closed_loop(PATH, dist, 20.0,
                                    every=lambda ctl, c, ref, plant: (c, ctl.estimate))
        runs.append(seen)
    assert runs[0] == runs[1]
    ctl = RobustController(P)
    good = Reference(0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 21.0, 0.0)
    ctl.compute(0.1, 0.0, 0.0, 0.3, 0.0, 0.0, good)
    before = (ctl.estimate, ctl.crab, ctl._last)
    # A reference whose sideslip is 90 deg (u_r = 0): the crab reference is singular there.
    bad = good._replace(t=0.02, u=0.0, v=0.3)
    out = ctl.safe_compute(0.1, 0.0, 0.0, 0.3, 0.0, 0.0, bad)
    assert out.failure == LAW_RAISED
    assert (ctl.estimate, ctl.crab, ctl._last) == before


def test_gains_and_periods_are_validated():
    with pytest.raises(ConfigError):
        RobustGains(observer_gain=-1.0)
    with pytest.raises(ConfigError):
        RobustGains(min_water_speed=0.0)
    with pytest.raises(ConfigError):
        RobustController(P, RobustGains(observer_gain=60.0), dt=0.02)
    with pytest.raises(ConfigError):
        RobustController(P, dt=0.0)
    assert RobustController(P).estimate == ZERO_ESTIMATE


def test_a_surge_force_is_no_current():
    """A force along the hull (a head wind, surge-model error) needs thrust, not a crab.

    The paper's path under a constant 6 N surge force: the current estimate stays near zero
    and the heading near the planner's (no phantom current that turns the ship round at the
    path's slow peaks).
    """
    dist = Disturbance(force_x=-6.0)

    def sample(ctl, c, ref, plant):
        return (math.hypot(ctl.estimate.current_x, ctl.estimate.current_y),
                abs(wrap_angle(plant.state[2] - ref.psi)), ref.t)

    ctl, seen, _, _ = closed_loop(PATH, dist, 300.0, every=sample)
    late = [s for s in seen if s[2] >= 100.0]
    assert max(s[0] for s in late) < 5e-3
    assert max(s[1] for s in late) < 0.05
    assert abs(ctl.estimate.bias_u + 6.0) < 0.1


def line_run(speed, offset=0.5, seconds=200.0, heading=0.0, limits=LIMITS, gains=RobustGains(),
             dist=Disturbance()):
    """Return the cross-track errors [m] of a run along +x at speed, started offset beside it."""
    path = Line(speed=speed)
    _, seen, _, _ = closed_loop(path, dist, seconds, gains, limits,
                                init=ReferenceInitial(equilibrium=True),
                                state=ShipState(y=offset, psi=heading, u=speed),
                                every=lambda ctl, c, ref, plant: (plant.state[1], c))
    return np.array([y for y, _ in seen]), [c for _, c in seen]


@pytest.mark.parametrize('speed', [0.3, 1.5, 3.0])
def test_the_cross_track_convergence_does_not_fade_with_speed(speed):
    """Started 0.5 m beside a line: below 5 cm after 200 s, decaying at >= 0.02 1/s."""
    y, _ = line_run(speed)
    assert abs(y[-1]) < 0.05
    k1, k2 = int(50 / 0.02), int(150 / 0.02)
    rate = (math.log(abs(y[k1])) - math.log(abs(y[k2]))) / 100.0
    assert rate >= 0.02, rate
    assert np.abs(y).max() <= 0.5 + 1e-9


def test_a_ship_far_from_the_path_is_captured_and_never_drives_away():
    """200 m off a 1 m/s line, heading away from it: on the path by 120 s + 200 s."""
    y, _ = line_run(1.0, offset=-200.0, seconds=320.0, heading=-math.pi / 2)
    assert np.abs(y).max() < 210.0
    assert np.abs(y[-int(20 / 0.02):]).max() < 0.25


def test_the_yaw_bounds_hold_under_a_yaw_moment_limit():
    """20 N m of yaw moment, a current faster than the path at its peaks: bounded turns.

    The ship turns no faster than tau_r_max / d33 and the law never asks for twice the limit.
    """
    limits = ActuatorLimits(tau_u_max=30.0, tau_r_max=20.0)
    bounds = yaw_bounds(P, RobustGains(), limits)
    assert bounds.rate == pytest.approx(20.0 / P.d33)
    assert bounds.accel == pytest.approx(0.9 * 20.0 / P.m33)
    dist = Disturbance(current=Current(speed=0.06, direction=0.3))

    def sample(ctl, c, ref, plant):
        return plant.state[5], c.diag.tau_r

    _, seen, plant, planner = closed_loop(PATH, dist, 200.0, limits=limits, every=sample)
    assert max(abs(r) for r, _ in seen) <= bounds.rate
    assert max(abs(t) for _, t in seen[1:]) <= 2.0 * limits.tau_r_max
    ref = planner.reference()
    assert math.hypot(plant.state[0] - ref.x, plant.state[1] - ref.y) < 0.25


@pytest.mark.parametrize('limits', [ActuatorLimits(tau_r_max=40.0),
                                    ActuatorLimits(tau_u_max=100.0)])
def test_one_limited_channel_keeps_the_ship_controllable(limits):
    """Only the yaw moment, or only the surge force, limited: 20 m off a line, captured."""
    y, cmds = line_run(1.0, offset=-20.0, seconds=200.0, limits=limits)
    assert np.abs(y).max() < 30.0
    assert abs(y[-1]) < 0.25
    assert max(abs(c.diag.tau_u) for c in cmds) < 1e4  # no runaway surge demand


def test_the_state_filter_keeps_odometry_noise_out_of_the_rudder():
    """With the campaign's largest odometry noise the raw yaw demand grows < 3x."""
    noise = OdometryNoise(position_sigma=0.02, heading_sigma=0.005, velocity_sigma=0.005,
                          yaw_rate_sigma=0.002)
    dist = Disturbance(current=Current(speed=0.05, direction=2.0))
    rms = []
    for sensor in (None, OdometrySensor(noise, seed=3)):
        def sample(ctl, c, ref, plant, sensor=sensor):
            return c.diag.tau_r if ref.t >= 100.0 else None

        plant = Plant(P, ShipState(x=0.12, y=2.5), 0.02, disturbance=dist)
        planner = Planner(P, PATH, 0.02, init=INIT)
        ctl = RobustController(P)
        demand = []
        for _ in range(int(200.0 / 0.02)):
            ref = planner.reference()
            state = plant.state if sensor is None else sensor.measure(plant.state)
            c = ctl.compute(*state, ref)
            if ref.t >= 100.0:
                demand.append(c.diag.tau_r)
            plant.step(c.tau_u, c.tau_r)
            planner.advance()
        rms.append(math.sqrt(np.mean(np.square(demand))))
    assert rms[1] < 3.0 * rms[0], rms


def test_anticipation_centres_the_turn_where_the_current_matches_the_path():
    """A current as fast as the path at its peaks, 30 N / 20 N m: the turn led, not late.

    At the peaks W passes through zero and its course turns through pi at once; following it
    the 20 N m ship turns late (0.32 m off, measured), leading it by anticipation halves that
    (0.16 m).
    """
    limits = ActuatorLimits(tau_u_max=30.0, tau_r_max=20.0)
    dist = Disturbance(current=Current(speed=0.03, direction=0.0))
    worst = []
    for anticipation in (0.0, 1.0):
        def sample(ctl, c, ref, plant):
            return math.hypot(plant.state[0] - ref.x, plant.state[1] - ref.y), ref.t

        _, seen, _, _ = closed_loop(PATH, dist, 300.0, RobustGains(anticipation=anticipation),
                                    limits, every=sample)
        worst.append(max(e for e, t in seen if t >= 100.0))
    assert worst[1] < 0.2, worst
    assert worst[1] < 0.7 * worst[0], worst


def test_without_turning_round_the_ship_goes_astern():
    """max_crab <= pi/2: a current along the path faster than it is met astern.

    The heading reference stays within max_crab (plus the tracking error) of the path's.
    """
    gains = RobustGains(max_crab=1.0)
    dist = Disturbance(current=Current(speed=0.08, direction=0.0))

    def sample(ctl, c, ref, plant):
        return ctl.crab.u, abs(wrap_angle(ctl.crab.psi - ref.psi)), ref.t

    _, seen, _, _ = closed_loop(PATH, dist, 300.0, gains, every=sample)
    late = [s for s in seen if s[2] >= 100.0]
    assert min(s[0] for s in late) < -0.03  # astern through the water
    assert min(s[0] for s in late) >= -gains.astern_speed - 1e-12
    assert max(s[1] for s in late) < gains.max_crab + 0.3


def test_soft_clip():
    assert soft_clip(0.5, 1.0, 0.9) == (0.5, 1.0)
    y, d = soft_clip(1.2, 1.0, 0.9)
    assert 0.9 < y < 1.0 and 0.0 <= d < 1.0
    assert soft_clip(-1.2, 1.0, 0.9)[0] == -y
    h = 1e-6
    x = 0.95
    assert (soft_clip(x + h, 1.0, 0.9)[0] - soft_clip(x - h, 1.0, 0.9)[0]) / (2 * h) == \
        pytest.approx(soft_clip(x, 1.0, 0.9)[1], rel=1e-6)


def test_the_estimator_takes_the_wrench_the_allocation_achieves():
    """With thrusters, a command the propellers cannot make is booked as what they make.

    The Otter asked for 130 N and 50 N m at once: each is within its limit alone, together
    they are not, and yaw first cuts the surge force. The estimator's model must then be
    pushed by the cut surge force, and the integral frozen (the allocation saturated).
    """
    from ship_core.allocation import Allocator
    from ship_sil.vessels import load_vessel
    otter = load_vessel('otter')
    allocator = Allocator(otter.thrusters, otter.allocation)
    made = allocator.allocate(130.0, 50.0)
    assert made.saturated and made.yaw == pytest.approx(50.0) and made.surge < 120.0
    ctl = RobustController(otter.nominal_model(), RobustGains(), otter.limits,
                           allocator=allocator)
    plain = RobustController(otter.nominal_model(), RobustGains(), otter.limits)
    ref = Reference(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for c in (ctl, plain):  # far behind and across: both channels at their limits
        cmd = c.compute(-40.0, -30.0, 0.0, 1.0, 0.0, 0.0, ref)
    achieved = allocator.allocate(cmd.tau_u, cmd.tau_r)
    assert achieved.saturated and achieved.surge < cmd.tau_u - 5.0  # the case is real
    assert ctl._last.tau_u == pytest.approx(achieved.surge)
    assert ctl._last.tau_r == pytest.approx(achieved.yaw)
    assert (plain._last.tau_u, plain._last.tau_r) == (cmd.tau_u, cmd.tau_r)
    assert ctl._last.saturated
