"""The boat-side trial node: its core, a lockstep run over DDS, the wall clock, the fit of bags.

* the core (ship_trials.trial_core) alone: a trial set file's keys, the phases reported once
  each as they start, the watchdog's stale odometry and the zero on the way out;
* scripts/run_trial.py against the paper's vessel in lockstep over DDS: a speed step and
  two zig-zags run to their end, with the phases on trial/phase in the bag and every
  odometry sample answered once with the phase's wrench, and the run ends 2 s of sim time
  after the trial's end, far before its time limit; a small geofence aborts the trial, the
  thrust is zero from then on and the run ends 2 s later too (exit 4);
* the node on the wall clock against odometry published by the test: stale odometry ends
  the trial with zero thrust, and Ctrl-C sends zero thrust once more;
* scripts/identify_model.py on the lockstep bag recovers the paper's hull, and on a copy
  whose stamps are jittered and some samples dropped (a wall-clock bag) too; a gap longer
  than --max-gap is refused in one line;
* bad options and inputs of both scripts: one line, exit 2.
"""

import os
from pathlib import Path
import random
import signal
import struct
import subprocess
import sys
import time

from conftest import ROOT
import numpy as np
import pytest
from sil_helpers import fitted_coefficients, read_mcap

pytestmark = pytest.mark.ros

#: A short trial set of the paper's ship: a speed step and zig-zags 10/10 (fitted) and 20/20
#: to starboard (held out). Its switches end the second zig-zag at 64.34 s, long before its
#: duration: the run's time limit is 134 s (132 s at the most, and the margin).
SHORT = '''
safety: {geofence_radius: 100.0, speed_max: 1.2, time_max: 300.0, odom_timeout: 0.5}
manoeuvres:
  - {kind: speed_steps, forces: [10.5, 21.0], hold: 10.0}
  - {kind: zigzag, surge: 21.0, moment: 10.0, approach: 6.0, angle: 10.0, switches: 4,
     duration: 20.0}
  - {kind: zigzag, surge: 21.0, moment: -10.0, approach: 6.0, angle: 20.0, switches: 3,
     duration: 80.0}
'''
#: The paper's hull.
PAPER = {'m11': 200.0, 'm22': 250.0, 'm33': 80.0, 'd11': 70.0, 'd22': 100.0, 'd33': 50.0}


def script(name, *args, timeout=300):
    return subprocess.run([sys.executable, f'scripts/{name}', *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def trial_file(tmp_path, text, name='trials.yaml'):
    path = tmp_path / name
    path.write_text(text)
    return path


def stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


# --- the core ------------------------------------------------------------------------------
def test_a_trial_set_file_is_read_and_its_bad_keys_named(tmp_path):
    from ship_core.config import ConfigError
    from ship_trials.trial_core import load_trial_set, trial_set_dict, trial_set_of
    trials = load_trial_set(ROOT / 'ship_trials' / 'config' / 'trials_paper.yaml')
    assert [m.name for m in trials.manoeuvres][:3] == [
        'speed steps', 'zigzag 10/10 port first', 'zigzag 10/10 starboard first']
    assert trial_set_of(trial_set_dict(trials)) == trials  # what run_trial.py writes
    for text, said in (('manoeuvres: []', 'expected a list of at least one manoeuvre'),
                       ('manoeuvres: [{kind: zigzag, moment: 1, angel: 10}]',
                        'manoeuvres[0].angel'),
                       ('manoeuvres: [{kind: turn, moment: 1}]\nsafety: {speed_max: -1}',
                        'safety.speed_max'),
                       ('manoeuvre: []', "unknown key 'manoeuvre'"),
                       ('[: x', 'not valid YAML')):
        with pytest.raises(ConfigError, match=None) as err:
            load_trial_set(trial_file(tmp_path, text))
        assert said in str(err.value) and '\n' not in str(err.value), str(err.value)
    with pytest.raises(ConfigError, match='cannot read it'):
        load_trial_set(tmp_path / 'missing.yaml')


def _runner(mode, timeout=0.5, radius=100.0):
    from ship_core.trials import Manoeuvre, Safety
    from ship_trials.trial_core import TrialRunner, TrialSet
    return TrialRunner(TrialSet((Manoeuvre(kind='speed_steps', forces=(5.0, 8.0), hold=1.0),),
                                Safety(geofence_radius=radius, odom_timeout=timeout)), mode)


def test_the_core_reports_each_phase_once_and_the_end():
    from ship_core.trials import Odometry
    runner = _runner('lockstep')
    phases, commands = [], []
    for k in range(150):
        t = 0.02 * k
        cmd, new = runner.on_odometry(100.0 + t, Odometry(t, 0.1 * t, 0, 0, 0.1, 0, 0))
        commands.append((cmd.tau_u, cmd.tau_r))
        phases += new
        assert runner.on_tick(1e6) is None  # lockstep: no watchdog
    assert [(p.manoeuvre, p.phase) for p in phases] == [(0, 'step 1'), (0, 'step 2'),
                                                        (-1, 'done')]
    assert [round(p.stamp, 6) for p in phases] == [0.0, 1.0, 2.0]
    assert commands[0] == (5.0, 0.0) and commands[60] == (8.0, 0.0)
    assert commands[-1] == (0.0, 0.0) and runner.finished
    runner.sent(0.0, 0.0)
    assert runner.exit_stamp(200.0) is None  # lockstep, zero already: nothing after the end


def test_the_watchdog_aborts_on_stale_odometry_and_every_way_out_is_zero():
    from ship_core.trials import Odometry
    runner = _runner('wall', timeout=0.5)
    assert runner.on_tick(0.0) is None  # before the first odometry: nothing to judge
    cmd, phases = runner.on_odometry(10.0, Odometry(500.0, 0, 0, 0, 0, 0, 0))
    assert (cmd.tau_u, [p.phase for p in phases]) == (5.0, ['step 1'])
    runner.sent(cmd.tau_u, cmd.tau_r)
    assert runner.on_tick(10.4) is None  # 0.4 s old: still fresh
    t, cmd, phases = runner.on_tick(10.6)
    assert t == pytest.approx(500.6) and (cmd.tau_u, cmd.tau_r) == (0.0, 0.0) and cmd.finished
    assert [(p.phase, p.manoeuvre) for p in phases] == [('aborted', -1)]
    assert 'stale odometry: 0.6 s old' in phases[0].reason
    cmd, phases = runner.on_odometry(11.0, Odometry(501.0, 0, 0, 0, 0, 0, 0))
    assert (cmd.tau_u, cmd.tau_r, phases) == (0.0, 0.0, [])  # zero from then on
    assert runner.exit_stamp(12.0) == pytest.approx(502.0)  # the wall clock: zero again
    # lockstep: the way out sends zero when the last command was not zero
    lock = _runner('lockstep')
    cmd, _ = lock.on_odometry(0.0, Odometry(0.0, 0, 0, 0, 0, 0, 0))
    lock.sent(cmd.tau_u, cmd.tau_r)
    assert lock.exit_stamp(5.0) == 0.0 and lock.finished


def test_the_core_ends_the_trial_at_the_geofence():
    from ship_core.trials import Odometry
    runner = _runner('lockstep', radius=1.0)
    runner.on_odometry(0.0, Odometry(0.0, 0, 0, 0, 0.5, 0, 0))
    cmd, phases = runner.on_odometry(0.0, Odometry(0.02, 1.5, 0, 0, 0.5, 0, 0))
    assert (cmd.tau_u, cmd.finished) == (0.0, True)
    assert phases[-1].phase == 'aborted' and phases[-1].reason.startswith('geofence: 1.5 m')


# --- lockstep over DDS ---------------------------------------------------------------------
@pytest.fixture(scope='module')
def trial_bag(tmp_path_factory):
    """Return (bag, CompletedProcess) of the short trial set against the paper's vessel."""
    tmp = tmp_path_factory.mktemp('trial')
    proc = script('run_trial.py', '--vessel', 'paper', '--trial-set',
                  trial_file(tmp, SHORT), '--out', tmp / 'bag', timeout=400)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return tmp / 'bag', proc


def test_the_trial_node_runs_a_trial_set_in_lockstep_with_its_phases_in_the_bag(trial_bag):
    bag, proc = trial_bag
    assert 'run_trial.py: the trial ran to its end at t = ' in proc.stdout
    msgs = read_mcap(bag)
    phases = [m for _, m, _ in msgs['/ship/trial/phase']]
    said = [(int(kv(m, 'manoeuvre')), kv(m, 'phase')) for m in phases]
    assert said[:4] == [(0, 'step 1'), (0, 'step 2'), (1, 'approach'), (1, 'zig')]
    assert said[-1] == (-1, 'done')
    assert said.count((1, 'zag')) == 2 and (2, 'zag') in said  # the switches
    assert all(m.status[0].name == 'trial' and m.status[0].level in (0, b'\x00')
               for m in phases)
    odom = [stamp(m) for _, m, _ in msgs['/ship/odom']]
    cmds = commands(msgs)
    assert [c[0] for c in cmds] == odom  # each sample answered once, stamped like it
    # the wrench of each phase, from its start to the next one's
    starts = [stamp(m) for m in phases]
    wrenches = [(float(kv(m, 'tau_u_N')), float(kv(m, 'tau_r_Nm'))) for m in phases]
    for ns, tau_u, tau_r in cmds:
        i = int(np.searchsorted(starts, ns, side='right')) - 1
        assert (tau_u, tau_r) == wrenches[i], (ns, i)
    assert starts[-1] < odom[-1]  # done before the run ended: zero thrust in the margin
    assert_ended_soon_after(bag, proc, msgs, 'done', limit=134.0)


def assert_ended_soon_after(bag, proc, msgs, phase, limit):
    """Assert that the run ended 2 s of sim time after the trial's end, its bag complete.

    The recorder says the end is due at the /clock sample 2 s after the final phase; the
    plant may have stepped a few more samples before it took SIGINT (well under 1 s at 50 Hz
    on a loaded machine), never fewer. Each sample is answered once, and the bag's index and
    metadata agree with its messages.
    """
    from rosbags.highlevel import AnyReader
    assert 'run_sil: ended by --until: trial/phase: phase=' + phase in proc.stdout, proc.stdout
    assert f'at most {limit:g} s' in proc.stdout
    end = [m for _, m, _ in msgs['/ship/trial/phase']][-1]
    assert kv(end, 'phase') == phase and kv(end, 'manoeuvre') == '-1'
    t_end = stamp(end) * 1e-9
    last = {topic: max(stamp(m) for _, m, _ in msgs[f'/ship/{topic}']) * 1e-9
            for topic in ('odom', 'cmd_wrench')}
    last['/clock'] = max(m.clock.sec + m.clock.nanosec * 1e-9 for _, m, _ in msgs['/clock'])
    for topic, t in last.items():
        assert t_end + 2.0 - 0.021 <= t < t_end + 3.0, (topic, t, t_end)
        assert t < limit - 30.0
    odom = [stamp(m) for _, m, _ in msgs['/ship/odom']]
    assert [c[0] for c in commands(msgs)] == odom  # the last sample answered too
    assert all(c[1:] == (0.0, 0.0) for c in commands(msgs) if c[0] >= stamp(end))
    assert (bag / 'metadata.yaml').exists()
    with AnyReader([bag]) as reader:
        assert reader.message_count == sum(len(v) for v in msgs.values())


def kv(msg, key):
    return next(v.value for v in msg.status[0].values if v.key == key)


def commands(msgs) -> list:
    return [(stamp(m), m.wrench.force.x, m.wrench.torque.z)
            for _, m, _ in msgs['/ship/cmd_wrench']]


def test_a_geofence_breach_ends_the_trial_with_zero_thrust(tmp_path):
    trials = trial_file(tmp_path, 'safety: {geofence_radius: 1.0, odom_timeout: 0.5}\n'
                        'manoeuvres: [{kind: speed_steps, forces: [21.0], hold: 60.0}]\n')
    proc = script('run_trial.py', '--trial-set', trials, '--out', tmp_path / 'bag')
    assert proc.returncode == 4, proc.stdout[-2000:] + proc.stderr[-2000:]
    line = [x for x in proc.stderr.splitlines() if x.startswith('run_trial.py:')]
    assert len(line) == 1 and 'the trial was aborted at t = ' in line[0] and \
        'geofence: 1' in line[0], proc.stderr
    msgs = read_mcap(tmp_path / 'bag')
    end = [m for _, m, _ in msgs['/ship/trial/phase']][-1]
    assert kv(end, 'phase') == 'aborted' and kv(end, 'reason').startswith('geofence: 1')
    t_abort = stamp(end)
    cmds = commands(msgs)
    before = [c for c in cmds if c[0] < t_abort]
    after = [c for c in cmds if c[0] >= t_abort]
    assert before and all(c[1:] == (21.0, 0.0) for c in before)
    assert len(after) > 50 and all(c[1:] == (0.0, 0.0) for c in after)
    x = [m.pose.pose.position.x for _, m, _ in msgs['/ship/odom'] if stamp(m) <= t_abort]
    assert 1.0 < x[-1] < 1.05  # it went out just there (0.3 m/s, 50 Hz)
    assert_ended_soon_after(tmp_path / 'bag', proc, msgs, 'aborted', limit=62.0)


# --- the wall clock ------------------------------------------------------------------------
def test_stale_odometry_on_the_wall_clock_and_ctrl_c_end_with_zero_thrust(tmp_path):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from ship_ros_common.conversions import odometry
    from ship_ros_common.topics import QOS_DATA
    from ship_sil.run.isolation import claim_domain, release_domain
    trials = trial_file(tmp_path, 'safety: {odom_timeout: 0.3}\n'
                        'manoeuvres: [{kind: speed_steps, forces: [5.0], hold: 100.0}]\n')
    domain = claim_domain()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('vessel', namespace='/ship', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    cmds, phases = [], []
    node.create_subscription(WrenchStamped, 'cmd_wrench', cmds.append, QOS_DATA)
    node.create_subscription(DiagnosticArray, 'trial/phase', phases.append, QOS_DATA)
    pub = node.create_publisher(Odometry, 'odom', QOS_DATA)
    log = open(tmp_path / 'trial_node.log', 'w')
    proc = subprocess.Popen([sys.executable, '-m', 'ship_trials.trial_node', '--ros-args',
                             '-r', '__ns:=/ship', '-p', f'trial_set:={trials}',
                             '-p', 'mode:=wall'],
                            env=dict(os.environ, ROS_DOMAIN_ID=str(domain)), stdout=log,
                            stderr=subprocess.STDOUT)
    try:
        def spin_for(seconds, until=lambda: False):
            end = time.monotonic() + seconds
            while time.monotonic() < end and not until():
                ex.spin_once(timeout_sec=0.02)

        spin_for(60.0, lambda: pub.get_subscription_count() >= 1 and
                 node.count_publishers('/ship/cmd_wrench') >= 1 and
                 node.count_publishers('/ship/trial/phase') >= 1)
        spin_for(0.5)
        sent = []
        for k in range(20):  # 1 s of odometry at 20 Hz, stamped by the "vessel"
            ns = 1_000_000_000_000 + k * 50_000_000
            sent.append(ns)
            pub.publish(odometry(ns, 0.01 * k, 0.0, 0.0, 0.1, 0.0, 0.0))
            spin_for(0.05)
        spin_for(10.0, lambda: any(kv(m, 'phase') == 'aborted' for m in phases))
        answered = [c for c in cmds if stamp(c) in sent]
        assert len(answered) == 20 and all(c.wrench.force.x == 5.0 for c in answered)
        end = [m for m in phases if kv(m, 'phase') == 'aborted']
        assert len(end) == 1 and 'stale odometry' in kv(end[0], 'reason'), \
            [kv(m, 'phase') for m in phases]
        spin_for(1.0, lambda: len(cmds) > 20)
        zero = cmds[20]  # the watchdog's, stamped on the vessel's time base
        assert (zero.wrench.force.x, zero.wrench.torque.z) == (0.0, 0.0)
        assert 0.3 <= (stamp(zero) - sent[-1]) * 1e-9 < 5.0
        n = len(cmds)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 130
        spin_for(5.0, lambda: len(cmds) > n)
        assert len(cmds) == n + 1 and cmds[-1].wrench.force.x == 0.0  # zero on the way out
    finally:
        if proc.poll() is None:
            proc.kill()
        log.close()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
        release_domain(domain)


def test_run_trial_sails_the_emulated_vessel_through_its_driver(vessel_env, tmp_path):
    """--plant CMD (the NMEA driver) against the vessel emulator: the wall clock, resampled.

    The zig-zag's switches end the trial long before the run's time limit (50 s): the run
    ends 2 s of wall time after its final phase.
    """
    from ship_sil.analysis.trial_bags import manoeuvres, read_trial_bag
    from test_vessel import driver_plant, free_udp_ports, start_emulator, stop
    trials = trial_file(tmp_path, 'safety: {geofence_radius: 50.0, odom_timeout: 0.5}\n'
                        'manoeuvres:\n  - {kind: speed_steps, forces: [10.5, 21.0], hold: 3.0}\n'
                        '  - {kind: zigzag, surge: 21.0, moment: 10.0, approach: 2.0, '
                        'angle: 10.0, switches: 2, duration: 40.0}\n')
    ports = free_udp_ports(2)
    emu = start_emulator(vessel_env, ports, tmp_path)
    try:
        proc = subprocess.run([sys.executable, 'scripts/run_trial.py', '--trial-set', trials,
                               '--plant', driver_plant(ports), '--out', tmp_path / 'bag'],
                              cwd=ROOT, env=vessel_env, capture_output=True, text=True,
                              timeout=300)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    finally:
        assert stop(emu) == 0
    assert 'a vessel on the wall clock' in proc.stdout
    assert 'run_trial.py: the trial ran to its end at t = 1' in proc.stdout
    assert 'run_sil: ended by --until: trial/phase: phase=done' in proc.stdout
    assert 'trial/phase' in proc.stdout and 'published by the controller' in proc.stdout
    tb = read_trial_bag(tmp_path / 'bag')
    assert tb.mode == 'external' and tb.end.phase == 'done'
    assert abs(tb.period - 0.02) < 0.002  # the driver's 50 Hz, on the wall clock
    names = [rec.name for rec, _ in manoeuvres(tb)]
    assert names == ['speed steps', 'zigzag 10/10 port first']
    msgs = read_mcap(tmp_path / 'bag')
    odom = {stamp(m) for _, m, _ in msgs['/ship/odom']}
    cmds = [stamp(m) for _, m, _ in msgs['/ship/cmd_wrench']]
    assert sum(ns in odom for ns in cmds) >= 0.95 * len(odom)  # answered, stamped like it
    # the run ended 2 s of wall time after the trial (the vessel's stamps are wall time),
    # the time it takes to stop the nodes aside, far before its time limit
    t0 = min(odom)
    t_end = (stamp(msgs['/ship/trial/phase'][-1][1]) - t0) * 1e-9
    t_last = (max(odom) - t0) * 1e-9
    assert 2.0 <= t_last - t_end < 10.0 and t_last < 40.0, (t_end, t_last)


# --- identification from the bags ----------------------------------------------------------
def fitted(stdout: str) -> dict:
    return fitted_coefficients(stdout, PAPER)


def test_identify_model_recovers_the_paper_hull_from_the_trial_bag(trial_bag, tmp_path):
    bag, _ = trial_bag
    out = tmp_path / 'my_boat.yaml'
    proc = script('identify_model.py', bag, '--structure', 'paper', '--out', out,
                  '--figures', tmp_path / 'figures')
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    values = fitted(proc.stdout)
    errors = {k: abs(values[k] / PAPER[k] - 1.0) for k in PAPER}
    assert max(errors.values()) < 0.01, errors  # measured 2026-12-24: 0.04 % at most
    assert 'fitted on speed steps, zigzag 10/10 port first' in proc.stdout
    assert '95 % interval (+- 1.96 SE)' in proc.stdout
    line = next(x for x in proc.stdout.splitlines() if 'zigzag 20/20 starboard first' in x
                and 'heading RMS' in x)
    assert float(line.split('heading RMS')[1].split()[0]) < 0.1, line
    from ship_sil.vessels import load_vessel
    vessel = load_vessel(str(out))
    assert vessel.name == 'my_boat' and abs(vessel.hull.m11 - 200.0) < 2.0
    assert 'identify_model.py' in out.read_text()
    png = tmp_path / 'figures' / 'zigzag_20-20_starboard_first.png'
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def _wall_clock_copy(src: Path, dst: Path, drop: float, gap=None, seed=1) -> None:
    """Copy a lockstep bag with jittered stamps, dropped odometry and optionally a gap.

    The odometry's stamps get a uniform jitter of +-4 ms and a share drop of its samples
    are lost to the recorder (the commands answering them are kept: the vessel got them);
    the commands and phases keep the stamp of the odometry they answer. gap: (t0, t1) [s
    from the start]: the odometry in between is lost.
    """
    from ship_sil.bags.mcap_io import bag_metadata, BagWriter
    rng = random.Random(seed)
    msgs = read_mcap(src)
    odom = msgs['/ship/odom']
    t0 = stamp(odom[0][1])
    new, lost = {}, set()
    for _, m, _ in odom:
        ns = stamp(m)
        t = (ns - t0) * 1e-9
        if 0 < t and (rng.random() < drop or (gap and gap[0] < t < gap[1])):
            lost.add(ns)
        new[ns] = ns + rng.randint(-4_000_000, 4_000_000) if t > 0 else ns
    writer = BagWriter(dst, bag_metadata(src))
    types = {'/ship/odom': 'nav_msgs/msg/Odometry',
             '/ship/cmd_wrench': 'geometry_msgs/msg/WrenchStamped',
             '/ship/trial/phase': 'diagnostic_msgs/msg/DiagnosticArray'}
    for topic, tp in types.items():
        cid = writer.add_topic(topic, tp, [])
        for i, (log_ns, m, raw) in enumerate(msgs[topic]):
            ns = stamp(m)
            if ns in lost and topic == '/ship/odom':
                continue
            sec, nsec = divmod(new.get(ns, ns), 1_000_000_000)
            data = raw[:4] + struct.pack('<iI', sec, nsec) + raw[12:]  # the header's stamp
            writer.write(cid, data, log_ns, log_ns, i)
    writer.close()


def test_identify_model_resamples_a_wall_clock_bag_and_refuses_a_long_gap(trial_bag,
                                                                          tmp_path):
    bag, _ = trial_bag
    _wall_clock_copy(bag, tmp_path / 'wall', drop=0.05)
    proc = script('identify_model.py', tmp_path / 'wall', '--structure', 'paper', '--out',
                  tmp_path / 'wall.yaml')
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert '1 resampled onto a uniform grid' in proc.stdout
    bridged = int(proc.stdout.split('(')[2].split(' samples bridged')[0])
    assert bridged > 100  # about 5 % of 3800
    values = fitted(proc.stdout)
    errors = {k: abs(values[k] / PAPER[k] - 1.0) for k in PAPER}
    assert max(errors.values()) < 0.03, errors  # measured 2026-12-24: see docs
    _wall_clock_copy(bag, tmp_path / 'gap', drop=0.0, gap=(20.0, 21.0))
    proc = script('identify_model.py', tmp_path / 'gap', '--out', tmp_path / 'gap.yaml')
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1, proc.stderr
    assert 'the odometry has a gap of 1' in proc.stderr and 'at t = 20.' in proc.stderr
    assert '--max-gap' in proc.stderr and not (tmp_path / 'gap.yaml').exists()


def test_resampling_keeps_a_uniform_grid_and_holds_the_command():
    from ship_sil.analysis.trial_bags import resample
    t = 0.02 * np.arange(200)
    state = np.column_stack([t, 0 * t, 0.1 * t, 1 + 0 * t, 0 * t, 0.1 + 0 * t])
    cmd_t, cmd = t[::10], np.column_stack([np.arange(20.0), -np.arange(20.0)])
    grid, out, tau, resampled, dropped = resample(t, state, cmd_t, cmd)
    assert not resampled and dropped == 0 and np.max(np.abs(grid - t)) < 1e-12
    assert np.array_equal(out, state) and tau[15].tolist() == [1.0, -1.0]
    keep = np.ones(len(t), bool)
    keep[[5, 6, 50]] = False
    jit = t + np.random.default_rng(3).uniform(-0.004, 0.004, len(t)) * (np.arange(len(t)) > 0)
    grid, out, tau, resampled, dropped = resample(jit[keep], state[keep], cmd_t, cmd)
    assert resampled and dropped == 3 and np.ptp(np.diff(grid)) < 1e-9
    assert abs(grid[1] - 0.02) < 1e-4 and len(grid) == len(t)
    assert np.max(np.abs(out[:, 0] - np.interp(grid, jit[keep], state[keep, 0]))) < 1e-12
    assert tau[0].tolist() == [0.0, 0.0] and tau[-1].tolist() == [19.0, -19.0]


# --- bad inputs ----------------------------------------------------------------------------
@pytest.mark.parametrize('args,said', [
    (('--vessel', 'titanic'), "--vessel: 'titanic' is not a vessel of the library"),
    (('--trial-set', 'missing.yaml'), 'cannot read it'),
    (('--current', 'fast'), 'expected SPEED,DIRECTION'),
    (('--plant', 'external', '--position-noise', '0.1'), "are the SIL's"),
    (('--seed', '-1'), '--seed: expected 0 to'),
])
def test_run_trial_refuses_bad_options_in_one_line(args, said, tmp_path):
    proc = script('run_trial.py', *args, '--out', tmp_path / 'bag', timeout=60)
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1, proc.stderr
    assert proc.stderr.startswith('run_trial.py: ') and said in proc.stderr, proc.stderr
    assert not (tmp_path / 'bag').exists()


def test_identify_model_refuses_bad_options_in_one_line(trial_bag, tmp_path):
    bag, _ = trial_bag
    for args, said in (((tmp_path, '--out', 'x.yaml'), 'not a bag directory'),
                       ((bag, '--out', 'x.txt'), '--out: expected a .yaml file'),
                       ((bag,), 'the following arguments are required: --out'),
                       ((bag, '--out', tmp_path / 'x.yaml', '--iv', '99'), '--iv: expected'),
                       ((bag, '--out', tmp_path / 'x.yaml', '--hold-out', 'speed steps',
                         '--hold-out', 'zigzag 10/10 port first', '--hold-out',
                         'zigzag 20/20 starboard first'), 'no manoeuvre left to fit'),
                       ((bag, '--out', tmp_path / 'x.yaml', '--hold-out', 'turn port'),
                        "--hold-out: no manoeuvre 'turn port' in the bags"),
                       ((bag, '--out', tmp_path / 'x.yaml', '--vessel', 'titanic'),
                        '--vessel')):
        proc = script('identify_model.py', *args, timeout=60)
        assert proc.returncode == 2 and proc.stderr.count('\n') == 1, (args, proc.stderr)
        assert proc.stderr.startswith('identify_model.py: ') and said in proc.stderr, \
            (args, proc.stderr)
    assert not (tmp_path / 'x.yaml').exists()
