"""Refused samples and numeric failures of the cores, without ROS.

The lockstep rule (ship_controller.pairing): every odometry sample with a readable stamp gets
exactly one command; a refused one is answered at once with zero thrust and status
REFUSED_ODOMETRY. The plant names the variable, value and time where the simulated ship
diverges (ship_plant.plant), the planner where its reference cannot go on
(ship_planner.planner), and the law's arithmetic errors become zero thrust with status
LAW_FAILED (ship_controller.backstepping). No core raises anything else on finite input.
"""

import math
import random
import re

from conftest import ROOT
import pytest
from ship_controller.backstepping import (BacksteppingController, Gains, LAW_RAISED,
                                          UNSAFE_COMMAND)
from ship_controller.pairing import (LAW_FAILED, LockstepPairing, OK, RealtimePairing,
                                     REFUSED_ODOMETRY, STALE_ODOMETRY, STALE_REFERENCE, Watchdog)
from ship_core.config import ConfigError
from ship_core.frames import quaternion_from_yaw
from ship_core.limits import (implausible_command, implausible_state, MAX_POSITION, MAX_SPEED,
                              MAX_YAW_RATE, plausible_command, plausible_state)
from ship_core.model import ShipParams
from ship_core.reference import plausible_reference
from ship_planner.paths import Circle, Sinusoid
from ship_planner.planner import check_feasible, Planner, PlannerError, ReferenceInitial
from ship_plant.environment import OdometryNoise, OdometrySensor
from ship_plant.plant import (Current, Disturbance, Diverged, GaussMarkov, Plant, ShipState,
                              WaveDrift)

MS = 1_000_000  # [ns]
PAPER_STATE = ShipState(x=0.12, y=2.5)
PAPER_INIT = ReferenceInitial(u_r=0.3, v_r=0.03)
P = ShipParams()


def test_statuses_are_those_of_controller_diagnostics_with_the_new_ones():
    text = (ROOT / 'ship_interfaces' / 'msg' / 'ControllerDiagnostics.msg').read_text()
    msg = {m[1]: int(m[2]) for m in re.finditer(r'^uint8 STATUS_(\w+)=(\d+)', text, re.M)}
    assert msg == {'OK': OK, 'STALE_ODOMETRY': STALE_ODOMETRY,
                   'STALE_REFERENCE': STALE_REFERENCE, 'REFUSED_ODOMETRY': REFUSED_ODOMETRY,
                   'LAW_FAILED': LAW_FAILED}
    assert (OK, STALE_ODOMETRY, STALE_REFERENCE) == (0, 1, 2)  # the old values stay


# ---- What was refused, in words ------------------------------------------------------------


def test_implausible_state_names_the_first_bad_variable():
    assert implausible_state(0, 0, 0, 1200.0, 0, 0) == 'u = 1.2e+03 m/s is beyond 100 m/s'
    assert implausible_state(2e7, 0, 0, 0, 0, 0) == 'x = 2e+07 m is beyond 1e+07 m'
    assert implausible_state(0, 0, math.nan, 0, 0, 0) == 'psi = nan rad is not finite'
    assert implausible_state(0, 0, 0, 0, 0, -math.inf) == 'r = -inf rad/s is not finite'
    assert implausible_state(0, 0, 0, 0, 0, -101.0) == 'r = -101 rad/s is beyond 100 rad/s'
    assert implausible_state(0.12, 2.5, 1e300, 0.3, 0.0, 0.2) is None  # psi: finite is enough
    assert implausible_command(1e12, 0.0) == 'tau_u = 1e+12 N is beyond 1e+09 N'
    assert implausible_command(0.0, math.nan) == 'tau_r = nan N m is not finite'
    assert implausible_command(5.0, -5.0) is None


def test_the_explanations_agree_with_the_plausibility_checks():
    rng = random.Random(5)
    specials = [0.0, math.nan, math.inf, -math.inf, MAX_POSITION, MAX_SPEED, MAX_YAW_RATE,
                1e300, -1e7 * 1.0000001, 100.0000001]
    for _ in range(3000):
        state = [rng.choice(specials) if rng.random() < 0.3 else rng.uniform(-150, 150)
                 for _ in range(6)]
        assert (implausible_state(*state) is None) == plausible_state(*state), state
        tau = state[:2]
        assert (implausible_command(*tau) is None) == plausible_command(*tau), tau


# ---- Lockstep: a refused sample is answered at once ----------------------------------------


def test_lockstep_answers_a_refused_sample_at_once_and_drops_its_waiting_reference():
    p = LockstepPairing(last_step=2)
    for k in range(3):
        assert p.reference(k * 20 * MS, k, ('ref', k)) is None
    assert p.odometry(0, 'state 0') == ('state 0', 0, ('ref', 0))
    assert p.refuse(20 * MS) is True  # answer it now: zero thrust, no pair
    assert 20 * MS not in p.refs and p.refused == set()
    assert p.refusals == 1 and p.zero_commands == 1 and p.commands == 1
    assert not p.done
    assert p.odometry(40 * MS, 'state 2') == ('state 2', 2, ('ref', 2))  # the loop goes on
    assert p.done and p.refs == {} and p.states == {}


def test_lockstep_drops_the_reference_of_a_refused_sample_that_comes_later():
    p = LockstepPairing(last_step=1)
    assert p.refuse(0) is True  # odometry 0 refused before reference 0 arrived
    assert p.refused == {0}
    assert p.reference(0, 0, ('ref', 0)) is None  # dropped: its sample was answered
    assert p.refused == set() and p.refs == {} and not p.done
    assert p.refuse(20 * MS) is True  # the last step's odometry refused: the run is done
    assert not p.done  # ... once its reference has come
    assert p.reference(20 * MS, 1, ('ref', 1)) is None
    assert p.done and p.commands == 0 and p.zero_commands == 2


def test_lockstep_is_done_when_the_last_steps_refused_sample_had_its_reference():
    p = LockstepPairing(last_step=0)
    p.reference(0, 0, ('ref', 0))
    assert p.refuse(0) and p.done


def test_realtime_leaves_a_refused_sample_unanswered_and_the_watchdog_sees_no_odometry():
    p = RealtimePairing(500 * MS, last_step=None)
    dog = Watchdog(p, 500 * MS)
    p.reference(0, 0, ('ref', 0))
    assert p.odometry(0, 'state 0', arrival_ns=0) is not None
    dog.command()
    assert p.refuse(20 * MS) is False  # no command: the actuators keep the last one
    assert p.refusals == 1 and p.zero_commands == 0
    assert p.odom_arrival == 0  # refused odometry is not "odometry arrived"
    zero = dog.tick(600 * MS)
    assert zero is not None and zero.status == STALE_ODOMETRY


# ---- The plant: divergence named, never an arithmetic error ---------------------------------


@pytest.mark.parametrize('params, disturbance, initial, rate, what', [
    (P, Disturbance(force_x=1e300), PAPER_STATE, 50.0, r'x = 9\.\d+e\+293 m is beyond 1e\+07 m'),
    (P, Disturbance(force_x=1.7e308), PAPER_STATE, 50.0, r'is beyond 1e\+07 m'),
    (P, Disturbance(force_x=1e5), PAPER_STATE, 50.0, r'u = -?\d+ m/s is beyond 100 m/s'),
    (P, Disturbance(moment_z=1e300), PAPER_STATE, 50.0, r'r = \S+ rad/s is beyond'),
    (P, Disturbance(wave_drift=WaveDrift(force=1e300)), PAPER_STATE, 50.0, 'beyond'),
    (ShipParams(m33=1e-300), Disturbance(), ShipState(x=0.1, r=0.1), 50.0, 'beyond'),
    (ShipParams(m11=1e-3, m22=2e-3, m33=1e-3), Disturbance(), ShipState(u=1.0, r=0.5), 1.0,
     'beyond'),
])
def test_a_diverging_plant_names_the_variable_and_the_time(params, disturbance, initial, rate,
                                                           what):
    plant = Plant(params, initial, 1.0 / rate, disturbance=disturbance)
    assert plant.divergence() is None
    for _ in range(100):
        try:
            plant.step(0.0, 0.0)
        except Diverged as exc:
            why = str(exc)
            break
        why = plant.divergence()
        if why is not None:
            break
    assert why is not None and why.startswith('the simulated ship diverged at t = '), why
    assert re.search(what, why), why


def test_an_integration_that_overflows_raises_diverged_naming_the_stage_state():
    # A current varying by 1e300 m/s within 1e-300 s: inside the first RK4 step the heading
    # becomes infinite and cos(psi) raised "math domain error".
    cur = Current(variation=GaussMarkov(sigma=1e300, tau=1e-300))
    plant = Plant(P, PAPER_STATE, 0.02, disturbance=Disturbance(current=cur))
    with pytest.raises(Diverged) as info:
        plant.step(0.0, 0.0)
    assert re.fullmatch(r'the simulated ship diverged at t = 0\.01 s: u = -?[\d.]+e\+\d+ m/s is '
                        r'beyond 100 m/s \(inside the RK4 step from t = 0 s\)', str(info.value))
    assert plant.k == 0 and plant.state == PAPER_STATE.as_tuple()  # the state is untouched
    assert isinstance(info.value, ArithmeticError)


def test_an_implausible_initial_state_is_named_as_such():
    for state, what in ((ShipState(u=1000.0), 'u = 1e+03 m/s is beyond 100 m/s'),
                        (ShipState(x=2e7), 'x = 2e+07 m is beyond 1e+07 m')):
        why = Plant(P, state, 0.02).divergence()
        assert why == f'the initial state of the simulated ship is implausible: {what}'


def test_the_odometry_sensor_never_gives_a_heading_without_a_quaternion():
    # sigma * draw overflows to inf for |draw| > 1.8: such a heading is published as NaN (the
    # controller refuses it), and quaternion_from_yaw(inf) raised "math domain error".
    sensor = OdometrySensor(OdometryNoise(heading_sigma=1e308), seed=0)
    headings = [sensor.measure(PAPER_STATE.as_tuple())[2] for _ in range(500)]
    assert any(math.isnan(h) for h in headings)
    assert not any(math.isinf(h) for h in headings)
    for h in headings:
        quaternion_from_yaw(h)  # never raises


# ---- The planner: a reference that cannot go on is named -----------------------------------


@pytest.mark.parametrize('model, what', [
    (ShipParams(m11=2.0, m22=2.5, m33=0.8),
     'the reference became impossible at t = 0.02 s: r = 533 rad/s is beyond 100 rad/s'),
    (ShipParams(m11=1e-3, m22=2e-3), 'the reference became impossible at t = 0 s: r = '),
    (ShipParams(m11=1e-300, m22=2e-300), 'at t = 0 s: r = 1e+301 rad/s is beyond 100 rad/s'),
])
def test_a_reference_that_cannot_go_on_raises_planner_error_naming_it(model, what):
    planner = Planner(model, Sinusoid(), 0.02, init=PAPER_INIT)
    with pytest.raises(PlannerError) as info:
        for _ in range(1000):
            ref = planner.reference()
            assert plausible_reference(ref)
            planner.advance()
    assert what in str(info.value), str(info.value)


def test_a_path_that_overflows_is_refused_by_validation_in_one_line():
    cases = [(Circle(radius=1e-300), 'path: its derivatives overflow at t = 0.00 s '
                                     '(OverflowError'),
             (Sinusoid(amplitude=1e300), 'path: its speed and course (eq. (5)-(8)) overflow at '
                                         't = 0.00 s (not finite)')]
    for path, message in cases:
        with pytest.raises(ConfigError) as info:
            check_feasible(P, path, 0.0, 10.0)
        assert str(info.value).startswith(message), str(info.value)
    check_feasible(P, Sinusoid(), 0.0, 450.0)  # the paper's path passes as before


# ---- The law: an arithmetic error inside it is zero thrust with a status -------------------


def _reference():
    return Planner(P, Sinusoid(), 0.02, init=PAPER_INIT).reference()


def test_the_law_is_unchanged_where_it_works():
    law = BacksteppingController(P)
    ref = _reference()
    state = (0.12, 2.5, 0.1, 0.2, 0.0, 0.1)
    out = law.safe_compute(*state, ref)
    assert out.failure is None and out.why == ''
    assert out.command == law.compute(*state, ref)


def test_an_arithmetic_error_inside_the_law_gives_zero_thrust_not_an_exception():
    law = BacksteppingController(P)
    ref = _reference()._replace(psi=-1e308)
    state = (0.12, 2.5, 1e308, 0.2, 0.0, 0.1)  # finite and plausible: psi is only finite
    assert plausible_state(*state)
    with pytest.raises(ValueError):  # psi - psi_r overflows, wrap_angle(inf): domain error
        law.compute(*state, ref)
    out = law.safe_compute(*state, ref)
    assert out.failure == LAW_RAISED == 'law_failed'
    assert 'math domain error' in out.why
    c = out.command
    assert (c.tau_u, c.tau_r, c.saturated) == (0.0, 0.0, False)
    assert all(math.isnan(v) for v in c.diag[:13]) and c.diag[13:] == (0.0, 0.0)


def test_an_unusable_command_of_the_law_gives_zero_thrust_and_keeps_its_diagnostics():
    law = BacksteppingController(P, Gains(k=1e300))
    ref = _reference()
    out = law.safe_compute(0.12, 2.5, 0.0, 0.0, 0.0, 0.0, ref)
    assert out.failure == UNSAFE_COMMAND == 'unsafe_command'
    assert (out.command.tau_u, out.command.tau_r) == (0.0, 0.0)
    assert 'is not finite' in out.why or 'is beyond' in out.why
    assert not math.isfinite(out.command.diag.tau_u) or abs(out.command.diag.tau_u) > 1e9
