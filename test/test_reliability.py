"""Faults survived, bad input refused, nothing lost: real processes over real DDS."""

import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from conftest import ROOT
import pytest
from sil_helpers import read_mcap, run_sil

pytestmark = pytest.mark.ros


class SilProcess:
    """run_sil.py in the background, with its stderr lines time-stamped as they come."""

    def __init__(self, *args, env=None):
        self.proc = subprocess.Popen([sys.executable, 'scripts/run_sil.py', *map(str, args)],
                                     cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, env=env)
        self.lines = []
        self.out = []
        threading.Thread(target=self._read, args=(self.proc.stderr, self.lines),
                         daemon=True).start()
        threading.Thread(target=self._read, args=(self.proc.stdout, self.out),
                         daemon=True).start()

    @staticmethod
    def _read(stream, sink):
        for line in stream:
            sink.append((time.monotonic(), line))

    def children(self) -> dict:
        """Return {module name: pid} of the node processes started by run_sil."""
        out = {}
        for stat in Path('/proc').glob('[0-9]*/stat'):
            try:
                fields = stat.read_text().rsplit(')', 1)[1].split()
                if int(fields[1]) != self.proc.pid:
                    continue
                cmd = (stat.parent / 'cmdline').read_bytes().split(b'\0')
            except (OSError, IndexError, ValueError):
                continue
            for part in cmd:
                if part.startswith(b'ship_') and b'.' in part:
                    out[part.decode().split('.')[-1]] = int(stat.parent.name)
        return out

    def wait_for_children(self, n=4, timeout=30.0) -> dict:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            kids = self.children()
            if len(kids) >= n:
                return kids
            time.sleep(0.05)
        raise AssertionError(f'run_sil started only {self.children()}')

    def wait(self, timeout=120.0) -> int:
        return self.proc.wait(timeout)

    def stderr(self) -> str:
        return ''.join(line for _, line in self.lines)


def alive(pid: int) -> bool:
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except OSError:
        return False
    return state != 'Z'


def wait_for_recording(bag: Path, size: int = 20_000, timeout: float = 120.0) -> None:
    """Wait until the bag's MCAP file has grown past size bytes (the run is stepping)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        files = list(bag.glob('*.mcap'))
        if files and files[0].stat().st_size > size:
            return
        time.sleep(0.05)
    raise AssertionError(f'{bag} did not grow past {size} bytes')


def assert_valid_bag(bag: Path):
    from rosbags.highlevel import AnyReader
    assert (bag / 'metadata.yaml').exists(), list(bag.iterdir())
    with AnyReader([bag]) as reader:
        assert reader.message_count > 0
        return reader.message_count


@pytest.mark.parametrize('victim', ['plant_node', 'planner_node', 'controller_node',
                                    'inprocess'])
def test_a_node_killed_mid_run(tmp_path, victim):
    # inprocess: the one process of --in-process, recorder included (its bag is recovered).
    bag = tmp_path / 'bag'
    one = victim == 'inprocess'
    run = SilProcess('--out', bag, *(['--in-process'] if one else []))
    kids = run.wait_for_children(1 if one else 4)
    wait_for_recording(bag)  # let it step for a while
    os.kill(kids[victim], signal.SIGKILL)
    t_kill = time.monotonic()
    assert run.wait() == 1
    name = 'sil' if one else victim.replace('_node', '')
    hits = [t for t, line in run.lines if f'{name} (pid {kids[victim]}) exited with signal '
            f'SIGKILL' in line]
    assert hits and hits[0] - t_kill < 1.0, run.stderr()
    assert 'Traceback' not in run.stderr()
    assert_valid_bag(bag)
    assert not [m for m, pid in kids.items() if alive(pid)]


@pytest.mark.parametrize('in_process', [False, True])
@pytest.mark.parametrize('sig, code', [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_and_terminate(tmp_path, sig, code, in_process):
    bag = tmp_path / 'bag'
    run = SilProcess('--out', bag, *(['--in-process'] if in_process else []))
    kids = run.wait_for_children(1 if in_process else 4)
    wait_for_recording(bag)
    run.proc.send_signal(sig)
    assert run.wait() == code
    assert 'Traceback' not in run.stderr(), run.stderr()
    assert assert_valid_bag(bag) > 0
    assert not [m for m, pid in kids.items() if alive(pid)]


def test_recorder_killed_loses_at_most_one_second(tmp_path):
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from ship_ros_common.topics import QOS_DATA
    from ship_sil.run.isolation import claim_domain, release_domain
    domain = claim_domain()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    seen = []  # (wall time, stamp ns) of odometry as an independent probe received it
    try:
        probe = Node('probe', context=ctx)
        probe.create_subscription(Odometry, '/ship/odom', lambda m: seen.append(
            (time.monotonic(), m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)), QOS_DATA)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(probe)
        bag = tmp_path / 'bag'
        run = SilProcess('--out', bag, env=dict(os.environ, ROS_DOMAIN_ID=str(domain)))
        kids = run.wait_for_children()
        # The probe joins the run late (it is not part of the start-up gate): kill the
        # recorder once the probe has watched at least 300 steps over at least 2 s.
        deadline = time.monotonic() + 120.0
        while (len(seen) < 300 or time.monotonic() - seen[0][0] < 2.0) and \
                time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.01)
        os.kill(kids['recorder'], signal.SIGKILL)
        t_kill = time.monotonic()
        while run.proc.poll() is None:
            ex.spin_once(timeout_sec=0.01)
        assert run.wait() == 1
    finally:
        rclpy.shutdown(context=ctx)
        release_domain(domain)
    assert 'recovered' in run.stderr(), run.stderr()
    recorded = {ts for ts, _, _ in read_mcap(bag)['/ship/odom']}
    before = [ns for t, ns in seen if t < t_kill - 1.0]
    assert len(before) > 100, (len(seen), seen[:3], seen[-3:], t_kill, run.stderr())
    assert set(before) <= recorded
    assert not [m for m, pid in kids.items() if alive(pid)]


def _node(module, params, domain, tmp_path):
    from ship_sil.run.launch import write_params_file
    pfile = tmp_path / f'{module}.yaml'
    write_params_file(pfile, params)
    log = open(tmp_path / f'{module}.log', 'w')
    proc = subprocess.Popen([sys.executable, '-m', module, '--ros-args', '-r', '__ns:=/ship',
                             '--params-file', str(pfile)],
                            env=dict(os.environ, ROS_DOMAIN_ID=str(domain)), stdout=log,
                            stderr=subprocess.STDOUT)
    return proc, tmp_path / f'{module}.log'


def _probe(domain):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = Node('probe', namespace='/ship', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    return ctx, node, ex


def _spin_until(ex, cond, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not cond() and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.02)
    return cond()


def test_controller_refuses_garbage_and_never_publishes_it(tmp_path):
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from ship_interfaces.msg import ReferenceState
    from ship_planner.planner import Planner
    from ship_ros_common.reference_messages import reference_msg
    from ship_ros_common.conversions import odometry
    from ship_ros_common.topics import QOS_DATA
    from ship_sil.run.isolation import claim_domain, release_domain
    from ship_sil.run.launch import node_parameters
    from ship_sil.scenario import BUILTIN
    sc = BUILTIN['paper']
    params = node_parameters(sc, False, 'lockstep')['controller']
    params.update(duration=0.0, command_subscribers=1)
    domain = claim_domain()
    proc, log = _node('ship_controller.controller_node', params, domain, tmp_path)
    ctx, node, ex = _probe(domain)
    try:
        cmds = {}
        node.create_subscription(WrenchStamped, 'cmd_wrench', lambda m: cmds.__setitem__(
            m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
            (m.wrench.force.x, m.wrench.torque.z)), QOS_DATA)
        pub_o = node.create_publisher(Odometry, 'odom', QOS_DATA)
        pub_r = node.create_publisher(ReferenceState, 'reference', QOS_DATA)
        assert _spin_until(ex, lambda: pub_o.get_subscription_count() and
                           pub_r.get_subscription_count() and
                           node.count_publishers('/ship/cmd_wrench'))
        planner = Planner(sc.model, sc.path, sc.period, init=sc.reference_initial)
        nan = float('nan')
        states = [(0.12, 2.5, 0.0, 0.0, 0.0, 0.0), (nan, 2.5, 0.0, 0.0, 0.0, 0.0),
                  (1e12, 2.5, 0.0, 0.0, 0.0, 0.0), (0.1, 2.5, 0.0, 0.3, 0.0, 0.0),
                  (0.1, 2.5, 0.0, float('inf'), 0.0, 0.0), (0.1, 2.4, 0.1, 0.2, 0.0, 0.1)]
        for k, state in enumerate(states):
            ns = k * 20_000_000
            ref = planner.reference()
            if k == 3:
                ref = ref._replace(tau_u=nan)  # a reference with garbage in it
            pub_r.publish(reference_msg(ref, k, ns))
            pub_o.publish(odometry(ns, *state))
            planner.advance()
        assert _spin_until(ex, lambda: 5 * 20_000_000 in cmds)
        for _ in range(20):
            ex.spin_once(timeout_sec=0.02)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)
        rclpy.shutdown(context=ctx)
        release_domain(domain)
    # Steps 1, 2, 4: impossible odometry, answered at once with zero thrust (the lockstep
    # rule: one command per sample); step 3: an impossible reference, so its odometry waits
    # and gets no command.
    assert sorted(cmds) == [k * 20_000_000 for k in (0, 1, 2, 4, 5)]
    assert all(cmds[k * 20_000_000] == (0.0, 0.0) for k in (1, 2, 4))
    assert all(math.isfinite(v) for c in cmds.values() for v in c)
    text = log.read_text()
    assert 'rejected odometry' in text and 'rejected a reference' in text


def test_plant_never_integrates_garbage_and_enforces_limits(tmp_path):
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from ship_core.limits import ActuatorLimits
    from ship_plant.plant import Plant
    from rclpy.serialization import serialize_message
    from ship_ros_common.conversions import state_of, wrench
    from ship_ros_common.topics import QOS_DATA, QOS_READY
    from ship_sil.run.isolation import claim_domain, release_domain
    from ship_sil.run.launch import node_parameters
    from ship_sil.scenario import BUILTIN
    from std_msgs.msg import String
    sc = BUILTIN['paper'].with_(limits=ActuatorLimits(tau_u_max=50.0, tau_r_max=5.0),
                                duration=1.0)
    params = node_parameters(sc, False, 'lockstep')['plant']
    params.update(odom_subscribers=1, clock_subscribers=0, ready_nodes='probe')
    domain = claim_domain()
    proc, log = _node('ship_plant.plant_node', params, domain, tmp_path)
    ctx, node, ex = _probe(domain)
    odom = {}
    try:
        sub = node.create_subscription(Odometry, 'odom', lambda m: odom.__setitem__(
            m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, state_of(m)), QOS_DATA)
        pub = node.create_publisher(WrenchStamped, 'cmd_wrench', QOS_DATA)
        ready = node.create_publisher(String, 'sil/ready', QOS_READY)

        def started():  # the probe's half of the start-up handshake, as a reader node's
            if sub.get_publisher_count() and not odom:
                ready.publish(String(data='probe'))
            return 0 in odom and pub.get_subscription_count()

        assert _spin_until(ex, started)
        # A truncated payload (a raw writer can send one): refused, the plant stays at step 0.
        pub.publish(serialize_message(wrench(0, 5.0, 5.0))[:30])
        commands = [(float('nan'), 1.0), (1e12, 0.0), (1000.0, -1000.0), (20.0, 1.0)]
        for k, (tau_u, tau_r) in enumerate(commands):
            pub.publish(wrench(k * 20_000_000, tau_u, tau_r))
            assert _spin_until(ex, lambda: (k + 1) * 20_000_000 in odom)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)
        node.destroy_node()
        rclpy.shutdown(context=ctx)
        release_domain(domain)
    # What the plant must have applied: zero for the garbage, clipped to the limits.
    expected = Plant(sc.model, sc.initial_state, sc.period, sc.plant_substeps, sc.disturbance,
                     sc.limits)
    for tau in ((0.0, 0.0), (0.0, 0.0), (1000.0, -1000.0), (20.0, 1.0)):
        expected.step(*tau)
    got = odom[4 * 20_000_000]
    assert all(math.isfinite(v) for v in got)
    assert got[:2] == pytest.approx(expected.state[:2], abs=1e-12)
    assert log.read_text().count('rejected command') >= 1
    assert 'rejected a command: truncated WrenchStamped' in log.read_text()


def test_limits_are_reported_by_the_controller(tmp_path):
    f = tmp_path / 'limited.yaml'
    f.write_text('base: paper\nlimits: {tau_u_max: 50.0, tau_r_max: 20.0}\n')
    run_sil('--scenario', f, '--duration', 10, '--out', tmp_path / 'bag')
    msgs = read_mcap(tmp_path / 'bag')
    assert max(abs(m.wrench.force.x) for _, m, _ in msgs['/ship/cmd_wrench']) <= 50.0
    assert max(abs(m.wrench.torque.z) for _, m, _ in msgs['/ship/cmd_wrench']) <= 20.0
    sat = [m.saturated for _, m, _ in msgs['/ship/controller/diagnostics']]
    assert any(sat) and not all(sat)


def test_bad_scenarios_and_outputs(tmp_path):
    unknown = tmp_path / 'unknown.yaml'
    unknown.write_text('base: paper\ngains: {kk: 1}\n')
    ranged = tmp_path / 'ranged.yaml'
    ranged.write_text('base: paper\nmodel: {m33: -80}\n')
    typed = tmp_path / 'typed.yaml'
    typed.write_text('base: paper\nduration: long\n')
    cases = [
        (['--scenario', unknown], 'unknown.yaml: gains.kk: unknown key; allowed keys here: c,'),
        (['--scenario', ranged], 'ranged.yaml: model.m33: must be > 0 kg m^2, got -80.0'),
        (['--scenario', typed], 'typed.yaml: duration: expected a number in s (> 0 and '
                                "<= 1e+06), got 'long'"),
        (['--scenario', tmp_path / 'missing.yaml'], 'cannot read the scenario file'),
        (['--out', '/proc/ship-sil-test/bag'], '--out: cannot create /proc/ship-sil-test/bag'),
        (['--out', '/dev/null/bag'], '--out: cannot create /dev/null/bag'),
    ]
    for args, message in cases:
        proc = run_sil(*args, check=False, timeout=60)
        assert proc.returncode == 2, (args, proc.stderr)
        assert proc.stderr.count('\n') == 1 and message in proc.stderr, (args, proc.stderr)
        assert 'Traceback' not in proc.stderr
    assert not list(tmp_path.glob('*/metadata.yaml'))


@pytest.fixture(scope='module')
def alone(tmp_path_factory):
    bag = tmp_path_factory.mktemp('alone') / 'bag'
    run_sil('--scenario', 'paper_drag', '--duration', 20, '--out', bag)
    return _payloads(bag)


def _payloads(bag):
    return {t: sorted((ts, raw) for ts, _, raw in m) for t, m in read_mcap(bag).items()}


def test_two_simultaneous_runs_do_not_hear_each_other(alone, tmp_path):
    runs = [SilProcess('--scenario', 'paper_drag', '--duration', 20, '--out', tmp_path / str(i))
            for i in range(2)]
    assert [r.wait() for r in runs] == [0, 0], [r.stderr() for r in runs]
    for i in range(2):
        assert _payloads(tmp_path / str(i)) == alone


@pytest.mark.parametrize('order', ['plant,controller,planner,recorder',
                                   'controller,recorder,plant,planner'])
def test_start_order_and_late_nodes_cost_nothing(alone, tmp_path, order):
    run_sil('--scenario', 'paper_drag', '--duration', 20, '--start-order', order,
            '--start-delay', 0.7, '--out', tmp_path / 'bag')
    assert _payloads(tmp_path / 'bag') == alone


def test_plant_waits_for_every_reader_node_before_sample_zero(tmp_path):
    """Sample 0 goes out only after every named reader node has said it is ready."""
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from ship_ros_common.topics import QOS_DATA, QOS_READY
    from ship_sil.run.isolation import claim_domain, release_domain
    from ship_sil.run.launch import node_parameters
    from ship_sil.scenario import BUILTIN
    from std_msgs.msg import String
    params = node_parameters(BUILTIN['paper'].with_(duration=10.0), False, 'lockstep')['plant']
    assert params['ready_nodes'] == 'planner'
    params.update(clock_subscribers=1)
    domain = claim_domain()
    ctx, node, ex = _probe(domain)
    clock, odom = [], []
    node.create_subscription(Clock, '/clock', clock.append, QOS_DATA)
    node.create_subscription(Odometry, 'odom', odom.append, QOS_DATA)
    cmd = node.create_publisher(WrenchStamped, 'cmd_wrench', QOS_DATA)
    ready = node.create_publisher(String, 'sil/ready', QOS_READY)
    proc, log = _node('ship_plant.plant_node', params, domain, tmp_path)
    try:
        # Every other gate of the plant is met (its writers and its command reader have
        # matched this node, which answers the plant's probe); only the planner's word is
        # missing.
        assert _spin_until(ex, lambda: cmd.get_subscription_count() == 1)
        assert not _spin_until(ex, lambda: clock or odom, timeout=3.0)
        ready.publish(String(data='planner'))
        assert _spin_until(ex, lambda: clock and odom, timeout=20.0)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)
        node.destroy_node()  # its ready words are kept for late readers: take them away
        rclpy.shutdown(context=ctx)
        release_domain(domain)
    assert (clock[0].clock.sec, clock[0].clock.nanosec) == (0, 0)
    assert 'start-up: every reader matched' in log.read_text()
    assert 'for the answers of /ship/probe' in log.read_text()


def test_plant_waits_for_the_controllers_answer_before_sample_zero(tmp_path):
    """A controller that says nothing: sample 0 waits until it answers get_parameters.

    The controller is a plain rclpy node (odometry in, commands out, no word on sil/ready);
    while it is not spun it cannot answer the plant's probe, so the plant sends nothing.
    """
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock
    from ship_ros_common.topics import QOS_DATA
    from ship_sil.run.isolation import claim_domain, release_domain
    from ship_sil.run.launch import node_parameters
    from ship_sil.scenario import BUILTIN
    params = node_parameters(BUILTIN['paper'].with_(duration=10.0), False, 'lockstep')['plant']
    params.update(clock_subscribers=1, ready_nodes='')
    domain = claim_domain()
    ctx, watcher, ex = _probe(domain)
    clock = []
    watcher.create_subscription(Clock, '/clock', clock.append, QOS_DATA)
    cctx = rclpy.Context()
    rclpy.init(context=cctx, domain_id=domain)
    controller = rclpy.create_node('autopilot', namespace='/ship', context=cctx)
    odom = []
    controller.create_subscription(Odometry, 'odom', odom.append, QOS_DATA)
    cmd = controller.create_publisher(WrenchStamped, 'cmd_wrench', QOS_DATA)
    cex = SingleThreadedExecutor(context=cctx)
    cex.add_node(controller)
    proc, log = _node('ship_plant.plant_node', params, domain, tmp_path)
    try:
        assert _spin_until(ex, lambda: cmd.get_subscription_count() == 1)
        assert not _spin_until(ex, lambda: clock, timeout=3.0)  # the controller is silent
        deadline = time.monotonic() + 20.0
        while not (odom and clock) and time.monotonic() < deadline:
            cex.spin_once(timeout_sec=0.01)
            ex.spin_once(timeout_sec=0.01)
        assert odom and clock
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)
        controller.destroy_node()
        watcher.destroy_node()
        rclpy.shutdown(context=cctx)
        rclpy.shutdown(context=ctx)
        release_domain(domain)
    assert (odom[0].header.stamp.sec, odom[0].header.stamp.nanosec) == (0, 0)
    assert 'for the answers of /ship/autopilot, /ship/probe' in log.read_text()


def test_every_reader_of_odometry_gets_sample_zero_however_many_there_are(tmp_path):
    """A controller of two nodes in two processes' contexts, both reading odom.

    The plant is told of one subscriber of odom; it finds the second in the ROS graph,
    probes both and waits until its writer has matched both: each gets sample 0. The pilot
    (the subscriber the plant was told of) answers the plant's probe only once the logger's
    reader has matched the plant's writer and a second more has passed: the plant can only
    wait for a reader that discovery has shown it, and this test is of the waiting, not of
    how fast discovery is.
    """
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from ship_ros_common.topics import QOS_DATA
    from ship_sil.run.isolation import claim_domain, release_domain
    from ship_sil.run.launch import node_parameters
    from ship_sil.scenario import BUILTIN
    params = node_parameters(BUILTIN['paper'].with_(duration=10.0), False, 'lockstep')['plant']
    params.update(odom_subscribers=1, clock_subscribers=0, ready_nodes='')
    domain = claim_domain()
    nodes, execs, ctxs, got, subs = [], [], [], {}, {}
    for name in ('pilot', 'logger'):
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain)
        node = rclpy.create_node(name, namespace='/ship', context=ctx)
        got[name] = []
        subs[name] = node.create_subscription(Odometry, 'odom', got[name].append, QOS_DATA)
        if name == 'pilot':
            node.create_publisher(WrenchStamped, 'cmd_wrench', QOS_DATA)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        nodes.append(node), execs.append(ex), ctxs.append(ctx)
    proc, log = _node('ship_plant.plant_node', params, domain, tmp_path)
    try:
        deadline = time.monotonic() + 30.0
        seen = None  # when the logger's reader matched the plant's writer
        while not all(got.values()) and time.monotonic() < deadline:
            if seen is None and subs['logger'].get_publisher_count() > 0:
                seen = time.monotonic()
            execs[1].spin_once(timeout_sec=0.01)
            if seen is not None and time.monotonic() > seen + 1.0:
                execs[0].spin_once(timeout_sec=0.01)
        assert all(got.values()), {k: len(v) for k, v in got.items()}
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)
        for node, ctx in zip(nodes, ctxs):
            node.destroy_node()
            rclpy.shutdown(context=ctx)
        release_domain(domain)
    for name, msgs in got.items():
        assert (msgs[0].header.stamp.sec, msgs[0].header.stamp.nanosec) == (0, 0), name
    assert 'for the answers of /ship/logger, /ship/pilot' in log.read_text()


def test_plant_names_a_controller_without_parameter_services(tmp_path):
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from ship_ros_common.topics import QOS_DATA
    from ship_sil.run.isolation import claim_domain, release_domain
    from ship_sil.run.launch import node_parameters
    from ship_sil.scenario import BUILTIN
    params = node_parameters(BUILTIN['paper'].with_(duration=10.0), False, 'lockstep')['plant']
    params.update(odom_subscribers=0, clock_subscribers=0, ready_nodes='', startup_timeout=2.0)
    domain = claim_domain()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    mute = rclpy.create_node('mute', namespace='/ship', context=ctx,
                             start_parameter_services=False)
    mute.create_publisher(WrenchStamped, 'cmd_wrench', QOS_DATA)
    try:
        proc, log = _node('ship_plant.plant_node', params, domain, tmp_path)
        assert proc.wait(60) == 1
    finally:
        mute.destroy_node()
        rclpy.shutdown(context=ctx)
        release_domain(domain)
    text = log.read_text()
    assert 'start-up failed: plant: start-up: no answer from /ship/mute (its service not ' \
        'found) to get_parameters (a node of the loop must keep the standard parameter ' \
        'services of ROS 2; or it is itself still waiting at its start-up: see its log) ' \
        'within 2 s' in text, text
    assert 'Traceback' not in text


def test_plant_names_the_reader_that_never_became_ready(tmp_path):
    from ship_sil.run.isolation import claim_domain, release_domain
    from ship_sil.run.launch import node_parameters
    from ship_sil.scenario import BUILTIN
    params = node_parameters(BUILTIN['paper'].with_(duration=10.0), False, 'lockstep')['plant']
    params.update(odom_subscribers=0, clock_subscribers=0, command_publishers=0,
                  startup_timeout=2.0)
    domain = claim_domain()
    try:
        proc, log = _node('ship_plant.plant_node', params, domain, tmp_path)
        assert proc.wait(30) == 1
    finally:
        release_domain(domain)
    text = log.read_text()
    assert 'start-up failed: /ship/sil/ready: no word from planner within 2 s' in text
    assert 'Traceback' not in text


@pytest.mark.parametrize('sig, code', [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_before_the_nodes_start_exits_cleanly(tmp_path, sig, code):
    # run_sil waiting for an external vessel has started no node yet; a campaign's interrupt
    # (SIGTERM) that lands there must still end it as interrupted, not as a failed run.
    from ship_sil.run.isolation import claim_domain, release_domain
    domain = claim_domain()
    try:
        run = SilProcess('--plant', 'external', '--vessel-timeout', '60', '--out',
                         tmp_path / 'bag', env=dict(os.environ, ROS_DOMAIN_ID=str(domain)))
        deadline = time.monotonic() + 60
        while not any('waiting up to' in line for _, line in run.out):
            assert run.proc.poll() is None and time.monotonic() < deadline, run.stderr()
            time.sleep(0.05)
        time.sleep(0.5)
        run.proc.send_signal(sig)
        assert run.wait() == code, run.stderr()
    finally:
        release_domain(domain)
    assert 'Traceback' not in run.stderr(), run.stderr()
    assert not (tmp_path / 'bag').exists()


def test_an_unreadable_odometry_is_recorded_and_left_out_of_the_visual_topics(tmp_path):
    import rclpy
    from nav_msgs.msg import Odometry
    from ship_ros_common.conversions import OdometryCdr
    from ship_ros_common.topics import QOS_DATA
    from ship_sil.run.isolation import claim_domain, release_domain
    domain = claim_domain()
    bag = tmp_path / 'bag'
    params = {'topics': ['odom|nav_msgs/msg/Odometry'], 'output': str(bag)}
    proc, log = _node('ship_sil.bags.recorder', params, domain, tmp_path)
    ctx, node, ex = _probe(domain)
    try:
        pub = node.create_publisher(Odometry, 'odom', QOS_DATA)
        assert _spin_until(ex, lambda: pub.get_subscription_count())
        good = OdometryCdr().encode(0, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0)
        truncated = OdometryCdr().encode(10**9, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0)[:100]
        for raw in (good, truncated, OdometryCdr().encode(2 * 10**9, 3.0, 2.0, 0.0, 0.0, 0.0,
                                                          0.0)):
            pub.publish(raw)
        assert pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10))
        for _ in range(20):
            ex.spin_once(timeout_sec=0.02)
    finally:
        proc.send_signal(signal.SIGINT)
        code = proc.wait(30)
        rclpy.shutdown(context=ctx)
        release_domain(domain)
    text = log.read_text()
    assert code == 0, text
    assert 'left out of the visual topics: truncated Odometry: 100 bytes' in text, text
    from mcap.reader import make_reader
    stamps = {}
    with open(next(bag.glob('*.mcap')), 'rb') as f:  # (undecoded: one of them is broken)
        for _, channel, message in make_reader(f).iter_messages():
            stamps.setdefault(channel.topic, []).append(message.log_time)
    assert stamps['/ship/odom'] == [0, 10**9, 2 * 10**9]  # all three kept as they came
    # The markers of the two readable samples (no reference is recorded: no ghost).
    assert stamps['/ship/markers'] == [0, 2 * 10**9]
