"""The trial machine (ship_core.trials): manoeuvre phases, zig-zag switches, safety aborts."""

import math

import pytest
from ship_core.config import ConfigError
from ship_core.trials import Manoeuvre, Odometry, Safety, Trial

DT = 0.02
SAFE = Safety(geofence_radius=50.0, speed_max=2.0, time_max=1000.0, odom_timeout=0.1)


def odom(t, x=0.0, y=0.0, psi=0.0, u=0.5, v=0.0, r=0.0, stamp=None):
    return Odometry(t if stamp is None else stamp, x, y, psi, u, v, r)


def run(trial, heading, until, t0=0.0):
    """Step a trial with odometry whose heading is heading(t, tau_r of the last step)."""
    out, t, tau_r = [], t0, 0.0
    while t <= until:
        cmd = trial.step(t, odom(t, psi=heading(t, tau_r)))
        out.append((t, cmd))
        tau_r = cmd.tau_r
        if cmd.finished:
            break
        t = round(t + DT, 10)
    return out


class Integrator:
    """A heading that turns at 1 deg/s per unit yaw moment (a stand-in for a hull)."""

    def __init__(self):
        self.psi, self.t = 0.0, None

    def __call__(self, t, tau_r):
        if self.t is not None:
            self.psi += math.radians(1.0) * tau_r * (t - self.t)
        self.t = t
        return self.psi


def test_a_zigzag_switches_the_moment_where_the_heading_passes_the_angle():
    m = Manoeuvre(kind='zigzag', surge=10.0, moment=2.0, approach=5.0, angle=10.0,
                  switches=4, duration=500.0)
    trial = Trial([m], SAFE)
    out = run(trial, Integrator(), 200.0)
    # approach: the surge force, no moment, for 5 s
    assert all(c.tau_r == 0.0 and c.tau_u == 10.0 for t, c in out if t < 5.0 - 1e-9)
    switches = trial.switch_times[0]
    assert len(switches) == 4
    # 2 deg/s: 5 s to +10 deg, then 10 s to -10 deg, 10 s back ... (each switch is up to
    # two samples late: the first at or past the angle, and the heading's own lag)
    for i, (t, expected) in enumerate(zip(switches, [10.0, 20.0, 30.0, 40.0])):
        assert expected <= t <= expected + 2 * DT * (i + 1)
    names = [p.phase for p in trial.phases(0)]
    assert names == ['approach', 'zig', 'zag', 'zig', 'zag']
    assert [p.tau_r for p in trial.phases(0)] == [0.0, 2.0, -2.0, 2.0, -2.0]
    assert trial.phases(0)[1].start == pytest.approx(5.0)
    for a, b in zip(trial.phases(0), trial.phases(0)[1:]):
        assert a.end == b.start
    last_t, last = out[-1]
    assert last.finished and last.reason == 'done' and not trial.aborted
    assert (last.tau_u, last.tau_r) == (0.0, 0.0)
    assert last_t == switches[-1]
    assert trial.step(last_t + 1.0, odom(last_t + 1.0)).tau_u == 0.0  # stays zero


def test_a_starboard_zigzag_switches_on_the_negative_side_first():
    m = Manoeuvre(kind='zigzag', surge=10.0, moment=-2.0, approach=0.0, angle=20.0,
                  switches=2)
    trial = Trial([m], SAFE)
    heading = Integrator()
    run(trial, heading, 200.0)
    assert trial.switch_times[0] == pytest.approx([10.0, 30.0], abs=4 * DT)
    assert [p.tau_r for p in trial.phases(0)] == [-2.0, 2.0]


def test_the_zigzag_counts_the_heading_through_the_wrap_of_pi():
    # the base course is 175 deg: +10 deg from it is -175 deg wrapped
    m = Manoeuvre(kind='zigzag', surge=1.0, moment=1.0, approach=0.0, angle=10.0,
                  switches=1)
    trial = Trial([m], SAFE)
    base = math.radians(175.0)
    out = run(trial, lambda t, tau: math.atan2(math.sin(base + 0.01 * t),
                                               math.cos(base + 0.01 * t)), 100.0)
    assert trial.switch_times[0][0] == pytest.approx(math.radians(10.0) / 0.01, abs=2 * DT)
    assert out[-1][1].finished


def test_speed_steps_turns_and_a_pullout_run_their_phases_in_turn():
    ms = [Manoeuvre(kind='speed_steps', forces=(1.0, 2.0, 3.0), hold=10.0),
          Manoeuvre(kind='turn', surge=2.0, moment=-1.5, approach=5.0, duration=20.0),
          Manoeuvre(kind='pullout', surge=2.0, moment=1.5, approach=0.0, duration=10.0,
                    release=15.0)]
    trial = Trial(ms, SAFE)
    out = run(trial, lambda t, tau: 0.0, 500.0)
    rec = [(p.manoeuvre, p.phase, round(p.start, 6), round(p.end, 6), p.tau_u, p.tau_r)
           for p in trial.record]
    assert rec == [(0, 'step 1', 0.0, 10.0, 1.0, 0.0), (0, 'step 2', 10.0, 20.0, 2.0, 0.0),
                   (0, 'step 3', 20.0, 30.0, 3.0, 0.0),
                   (1, 'approach', 30.0, 35.0, 2.0, 0.0), (1, 'turn', 35.0, 55.0, 2.0, -1.5),
                   (2, 'turn', 55.0, 65.0, 2.0, 1.5), (2, 'release', 65.0, 80.0, 2.0, 0.0)]
    commands = {round(t, 6): c for t, c in out}
    assert (commands[40.0].tau_u, commands[40.0].tau_r, commands[40.0].manoeuvre) == \
        (2.0, -1.5, 1)
    assert commands[70.0].tau_r == 0.0 and commands[70.0].phase == 'release'
    assert out[-1][1].finished and out[-1][1].tau_u == 0.0
    assert [m.name for m in ms] == ['speed steps', 'turn starboard', 'pullout port']


def _aborts(trial, feed):
    """Feed [(t, odometry)]; return the first finished command and its time."""
    for t, o in feed:
        cmd = trial.step(t, o)
        if cmd.finished:
            return t, cmd
    raise AssertionError('the trial did not end')


TURN = Manoeuvre(kind='turn', surge=5.0, moment=1.0, approach=0.0, duration=500.0)


@pytest.mark.parametrize('case, feed, reason', [
    ('geofence', lambda t: odom(t, x=t, y=0.5 * t), 'geofence'),
    ('speed', lambda t: odom(t, u=1.5 + 0.1 * t), 'speed limit'),
    ('stale', lambda t: odom(t, stamp=min(t, 3.0)), 'stale odometry'),
    ('not finite', lambda t: odom(t, psi=math.nan if t > 4.0 else 0.0), 'not finite'),
])
def test_every_safety_rule_ends_the_trial_with_zero_thrust(case, feed, reason):
    trial = Trial([TURN], SAFE)
    times = [i * DT for i in range(100000)]
    t, cmd = _aborts(trial, ((t, feed(t)) for t in times))
    assert trial.aborted and reason in cmd.reason, cmd.reason
    assert (cmd.tau_u, cmd.tau_r) == (0.0, 0.0) and cmd.phase == 'aborted'
    # the command before was the manoeuvre's; after, zero whatever the odometry says
    for k in range(1, 50):
        later = trial.step(t + k * DT, odom(t + k * DT))
        assert (later.tau_u, later.tau_r, later.finished) == (0.0, 0.0, True)
    assert trial.record[-1].phase == 'aborted' and trial.record[-2].end == t
    if case == 'geofence':  # 50 m at 1.118 m/s
        assert t == pytest.approx(50.0 / math.hypot(1.0, 0.5), abs=2 * DT)
    if case == 'stale':
        assert t == pytest.approx(3.1, abs=2 * DT)


def test_the_time_limit_and_missing_odometry_end_the_trial_with_zero_thrust():
    trial = Trial([TURN], Safety(time_max=30.0, odom_timeout=0.1))
    t, cmd = _aborts(trial, ((10.0 + i * DT, odom(10.0 + i * DT)) for i in range(10000)))
    assert 'time limit' in cmd.reason and t == pytest.approx(40.0, abs=2 * DT)
    assert (cmd.tau_u, cmd.tau_r) == (0.0, 0.0)
    trial = Trial([TURN], Safety(odom_timeout=0.1))
    assert trial.step(0.0, None).tau_u == 0.0 and not trial.finished  # waits for odometry
    t, cmd = _aborts(trial, ((i * DT, None) for i in range(1, 100)))
    assert 'no odometry' in cmd.reason and (cmd.tau_u, cmd.tau_r) == (0.0, 0.0)


def test_an_operator_stop_ends_the_trial_with_zero_thrust():
    trial = Trial([TURN], SAFE)
    assert trial.step(0.0, odom(0.0)).tau_u == 5.0
    cmd = trial.stop(1.0)
    assert (cmd.tau_u, cmd.tau_r, cmd.finished, cmd.reason) == (0.0, 0.0, True, 'stopped')
    assert trial.step(2.0, odom(2.0)).tau_r == 0.0


@pytest.mark.parametrize('fields, message', [
    ({'kind': 'spiral', 'moment': 1.0}, 'kind'),
    ({'kind': 'turn'}, 'moment: a turn needs a non-zero yaw moment'),
    ({'kind': 'speed_steps'}, 'forces: speed_steps need at least one surge force'),
    ({'kind': 'zigzag', 'moment': 1.0, 'angle': 0.0}, 'angle'),
    ({'kind': 'speed_steps', 'forces': (1.0, math.inf)}, 'forces'),
])
def test_bad_manoeuvres_are_refused_in_one_line(fields, message):
    with pytest.raises(ConfigError, match=message) as exc:
        Manoeuvre(**fields)
    assert '\n' not in str(exc.value)


def test_a_trial_needs_manoeuvres():
    with pytest.raises(ConfigError, match='at least one manoeuvre'):
        Trial([])
    with pytest.raises(ConfigError, match='geofence_radius'):
        Safety(geofence_radius=0.0)
