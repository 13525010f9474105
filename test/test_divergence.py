"""Runs that cannot be survived end at once, naming why; refused samples never stall lockstep.

Real processes over real DDS (scripts/run_sil.py). Each probe scenario passes validation but
diverges (the simulated ship leaves the plausibility bounds of ship_core.limits, or its
integration overflows) or has a reference that cannot go on: the run must end in bounded
time with exit 1 and one line of run_sil naming the variable, its value and the sim time,
with no traceback in any node log and a valid bag holding what was published. Before, these
runs stalled (the controller refused the odometry and the plant waited for a command that
never came) or crashed with a traceback.
"""

import math
import os
import re
import signal
import subprocess
import sys
import time

from conftest import ROOT
import pytest
from sil_helpers import published_counts, read_mcap, run_log_dir

pytestmark = pytest.mark.ros

#: name: (scenario YAML after 'base: paper', extra arguments, node, what run_sil must say)
PROBES = {
    'force_1e300': ('duration: 20\ndisturbance: {force_x: 1.0e+300}', (), 'plant',
                    'the simulated ship diverged at t = 0.02 s: x = 9.98e+293 m is beyond '
                    '1e+07 m'),
    'fast_start': ('duration: 20\ninitial_state: {u: 1000.0}', (), 'plant',
                   'the initial state of the simulated ship is implausible: u = 1e+03 m/s is '
                   'beyond 100 m/s'),
    'far_start': ('duration: 20\ninitial_state: {x: 2.0e+7}', (), 'plant',
                  'the initial state of the simulated ship is implausible: x = 2e+07 m is '
                  'beyond 1e+07 m'),
    'large_force': ('duration: 20\ndisturbance: {force_x: 1.0e+5}', (), 'plant',
                    'the simulated ship diverged at t = 0.08 s: u = -300 m/s is beyond 100 m/s'),
    'rate_5hz': ('duration: 20\ncontrol_rate: 5', (), 'plant',
                 'the simulated ship diverged at t = 1.2 s: u = -1.64e+05 m/s is beyond 100 m/s'),
    'rate_5hz_realtime': ('duration: 20\ncontrol_rate: 5', ('--realtime',), 'plant',
                          'the simulated ship diverged at t = 1.2 s: u = -1.64e+05 m/s'),
    'rate_5hz_no_record': ('duration: 20\ncontrol_rate: 5', ('--no-record',), 'plant',
                           'the simulated ship diverged at t = 1.2 s: u = -1.64e+05 m/s'),
    'rate_1hz': ('duration: 20\ncontrol_rate: 1', (), 'plant',
                 'the simulated ship diverged at t = 1 s: u = -155 m/s is beyond 100 m/s'),
    'current_burst': ('duration: 20\ndisturbance: {current: {variation: {sigma: 1.0e+300, '
                      'tau: 1.0e-300}}}', (), 'plant',
                      'the simulated ship diverged at t = 0.01 s: u = -1.28e+299 m/s is beyond '
                      '100 m/s (inside the RK4 step from t = 0 s)'),
    'light_model': ('duration: 20\nmodel: {m11: 2.0, m22: 2.5, m33: 0.8}', (), 'planner',
                    'the reference became impossible at t = 0.02 s: r = 533 rad/s is beyond '
                    '100 rad/s'),
    'featherweight': ('duration: 20\nmodel: {m11: 0.001, m22: 0.002}', (), 'planner',
                      'the reference became impossible at t = 0 s: r = 1e+04 rad/s is beyond '
                      '100 rad/s'),
}


def run_sil(*args, timeout=180.0) -> subprocess.CompletedProcess:
    """Run scripts/run_sil.py; on a timeout stop its whole process group, then fail.

    A run that records (--out) and names no --log-dir gets run_log_dir(its bag).
    """
    args = [str(a) for a in args]
    if '--out' in args[:-1] and '--log-dir' not in args:
        args += ['--log-dir', str(run_log_dir(args[args.index('--out') + 1]))]
    proc = subprocess.Popen([sys.executable, 'scripts/run_sil.py', *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)  # run_sil and every node it started
        try:
            out, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
        raise AssertionError(f'run_sil did not end within {timeout:g} s: {err[-2000:]}')
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def _no_traceback(log_dir):
    logs = sorted(log_dir.glob('*.log'))
    assert logs, f'no node logs in {log_dir}'
    for log in logs:
        assert 'Traceback' not in log.read_text(errors='replace'), log


def _stamps(msgs, topic):
    return [ts for ts, _, _ in msgs.get(topic, [])]


@pytest.mark.parametrize('name', list(PROBES))
def test_a_run_that_cannot_be_survived_ends_naming_why(tmp_path, name):
    text, extra, node, cause = PROBES[name]
    scenario = tmp_path / f'{name}.yaml'
    scenario.write_text(f'base: paper\n{text}\n')
    bag = tmp_path / f'divergence_{name}'
    record = '--no-record' not in extra
    log_dir = run_log_dir(bag) if record else tmp_path / 'logs'
    t0 = time.monotonic()
    proc = run_sil('--scenario', scenario, *extra,
                   *(('--out', bag) if record else ('--log-dir', log_dir)), timeout=120)
    took = time.monotonic() - t0
    out = proc.stdout + proc.stderr
    assert proc.returncode == 1, out[-3000:]
    assert took < 60.0, (took, out[-3000:])  # about 3 s here; a stall takes 20 s or more
    named = [line for line in proc.stderr.splitlines() if cause in line]
    assert len(named) == 1, proc.stderr
    assert named[0].startswith(f'run_sil: {node} '), named[0]
    assert 'Traceback' not in out
    _no_traceback(log_dir)
    if not record:
        return
    msgs = read_mcap(bag)  # a finalised bag, readable by an independent reader
    assert (bag / 'metadata.yaml').exists()
    published = published_counts(bag)
    odom = _stamps(msgs, '/ship/odom')
    if node == 'plant':  # it logged what it published once it was acknowledged
        assert published['/ship/odom'] == len(odom) == len(_stamps(msgs, '/clock'))
        assert published['/clock'] == len(odom)
    else:
        assert published['/ship/reference'] == len(_stamps(msgs, '/ship/reference'))
    # Every odometry sample that had its reference was answered, once, and recorded.
    refs = set(_stamps(msgs, '/ship/reference'))
    commands = _stamps(msgs, '/ship/cmd_wrench')
    assert commands == [ts for ts in odom if ts in refs]
    assert _stamps(msgs, '/ship/controller/diagnostics') == commands
    for _, m, _ in msgs.get('/ship/cmd_wrench', []):
        assert math.isfinite(m.wrench.force.x) and math.isfinite(m.wrench.torque.z)


def test_refused_odometry_is_answered_with_zero_thrust_and_the_run_goes_on(tmp_path):
    # A heading noise of 1e308 rad overflows to an infinite heading in about 1 sample of 10:
    # the plant publishes it as NaN (an infinite angle has no quaternion; quaternion_from_yaw
    # raised "math domain error" before), the controller refuses it and, in lockstep, answers
    # at once with zero thrust and status REFUSED_ODOMETRY. The other samples are controlled.
    scenario = tmp_path / 'heading_noise.yaml'
    scenario.write_text('base: paper\nduration: 4\nodometry: {heading_sigma: 1.0e+308}\n')
    bag = tmp_path / 'divergence_refused_odometry'
    proc = run_sil('--scenario', scenario, '--out', bag, timeout=120)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    assert 'Traceback' not in out
    _no_traceback(run_log_dir(bag))
    msgs = read_mcap(bag)
    odom = msgs['/ship/odom']
    assert len(odom) == 200
    refused = {ts for ts, m, _ in odom if math.isnan(m.pose.pose.orientation.z)}
    assert 5 < len(refused) < 60, len(refused)
    # Exactly one command per odometry sample, stamped like it.
    commands = {ts: m for ts, m, _ in msgs['/ship/cmd_wrench']}
    assert sorted(commands) == [ts for ts, _, _ in odom]
    diags = {ts: m for ts, m, _ in msgs['/ship/controller/diagnostics']}
    assert sorted(diags) == sorted(commands)
    status_refused = 3  # ControllerDiagnostics.STATUS_REFUSED_ODOMETRY
    assert {ts for ts, d in diags.items() if d.status == status_refused} == refused
    for ts in refused:
        assert (commands[ts].wrench.force.x, commands[ts].wrench.torque.z) == (0.0, 0.0)
        assert math.isnan(diags[ts].x_e) and diags[ts].step == ts // 20_000_000
    assert all(diags[ts].status == 0 for ts in diags if ts not in refused)
    assert any(commands[ts].wrench.force.x != 0.0 for ts in commands if ts not in refused)
    # The count is in the controller's "finished with" line, which run_sil prints.
    counted = re.search(r"controller: \{.*'refused_odometry': (\d+)", proc.stdout)
    assert counted and int(counted.group(1)) == len(refused), proc.stdout
    assert published_counts(bag)['/ship/cmd_wrench'] == 200
