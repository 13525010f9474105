"""A controller of another project in the loop: run_sil.py --controller CMD.

The two example controllers under examples/ (los_autopilot, faulty_controller) are separate
ament packages that know the SIL only from docs/controller_interface.md; they run here as
their own processes over real DDS, and the bags are read back with the mcap reader.
"""

import json
import math
import subprocess
import sys

from conftest import ROOT
import pytest
from sil_helpers import campaign_rows, read_mcap, run_campaign, run_sil
from test_vessel import run_against_emulator

pytestmark = pytest.mark.ros

ARGS = '--ros-args -r __ns:={namespace} -p use_sim_time:={use_sim_time}'
LOS = '{python} -m los_autopilot.node ' + ARGS
FAULTY = '{python} -m faulty_controller.node ' + ARGS


def faulty(**params):
    """Return the faulty controller's command line with params (all its faults off first)."""
    values = {'nan_every': 0, 'twice_every': 0, **params}
    return FAULTY + ''.join(f' -p {k}:={v}' for k, v in values.items())


def payloads(bag):
    return {topic: [raw for _, _, raw in msgs] for topic, msgs in read_mcap(bag).items()}


def last_status(msgs):
    """Return {key: int} of the newest plant/status message."""
    return {kv.key: int(kv.value) for kv in msgs['/ship/plant/status'][-1][1].status[0].values}


def test_example_autopilot_is_deterministic_whatever_the_start_order(tmp_path):
    """Two runs, the second with the processes started in another order and late: same bytes."""
    a, b = tmp_path / 'a', tmp_path / 'b'
    first = run_sil('--duration', 20, '--controller', LOS, '--out', a)
    # ... and with the autopilot's parameters file, which holds its defaults.
    config = ROOT / 'examples' / 'los_autopilot' / 'config' / 'los_autopilot.yaml'
    run_sil('--duration', 20, '--controller', f'{LOS} --params-file {config}', '--out', b,
            '--start-order', 'plant,controller,planner,recorder', '--start-delay', 0.5)
    pa, pb = payloads(a), payloads(b)
    assert pa == pb
    assert len(pa['/ship/odom']) == len(pa['/ship/cmd_wrench']) == 1000
    assert '/ship/controller/diagnostics' not in pa or not pa['/ship/controller/diagnostics']
    assert '1000 received by the plant' in first.stdout
    status = last_status(read_mcap(a))
    assert status['received'] == status['applied'] == 1000
    assert not any(status[k] for k in ('rejected', 'stale', 'late', 'timeouts'))


def test_the_loop_answers_each_sample_with_the_reference_of_its_stamp(tmp_path):
    """The bag's commands are the law's for the bag's odometry and same-stamp reference."""
    sys.path.insert(0, str(ROOT / 'examples' / 'los_autopilot'))
    from los_autopilot.law import LosAutopilot, LosGains
    bag = tmp_path / 'bag'
    run_sil('--duration', 10, '--controller', LOS, '--out', bag)
    msgs = read_mcap(bag)

    def ns(m):
        return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec

    refs = {ns(m): m for _, m, _ in msgs['/ship/reference']}
    law = LosAutopilot(LosGains())
    for (_, odom, _), (_, cmd, _) in zip(msgs['/ship/odom'], msgs['/ship/cmd_wrench']):
        assert ns(cmd) == ns(odom)
        p, q, t = odom.pose.pose.position, odom.pose.pose.orientation, odom.twist.twist
        psi = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y ** 2 + q.z ** 2))
        r = refs[ns(odom)]
        tau = law.command(ns(odom) * 1e-9, (p.x, p.y, psi, t.linear.x, t.linear.y,
                                            t.angular.z),
                          (r.x, r.y, r.yaw, r.u, r.v, r.r, r.tau_u, r.tau_r))
        assert tau == (cmd.wrench.force.x, cmd.wrench.torque.z)


def test_resim_reruns_the_bags_controller_command(tmp_path):
    bag = tmp_path / 'bag'
    run_sil('--duration', 10, '--controller', LOS, '--out', bag)
    proc = subprocess.run([sys.executable, 'scripts/resim_controller.py', str(bag),
                           '--fail-on-difference'], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'identical to the recording' in proc.stdout and '500/500 identical' in proc.stdout


def test_a_faulty_controllers_faults_are_named_counted_and_recorded(tmp_path):
    """A NaN every 100th sample, a second answer every 150th: exit 3, a complete bag."""
    bag = tmp_path / 'bag'
    proc = run_sil('--duration', 10, '--controller', faulty(nan_every=100, twice_every=150),
                   '--out', bag, check=False)
    assert proc.returncode == 3, proc.stdout[-2000:] + proc.stderr[-2000:]
    # NaN at k = 100, 200, 300, 400; twice at 150, 300, 450 (the second answer comes when the
    # plant is at the next step: ignored, whatever it holds).
    assert '4 commands rejected: not finite or beyond 1e+09' in proc.stderr
    assert '3 commands stale: stamped for another step' in proc.stderr
    assert "plant: {'stale': 3, 'rejected': 4}" in proc.stdout
    assert 'Traceback' not in proc.stderr
    msgs = read_mcap(bag)
    assert len(msgs['/ship/odom']) == 500 and len(msgs['/ship/cmd_wrench']) == 503
    status = last_status(msgs)
    assert (status['received'], status['applied'], status['rejected'], status['stale']) == \
        (503, 500, 4, 3)
    assert msgs['/ship/plant/status'][-1][1].status[0].level == 1  # WARN
    # The bag has every command as sent: five NaN (k = 300 twice); the plant applied zero
    # thrust for the four it took, and the ship's state stayed finite.
    nan = [m for _, m, _ in msgs['/ship/cmd_wrench'] if math.isnan(m.wrench.force.x)]
    assert len(nan) == 5
    assert all(math.isfinite(m.pose.pose.position.x) for _, m, _ in msgs['/ship/odom'])


def test_commands_before_sample_zero_are_ignored_and_the_loop_starts_at_zero(tmp_path):
    """A controller that sends zero commands on its own timer until its first odometry."""
    bag = tmp_path / 'bag'
    proc = run_sil('--duration', 2, '--controller', faulty(early='true'), '--out', bag,
                   check=False)
    assert proc.returncode == 3, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert 'commands stale: stamped for another step, or sent before sample 0' in proc.stderr
    msgs = read_mcap(bag)
    odom = sorted(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                  for _, m, _ in msgs['/ship/odom'])
    assert odom == [k * 20_000_000 for k in range(100)]
    assert len(msgs['/ship/reference']) == 100
    status = last_status(msgs)
    assert status['applied'] == 100 and status['stale'] >= 1, status


def test_a_controller_that_stops_answering_ends_the_run_naming_it(tmp_path):
    bag = tmp_path / 'bag'
    proc = run_sil('--duration', 10, '--controller', faulty(skip_at=100), '--out', bag,
                   check=False)
    assert proc.returncode == 1, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert 'the controller stopped answering' in proc.stderr
    assert 'no command for the odometry of t = 2.00 s' in proc.stderr
    msgs = read_mcap(bag)  # a valid bag with everything up to the stop
    assert len(msgs['/ship/odom']) == 101 and len(msgs['/ship/cmd_wrench']) == 100


def test_a_controller_that_exits_fails_the_run(tmp_path):
    bag = tmp_path / 'bag'
    proc = run_sil('--duration', 10, '--controller', faulty(exit_at=50), '--out', bag,
                   check=False)
    assert proc.returncode == 1, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert 'controller (pid' in proc.stderr and 'exited with code 3' in proc.stderr
    assert 'exiting on sample 50' in proc.stderr
    assert len(read_mcap(bag)['/ship/cmd_wrench']) == 50


def test_example_autopilot_in_realtime(tmp_path):
    bag = tmp_path / 'bag'
    proc = run_sil('--duration', 5, '--realtime', '--controller', LOS, '--out', bag)
    msgs = read_mcap(bag)
    assert '250 received by the plant' in proc.stdout or 'received by the plant' in proc.stdout
    status = last_status(msgs)
    assert len(msgs['/ship/cmd_wrench']) == status['received'] >= 240
    assert status['applied'] == 250


def test_late_answers_in_realtime_are_counted_and_the_step_goes_on(tmp_path):
    """Every 10th answer 0.1 s (5 periods) late: counted as late, the run ends normally."""
    bag = tmp_path / 'bag'
    proc = run_sil('--duration', 4, '--realtime', '--controller',
                   faulty(late_every=10, delay=0.1), '--out', bag)
    status = last_status(read_mcap(bag))
    assert status['applied'] == 200 and status['late'] >= 10, status
    assert "plant: {'late':" in proc.stdout


def test_example_autopilot_drives_the_emulated_vessel(vessel_env, tmp_path):
    """--plant CMD (the NMEA driver) with --controller CMD: both foreign to run_sil."""
    run_against_emulator(vessel_env, tmp_path, ('--controller', LOS))
    from ship_sil.analysis.metrics import load_run, metrics
    m = metrics(load_run(tmp_path / 'bag'))
    assert m['final']['position_m'] < 0.2, m['final']
    msgs = read_mcap(tmp_path / 'bag')
    assert len(msgs['/ship/cmd_wrench']) > 0.9 * 20 * 50


def test_a_campaign_compares_controllers(tmp_path):
    spec = tmp_path / 'cmp.yaml'
    spec.write_text(f'name: cmp\nscenario: paper\nsteady_after: 5\n'
                    f'grid:\n  duration: [10.0]\n  controller: [paper, {json.dumps(LOS)}]\n')
    rows = campaign_rows(spec, tmp_path / 'out')
    assert len(rows) == 2 and 'controller' in rows[0]
    assert all(r['status'] == 'ok' for r in rows), rows
    # Different controllers, different runs.
    assert rows[0]['tau_u_rms_n'] != rows[1]['tau_u_rms_n']
    proc = run_campaign(spec, tmp_path / 'offline', '--engine', 'offline')
    # The offline engine runs the project's laws only: the spec is refused before any run.
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1, proc.stderr
    assert "--engine offline: runs the project's laws only" in proc.stderr
    assert not (tmp_path / 'offline').exists()


@pytest.mark.parametrize('args, message', [
    (['--controller', 'no-such-controller'],
     "--controller: 'no-such-controller' is neither paper nor an executable command"),
    (['--controller', '{python} {nope}'], '--controller: cannot use'),
    (['--controller', LOS, '--in-process'], '--in-process: runs the project'),
])
def test_bad_controller_options_are_one_line(args, message, tmp_path):
    proc = run_sil(*args, '--out', tmp_path / 'bag', check=False, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().count('\n') == 0 and message in proc.stderr, proc.stderr
    assert not (tmp_path / 'bag').exists()


def _failure_line(proc) -> str:
    """Return run_sil's line that says why the run failed."""
    return next((ln for ln in proc.stderr.splitlines() if ln.startswith('run_sil: ') and (
        'stopping the other nodes' in ln or 'broke the contract' in ln)), '')


@pytest.mark.parametrize('command, message', [
    # a BEST_EFFORT publisher: the plant never matches it
    (faulty(command_reliability='best_effort'),
     'the controller: /ship/faulty_controller: its publisher on /ship/cmd_wrench is '
     'BEST_EFFORT: the plant and the recorder subscribe RELIABLE'),
    # started without -r __ns:={namespace}: its topics are elsewhere
    (FAULTY.replace(' -r __ns:={namespace}', '') + ' -p nan_every:=0 -p twice_every:=0',
     'the controller: no controller on /ship/odom, /ship/reference, /ship/cmd_wrench '
     '(namespace /ship searched); /faulty_controller has /cmd_wrench, /odom, /reference '
     "instead: start it in the run's namespace"),
    # no parameter services: the handshake cannot ask it
    (faulty(parameter_services='false'),
     'the controller: /ship/faulty_controller has no /ship/faulty_controller/get_parameters '
     'service'),
    # still loading when the nodes give up
    (faulty(start_delay=30.0), 'the controller: no controller on /ship/odom, /ship/reference, '
     '/ship/cmd_wrench yet (namespace /ship searched'),
])
def test_a_controller_that_cannot_start_is_told_why_in_one_line(command, message, tmp_path):
    """The start-up fails (exit 1) with a line that says what is wrong with the controller."""
    proc = run_sil('--duration', 5, '--controller', command, '--controller-timeout', 8,
                   '--out', tmp_path / 'bag', check=False, timeout=180)
    line = _failure_line(proc)
    assert proc.returncode == 1 and message in line, (proc.returncode, proc.stderr[-3000:])
    assert 'start-up failed' in line and 'Traceback' not in proc.stderr
    assert 'run_sil: waiting for the controller: ' in proc.stderr  # said while it waited


def test_a_slow_controller_is_waited_for_with_controller_timeout(tmp_path):
    """A controller that takes 12 s to create its node runs with --controller-timeout 40."""
    proc = run_sil('--duration', 4, '--controller', faulty(start_delay=12.0),
                   '--controller-timeout', 40, '--out', tmp_path / 'bag', timeout=240)
    assert 'run_sil: waiting for the controller: no controller on /ship/odom' in proc.stderr
    assert '200 received by the plant' in proc.stdout


def test_a_shallow_reference_history_is_named_when_the_run_stalls(tmp_path):
    """KEEP_LAST 10 on reference: the stall says what the graph cannot show.

    The references of the first samples are gone (the planner runs 50 ahead), this
    controller never answers, and the stall says why it may be.
    """
    proc = run_sil('--duration', 4, '--controller', faulty(reference_depth=10), '--out',
                   tmp_path / 'bag', check=False, timeout=180)
    line = _failure_line(proc)
    assert proc.returncode == 1 and 'the run stalled' in line, proc.stderr[-2000:]
    assert 'the controller: it matched odom, reference and cmd_wrench and stopped answering: ' \
        'if its subscription to reference is KEEP_LAST with a depth below 100' in line


def test_a_controller_that_also_answers_on_a_timer_exits_3(tmp_path):
    """A 200 Hz timer republishing the newest command, also after the last sample."""
    proc = run_sil('--duration', 4, '--controller', faulty(timer_rate=200.0), '--out',
                   tmp_path / 'bag', check=False, timeout=180)
    line = _failure_line(proc)
    assert proc.returncode == 3, (proc.returncode, proc.stdout[-2000:], proc.stderr[-2000:])
    assert line.startswith('run_sil: the controller broke the contract')
    assert 'commands stale' in line or 'commands recorded that the plant never took' in line
