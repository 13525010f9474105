"""A simulator of another project as the lockstep plant: run_sil.py --plant CMD --plant-clock sim.

The example plant under examples/twin_hull_plant is an ament package of its own that knows the
SIL only from docs/plant_interface.md; it runs here as its own process over real DDS with the
project's planner, controller (or the example LOS autopilot) and recorder, and the bags are
read back with the mcap reader.
"""

import json
from pathlib import Path
import subprocess
import sys

from conftest import ROOT
import pytest
from sil_helpers import campaign_rows, read_mcap, run_campaign, run_sil

pytestmark = pytest.mark.ros

PLANT = ('{python} -m twin_hull_plant.node --ros-args -r __ns:={namespace} --params-file '
         'examples/twin_hull_plant/config/twin_hull_plant.yaml -p scenario:={scenario} '
         '-p mode:={mode} -p odom_subscribers:={odom_subscribers} '
         '-p clock_subscribers:={clock_subscribers}')
LOS = ('{python} -m los_autopilot.node --ros-args -r __ns:={namespace} '
       '-p use_sim_time:={use_sim_time}')
FOREIGN = ('--plant', PLANT, '--plant-clock', 'sim')
LABEL = 'plant (command: python -m twin_hull_plant.node ...)'


def payloads(bag):
    return {topic: [raw for _, _, raw in msgs] for topic, msgs in read_mcap(bag).items()}


def ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def check_loop(bag, steps):
    """Every sample published once on the grid, answered once, its thrusts the hull's."""
    sys.path.insert(0, str(ROOT / 'examples' / 'twin_hull_plant'))
    from twin_hull_plant.hull import HullParams, thrusts
    msgs = read_mcap(bag)
    period = 1_000_000_000 // 50
    for topic in ('/ship/odom', '/ship/cmd_wrench', '/ship/thrusters/state'):
        assert [ns(m) for _, m, _ in msgs[topic]] == [k * period for k in range(steps)], topic
    assert [m.clock.sec * 10**9 + m.clock.nanosec for _, m, _ in msgs['/clock']] == \
        [k * period for k in range(steps)]
    odom0 = msgs['/ship/odom'][0][1]
    assert (odom0.pose.pose.position.x, odom0.pose.pose.position.y) == (0.12, 2.5)  # paper
    assert odom0.header.frame_id == 'odom' and odom0.child_frame_id == 'base_link'
    hull = HullParams()  # the example's params file holds its defaults
    for (_, cmd, _), (_, state, _) in zip(msgs['/ship/cmd_wrench'],
                                          msgs['/ship/thrusters/state']):
        assert tuple(state.effort) == thrusts(hull, cmd.wrench.force.x, cmd.wrench.torque.z)
    return msgs


def test_the_example_plant_is_deterministic_whatever_the_start_order(tmp_path):
    a, b = tmp_path / 'a', tmp_path / 'b'
    first = run_sil('--duration', 6, *FOREIGN, '--out', a)
    run_sil('--duration', 6, *FOREIGN, '--out', b, '--start-order',
            'plant,controller,planner,recorder', '--start-delay', 0.5)
    pa, pb = payloads(a), payloads(b)
    assert pa == pb
    assert len(pa['/ship/odom']) == 300
    check_loop(a, 300)
    assert (a / 'metadata.yaml').exists()
    # The plant's topics are the plant's in the summary, never the controller's.
    for topic in ('/clock', '/ship/odom', '/ship/thrusters/state'):
        line = next(ln for ln in first.stdout.splitlines() if ln.split()[:1] == [topic])
        assert 'published by the plant, not counted by the SIL (of 300 samples)' in line, line
    assert 'published by the controller' not in first.stdout
    assert 'lockstep, simulator command' in first.stdout


ROBUST = 'base: paper\nname: robust_short\ncontroller: {law: robust}\n'


@pytest.mark.parametrize('law', ['robust', 'los'])
def test_the_example_plant_with_other_controllers(tmp_path, law):
    args = ['--duration', 6, *FOREIGN, '--out', tmp_path / 'bag']
    if law == 'robust':
        (tmp_path / 'robust.yaml').write_text(ROBUST)
        args += ['--scenario', tmp_path / 'robust.yaml']
    else:
        args += ['--controller', LOS]
    run_sil(*args)
    msgs = check_loop(tmp_path / 'bag', 300)
    assert ('/ship/controller/estimate' in msgs) == (law == 'robust')


def test_the_example_plant_paces_itself_in_realtime(tmp_path):
    proc = run_sil('--duration', 3, *FOREIGN, '--realtime', '--out', tmp_path / 'bag')
    assert ', realtime, simulator command' in proc.stdout
    msgs = read_mcap(tmp_path / 'bag')
    assert len(msgs['/clock']) == len(msgs['/ship/odom']) == 150
    # Paced to the wall clock: 3 s of sim time take at least about 3 s of stepping.
    stepping = float(proc.stdout.split('stepping took ')[1].split(' s')[0])
    assert stepping > 2.5, proc.stdout


@pytest.mark.parametrize('fault, code, said', [
    ('double', 4, 'it published odometry stamped 1 s twice (publish each sample once'),
    ('skip', 4, 'it skipped odometry stamped 1 s (it published 1.02 s next'),
    ('off_grid', 4, "it published odometry stamped 1.01 s, off the scenario's grid of 0.02 s"),
    ('no_clock', 4, 'it published odometry up to 0.5 s but never /clock'),
    ('exit', 1, 'exited with code 0 before the end of the run'),
    ('stop', 1, 'stopped answering: no odometry after the command of t = 0.98 s'),
])
def test_each_fault_of_the_plant_is_named_in_one_line(tmp_path, fault, code, said):
    bag = tmp_path / 'bag'
    proc = run_sil('--duration', 2, '--plant', f'{PLANT} -p fault:={fault} -p fault_at:=50',
                   '--plant-clock', 'sim', '--out', bag, check=False)
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith('run_sil: ')]
    assert proc.returncode == code, proc.stderr[-2000:]
    assert said in lines[0] and LABEL in lines[0], lines
    if code == 4:
        assert 'broke the plant contract (docs/plant_interface.md)' in lines[0]
    assert 'Traceback' not in proc.stderr
    # A complete, finalised bag of everything until the stop.
    assert (bag / 'metadata.yaml').exists()
    msgs = read_mcap(bag)
    n = len(msgs['/ship/odom'])
    assert n == 50 if fault in ('exit', 'stop') else n > 25, n  # stopped at the fault or after
    assert ('/clock' in msgs and len(msgs['/clock']) > 0) == (fault != 'no_clock')


def test_a_plant_without_a_clock_publisher_is_named_from_the_graph(tmp_path):
    """No /clock publisher at all: the planner waits for it; run_sil names the plant's lack."""
    bag = tmp_path / 'bag'
    proc = run_sil('--duration', 2, '--plant', f'{PLANT} -p fault:=no_clock_publisher',
                   '--plant-clock', 'sim', '--controller-timeout', 5, '--out', bag,
                   check=False, timeout=300)
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith('run_sil: ')]
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert lines[0].startswith(f'run_sil: the {LABEL}: no node publishes /clock: a lockstep '
                               'plant publishes it (docs/plant_interface.md)'), lines
    assert 'Traceback' not in proc.stderr and (bag / 'metadata.yaml').exists()


@pytest.mark.parametrize('args, message', [
    (['--plant-clock', 'sim'], '--plant-clock sim: names how a --plant CMD keeps time'),
    (['--plant', PLANT, '--plant-clock', 'sim', '--in-process'],
     "--in-process: runs the project's nodes in lockstep only"),
])
def test_bad_arguments_are_one_line(args, message):
    proc = run_sil('--duration', 1, '--no-record', *args, check=False)
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1, proc.stderr
    assert message in proc.stderr


def test_a_campaign_names_the_foreign_plant_and_the_offline_engine_refuses_it(tmp_path):
    spec = tmp_path / 'plants.yaml'
    spec.write_text(f'name: plants\nscenario: paper\nsteady_after: 2\n'
                    f'grid:\n  duration: [3.0]\n  plant: [sim, {json.dumps(PLANT)}]\n')
    rows = campaign_rows(spec, tmp_path / 'out')
    assert [r['status'] for r in rows] == ['ok', 'ok'] and 'plant' in rows[0], rows
    assert rows[0]['plant'] == 'sim' and 'twin_hull_plant' in rows[1]['plant']
    # Another hull, another run.
    assert rows[0]['tau_u_rms_n'] != rows[1]['tau_u_rms_n']
    check_loop(tmp_path / 'out' / 'runs' / '0001' / 'bag', 150)
    proc = run_campaign(spec, tmp_path / 'offline', '--engine', 'offline')
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1, proc.stderr
    assert "--engine offline: runs the project's plant only" in proc.stderr
    assert not (tmp_path / 'offline').exists()


def test_startup_stress_with_the_foreign_plant(tmp_path):
    """A few starts in different orders (the 100 of docs/benchmarks.md are run by hand)."""
    out = tmp_path / 'startups.json'
    proc = subprocess.run([sys.executable, 'scripts/startup_stress.py', '--runs', '2',
                           '--duration', '1', '--plant', PLANT, '--json', out], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    summary = json.loads(out.read_text())['summary']
    assert summary['clean'] == summary['runs'] == 2, proc.stdout
    assert Path(summary['plant']) != Path('sim')


def test_trials_against_the_example_plant_identify_its_own_hull(tmp_path):
    """run_trial.py against another project's simulator in lockstep; identify_model.py on it.

    The example plant's hull is its own (twin_hull_plant/hull.py: linear and quadratic
    damping, |u|u and the like, two saturating propellers); the coupled structure holds it:
    x_uu = 20, y_vv = 40, n_rr = 10 (its config). The fit is not told them and prints no
    true values (the scenario's hull is not the plant's).
    """
    trials = tmp_path / 'trials.yaml'
    trials.write_text(
        'safety: {geofence_radius: 200.0, speed_max: 1.2, time_max: 300.0, odom_timeout: 0.5}\n'
        'manoeuvres:\n'
        '  - {kind: speed_steps, forces: [10.5, 31.5], hold: 15.0}\n'
        '  - {kind: zigzag, surge: 21.0, moment: 10.0, approach: 10.0, angle: 10.0,'
        ' switches: 6, duration: 80.0}\n'
        '  - {kind: zigzag, surge: 21.0, moment: -10.0, approach: 10.0, angle: 20.0,'
        ' switches: 4, duration: 80.0}\n'
        '  - {kind: pullout, surge: 21.0, moment: 10.0, approach: 10.0, duration: 20.0,'
        ' release: 20.0}\n')
    proc = subprocess.run([sys.executable, 'scripts/run_trial.py', '--trial-set', str(trials),
                           '--out', str(tmp_path / 'bag'), *FOREIGN], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert 'a simulator of another project in lockstep' in proc.stdout
    assert 'run_trial.py: the trial ran to its end' in proc.stdout
    proc = subprocess.run([sys.executable, 'scripts/identify_model.py', str(tmp_path / 'bag'),
                           '--vessel', 'paper', '--structure', 'coupled', '--hold-out',
                           'zigzag 20/20 starboard first', '--out', str(tmp_path / 'twin.yaml')],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    from sil_helpers import fitted_coefficients
    true = {'m11': 200.0, 'm22': 250.0, 'm33': 80.0, 'd11': 70.0, 'd22': 100.0, 'd33': 50.0,
            'x_uu': 20.0, 'y_vv': 40.0, 'n_rr': 10.0}
    got = fitted_coefficients(proc.stdout, true)
    for k, v in true.items():  # measured 2026-12-24: n_rr -0.08 %, the rest within 0.01 %
        assert got[k] == pytest.approx(v, rel=2e-3), (k, got[k])
    header = [x for x in proc.stdout.splitlines() if x.split()[:1] == ['coefficient']]
    assert header and 'true' not in header[0]
    line = [x for x in proc.stdout.splitlines() if 'zigzag 20/20 starboard first' in x and
            'heading RMS' in x]
    assert line and float(line[0].split('heading RMS')[1].split()[0]) < 0.05, line
