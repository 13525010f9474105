"""The SIL end to end: real node processes over real DDS, bags read by an independent reader."""

import math
import re

from conftest import ROOT
import numpy as np
import pytest
from ship_sil.analysis.tracking import settling_time
from ship_sil.run.closed_loop import simulate
from ship_sil.scenario import BUILTIN
from sil_helpers import allocator_exchange, published_counts, read_mcap, run_sil
import yaml

pytestmark = pytest.mark.ros
TOPICS = ('/clock', '/ship/odom', '/ship/reference', '/ship/cmd_wrench',
          '/ship/controller/diagnostics')  # one message per step
STATUS = '/ship/plant/status'  # one at each whole second of sim time, and the final counts
#: The visual topics of the 450-s paper run: the whole path once (planner); the track every
#: 2 s and the markers every 0.2 s of sim time (made by the recorder).
VISUAL = {'/ship/reference_path': 1, '/ship/travelled_path': 225, '/ship/markers': 2250}
ALL_TOPICS = TOPICS + (STATUS,) + tuple(VISUAL)


@pytest.fixture(scope='module')
def paper_msgs(paper_bag):
    return read_mcap(paper_bag)


def _yaw(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def test_every_topic_has_one_message_per_step(paper_bag, paper_msgs):
    steps = BUILTIN['paper'].steps
    assert steps == 22500
    expected = {**{t: steps for t in TOPICS}, STATUS: 451, **VISUAL}
    assert {t: len(m) for t, m in paper_msgs.items()} == expected
    # The count in the bag equals the count each node published (the recorder's own topics
    # are counted in the bag only).
    made = ('/ship/travelled_path', '/ship/markers')
    assert published_counts(paper_bag) == {t: n for t, n in expected.items() if t not in made}
    meta = yaml.safe_load((paper_bag / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert {t['topic_metadata']['name']: t['message_count']
            for t in info['topics_with_message_count']} == expected
    # The plant's final status: every command taken and applied, none refused.
    final = {kv.key: kv.value for kv in paper_msgs[STATUS][-1][1].status[0].values}
    assert final == {'received': '22500', 'applied': '22500', 'rejected': '0', 'stale': '0',
                     'late': '0', 'timeouts': '0', 'dropped': '0'}
    assert paper_msgs[STATUS][-1][0] == 450 * 10 ** 9


def test_stamps_are_sim_time_steps(paper_msgs):
    for topic in TOPICS:
        times = np.array([ts for ts, _, _ in paper_msgs[topic]])
        np.testing.assert_array_equal(np.sort(times), np.arange(22500) * 20_000_000)


def test_paper_results_from_the_bag_alone(paper_msgs):
    odom = {ts: m for ts, m, _ in paper_msgs['/ship/odom']}
    ref = {ts: m for ts, m, _ in paper_msgs['/ship/reference']}
    t = np.array(sorted(odom)) * 1e-9
    pos = np.array([math.hypot(odom[k].pose.pose.position.x - ref[k].x,
                               odom[k].pose.pose.position.y - ref[k].y) for k in sorted(odom)])
    head = np.array([abs(math.remainder(_yaw(odom[k].pose.pose.orientation) - ref[k].yaw,
                                        2 * math.pi)) for k in sorted(odom)])
    assert settling_time(t, pos, 0.1) < 65.0
    assert settling_time(t, head, 0.05) < 2.0


def test_odometry_matches_the_offline_closed_loop(paper_msgs):
    offline = simulate(BUILTIN['paper'])
    odom = sorted(paper_msgs['/ship/odom'], key=lambda x: x[0])
    xy = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for _, m, _ in odom])
    assert np.abs(xy - offline.state[:, :2]).max() <= 1e-6
    cmd = sorted(paper_msgs['/ship/cmd_wrench'], key=lambda x: x[0])
    tau = np.array([[m.wrench.force.x, m.wrench.torque.z] for _, m, _ in cmd])
    assert np.abs(tau - offline.cmd).max() <= 1e-6


def test_bag_is_self_describing(paper_bag):
    info = yaml.safe_load((paper_bag / 'metadata.yaml').read_text())
    custom = info['rosbag2_bagfile_information']['custom_data']
    scenario = yaml.safe_load(custom['scenario'])
    assert scenario['name'] == 'paper' and scenario['gains']['k'] == 0.03
    assert scenario['model']['m22'] == 250.0 and scenario['duration'] == 450.0
    assert custom['command_line'].startswith('scripts/run_sil.py --out ')
    assert custom['revision'] not in ('', 'unknown')
    for topic in info['rosbag2_bagfile_information']['topics_with_message_count']:
        qos = topic['topic_metadata']['offered_qos_profiles']
        assert qos and qos[0]['reliability'] == 'reliable', topic


def test_bag_reads_with_rosbags_too(paper_bag):
    from rosbags.highlevel import AnyReader
    with AnyReader([paper_bag]) as reader:
        assert {c.topic for c in reader.connections} == set(ALL_TOPICS)
        assert reader.message_count == 5 * 22500 + 451 + sum(VISUAL.values())
        conn = next(c for c in reader.connections if c.topic == '/ship/reference')
        _, _, raw = next(reader.messages(connections=[conn]))
        msg = reader.deserialize(raw, conn.msgtype)
        assert msg.step == 0 and math.isclose(msg.u, 0.3)


def test_two_runs_give_identical_payloads(tmp_path):
    # The second run also uses the other executor: the result must not depend on it.
    payloads = []
    for i, executor in enumerate(('events', 'single')):
        run_sil('--scenario', 'paper_drag', '--duration', 40, '--executor', executor,
                '--out', tmp_path / f'run{i}')
        msgs = read_mcap(tmp_path / f'run{i}')
        payloads.append({t: sorted((ts, raw) for ts, _, raw in m) for t, m in msgs.items()})
    assert payloads[0].keys() == set(ALL_TOPICS)
    assert payloads[0] == payloads[1]


def test_the_full_paper_run_repeats_bit_for_bit(paper_bag, paper_msgs, tmp_path):
    run_sil('--out', tmp_path / 'again')
    again = read_mcap(tmp_path / 'again')
    for topic in ALL_TOPICS:
        assert sorted((ts, raw) for ts, _, raw in again[topic]) == \
            sorted((ts, raw) for ts, _, raw in paper_msgs[topic]), topic


def test_in_process_run_gives_the_payloads_of_the_process_per_node_run(paper_msgs, tmp_path):
    # The same nodes in one process and one executor (ship_sil.run.inprocess): every message of
    # the full paper run is byte for byte the one the four processes published, but for the
    # CDR's trailing padding. Between processes Fast DDS pads a payload to 4 bytes with
    # zeros (ControllerDiagnostics: 110 bytes of data, 112 recorded); within a process the
    # recorder gets the 110. Both decode to the same message.
    proc = run_sil('--in-process', '--out', tmp_path / 'one')
    assert 'lockstep, in one process' in proc.stdout
    one = read_mcap(tmp_path / 'one')
    assert one.keys() == paper_msgs.keys()
    for topic in TOPICS:
        assert len(one[topic]) == 22500, topic
        mine = sorted((ts, raw) for ts, _, raw in one[topic])
        theirs = sorted((ts, raw) for ts, _, raw in paper_msgs[topic])
        assert [t for t, _ in mine] == [t for t, _ in theirs], topic
        for (t, a), (_, b) in zip(mine, theirs):
            assert a == b or (len(b) % 4 == 0 and len(b) - len(a) in (1, 2, 3)
                              and b == a + bytes(len(b) - len(a))), (topic, t, a, b)
    # The visual topics (the recorder's own, and the planner's path) are the same bytes.
    for topic in VISUAL:
        assert [(ts, raw) for ts, _, raw in one[topic]] == \
            [(ts, raw) for ts, _, raw in paper_msgs[topic]], topic


def test_realtime_mode_paces_to_the_wall_clock(tmp_path):
    proc = run_sil('--duration', 4, '--realtime', '--out', tmp_path / 'rt')
    m = re.search(r'stepping took ([0-9.]+) s \(([0-9.]+)x real time', proc.stdout)
    # 200 steps of 20 ms: the first to the last message span 3.98 s of wall time; a paced
    # run cannot be faster than that (the upper bound only catches a stalled pacer).
    assert m and 3.9 < float(m.group(1)) < 8.0, proc.stdout
    counts = {t: len(v) for t, v in read_mcap(tmp_path / 'rt').items()}
    # The plant and planner publish every sample, and the bag has all of them.
    for topic in ('/clock', '/ship/odom', '/ship/reference'):
        assert counts[topic] == 200, proc.stdout
    # Every odometry sample is answered, and every answer is in the bag: the plant starts only
    # when every reader has matched its writers, and the planner's first window has been
    # acknowledged by the controller before that, so reference 0 is there before odometry 0.
    pattern = r'(\S+)\s+\d+ messages recorded, (\d+) published'
    published = {t: int(n) for t, n in re.findall(pattern, proc.stdout)}
    for topic in ('/ship/cmd_wrench', '/ship/controller/diagnostics'):
        assert counts[topic] == published[topic] == 200, proc.stdout


def test_bad_arguments_exit_2_without_traceback(tmp_path):
    (tmp_path / 'exists').mkdir()
    cases = [(['--scenario', 'nope'], 'not a built-in scenario'),
             (['--duration', '-3'], '--duration: must be a positive number'),
             (['--out', tmp_path / 'exists'], 'exists; choose another directory or add '
                                              '--overwrite'),
             (['--in-process', '--realtime'], "--in-process: runs the project's nodes in "
                                              'lockstep only')]
    for args, message in cases:
        proc = run_sil(*args, check=False, timeout=60)
        assert proc.returncode == 2, proc.stderr
        assert message in proc.stderr and 'Traceback' not in proc.stderr
    assert list((tmp_path / 'exists').iterdir()) == []
    assert not (ROOT / 'bags' / 'nope').exists()


def _vessel_line_over_dds(vessel, speed, tmp_path):
    """Run 10 s of a vessel on a line through the SIL; return (bag messages, offline, odom).

    The odometry is checked against the offline loop's, sample for sample.
    """
    from ship_sil.scenario import load_scenario
    scenario_file = tmp_path / f'{vessel}_line.yaml'
    scenario_file.write_text(
        f'name: {vessel}_line\nvessel: {vessel}\nduration: 10\n'
        f'path: {{kind: line, speed: {speed}, heading: 0.0}}\n'
        f'reference_initial: {{equilibrium: true}}\ninitial_state: {{y: 0.5, u: {speed}}}\n'
        'controller: {law: robust}\n')
    bag = tmp_path / 'bag'
    run_sil('--scenario', scenario_file, '--out', bag, '--no-visuals')
    msgs = read_mcap(bag)
    offline = simulate(load_scenario(str(scenario_file)))
    odom = sorted(msgs['/ship/odom'], key=lambda x: x[0])
    xy = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for _, m, _ in odom])
    assert len(xy) == 500 and np.abs(xy - offline.state[:, :2]).max() <= 1e-6
    return msgs, offline, odom


def test_a_vessel_with_thrusters_over_dds_matches_the_offline_loop(tmp_path):
    """The Otter's hull and propellers in the plant node give the offline loop's run.

    thrusters.* and model.* parameters; odometry and commands sample for sample.
    """
    msgs, offline, _ = _vessel_line_over_dds('otter', 1.5, tmp_path)
    cmd = sorted(msgs['/ship/cmd_wrench'], key=lambda x: x[0])
    tau = np.array([[m.wrench.force.x, m.wrench.torque.z] for _, m, _ in cmd])
    assert np.abs(tau - offline.commanded).max() <= 1e-6
    # cmd_wrench is the law's command; the wrench the propellers made (their lag) differs
    assert np.abs(offline.cmd - offline.commanded).max() > 1.0
    # thrusters/state: per period t_k, the thrust each propeller made; its surge and yaw are
    # the wrench the offline plant applied (port at y = +0.395 m: yaw = 0.395 (T_stbd - T_port))
    states = sorted(msgs['/ship/thrusters/state'], key=lambda x: x[0])
    assert [ts for ts, _, _ in states] == [k * 20_000_000 for k in range(500)]
    assert all(list(m.name) == ['port', 'starboard'] for _, m, _ in states)
    thrust = np.array([list(m.effort) for _, m, _ in states])
    made = np.column_stack([thrust.sum(axis=1), 0.395 * (thrust[:, 1] - thrust[:, 0])])
    assert np.abs(made - offline.cmd).max() <= 1e-6
    setpoints = sorted(msgs['/ship/thrusters/setpoint'], key=lambda x: x[0])
    asked = np.array([list(m.effort) for _, m, _ in setpoints])
    assert len(asked) == 500 and asked.max() <= 119.62 and asked.min() >= -66.67


def test_a_propeller_and_rudder_over_dds_the_plants_actuator_topics_and_the_allocator(
        tmp_path):
    """The KVLCC2 through the SIL, then its boat-side allocator.

    The plant node: odometry as the offline loop's; thrusters/setpoint and thrusters/state
    carry the propeller and the rudder angle (main/angle), turned at most 15.8 deg/s within
    +-35 deg. The allocator node (config/allocator_kvlcc2.yaml): thrusters/main/thrust and
    thrusters/main/pos as the core allocates them at the odometry's velocity.
    """
    from ship_core.allocation import slewed, SteeredAllocator
    from ship_sil.vessels import load_vessel
    msgs, _, odom = _vessel_line_over_dds('kvlcc2', 1.0, tmp_path)
    states = sorted(msgs['/ship/thrusters/state'], key=lambda x: x[0])
    setpoints = sorted(msgs['/ship/thrusters/setpoint'], key=lambda x: x[0])
    assert len(states) == len(setpoints) == 500
    assert all(list(m.name) == ['main', 'main/angle'] for _, m, _ in states + setpoints)
    angle = np.array([m.position[1] for _, m, _ in states])
    asked = np.array([m.position[1] for _, m, _ in setpoints])
    steps = np.abs(np.diff(np.concatenate([[0.0], angle])))
    assert steps.max() <= 0.27576 * 0.02 + 1e-12 and np.abs(asked).max() <= 0.61087
    assert np.abs(angle).max() > 0.05  # the rudder steered
    rates = np.array([m.velocity[1] for _, m, _ in states])
    assert np.abs(rates * 0.02 - np.diff(np.concatenate([[0.0], angle]))).max() < 1e-12
    thrust = np.array([m.effort[0] for _, m, _ in states])
    assert thrust.min() > 0.0 and np.array([m.effort[1] for _, m, _ in states]).any()
    # the boat-side allocator at the last odometry's velocity, the bag's commands
    cmd = sorted(msgs['/ship/cmd_wrench'], key=lambda x: x[0])
    commands = [(m.wrench.force.x, m.wrench.torque.z) for _, m, _ in cmd][::25]
    twist = odom[-1][1].twist.twist
    velocity = (twist.linear.x, twist.linear.y, twist.angular.z)
    config = ROOT / 'ship_allocator' / 'config' / 'allocator_kvlcc2.yaml'
    got, code, log = allocator_exchange(commands, tmp_path, config=config, names=('main',),
                                        extra=('pos',), velocity=velocity)
    assert len(got['achieved']) == len(commands), log
    vessel = load_vessel('kvlcc2')
    core = SteeredAllocator(vessel.thrusters, vessel.allocation)
    want, angles, goals = [], [0.0], [0.0]
    for tau in commands:  # stamped 1 s apart: the rudder turned towards the last angle sent
        angles = slewed(vessel.thrusters, angles, goals, 1.0 if want else 0.0)
        want.append(core.allocate(*tau, velocity, angles=angles))
        goals = want[-1].angles
    assert got['main'][:-1] == pytest.approx([w.thrusts[0] for w in want], abs=1e-12)
    assert got['main'][-1] == 0.0 and code == 130, log  # zero thrust on the way out
    assert got['main/pos'] == pytest.approx([w.angles[0] for w in want], abs=1e-12)
    assert max(abs(a) for a in got['main/pos']) > 0.01
    a = got['achieved'][-1].wrench
    assert (a.force.x, a.force.y, a.torque.z) == pytest.approx(
        (want[-1].surge, want[-1].sway, want[-1].yaw), abs=1e-9)
