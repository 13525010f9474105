"""The boat-side allocator node over real DDS: cmd_wrench in, per-thruster setpoints out."""

import math
import os
import signal
import subprocess
import sys
import time

from conftest import ROOT
import pytest

pytestmark = pytest.mark.ros

CONFIG = ROOT / 'ship_allocator' / 'config' / 'allocator.yaml'


def _start(domain, tmp_path, *extra):
    log = open(tmp_path / 'allocator.log', 'w')
    return subprocess.Popen([sys.executable, '-m', 'ship_allocator.allocator_node',
                             '--ros-args', '-r', '__ns:=/ship', '--params-file', str(CONFIG),
                             *extra], env=dict(os.environ, ROS_DOMAIN_ID=str(domain)),
                            stdout=log, stderr=subprocess.STDOUT), tmp_path / 'allocator.log'


def _exchange(output, commands, tmp_path):
    """Start the node, send commands, return (setpoints per thruster, achieved, exit, log)."""
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from rclpy.executors import SingleThreadedExecutor
    from ship_ros_common.topics import QOS_DATA
    from ship_sil.run.isolation import claim_domain, release_domain
    from std_msgs.msg import Float64
    domain = claim_domain()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('probe', namespace='/ship', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    suffix = 'thrust' if output == 'thrust' else 'command'
    got = {'port': [], 'starboard': [], 'achieved': []}
    for name in ('port', 'starboard'):
        node.create_subscription(Float64, f'thrusters/{name}/{suffix}',
                                 lambda m, n=name: got[n].append(m.data), QOS_DATA)
    node.create_subscription(WrenchStamped, 'thrusters/achieved_wrench',
                             got['achieved'].append, QOS_DATA)
    pub = node.create_publisher(WrenchStamped, 'cmd_wrench', QOS_DATA)
    proc, log = _start(domain, tmp_path, '-p', f'output:={output}')
    try:
        deadline = time.monotonic() + 60.0
        while (pub.get_subscription_count() < 1 or node.count_publishers(
                f'/ship/thrusters/port/{suffix}') < 1) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        time.sleep(0.5)  # let the subscriptions match the node's writers too
        for k, (tau_u, tau_r) in enumerate(commands):
            msg = WrenchStamped()
            msg.header.stamp.sec = k
            msg.header.frame_id = 'base_link'
            msg.wrench.force.x, msg.wrench.torque.z = tau_u, tau_r
            pub.publish(msg)
        deadline = time.monotonic() + 30.0
        while len(got['achieved']) < len(commands) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        proc.send_signal(signal.SIGINT)
        code = proc.wait(30)
        deadline = time.monotonic() + 5.0  # the zero thrust sent on the way out
        while len(got['port']) <= len(commands) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
        release_domain(domain)
    return got, code, log.read_text()


def test_the_allocator_node_sends_what_the_core_allocates_and_zero_on_the_way_out(tmp_path):
    from ship_core.allocation import AllocationConfig, Allocator
    from ship_sil.vessels import load_vessel
    otter = load_vessel('otter')
    core = Allocator(otter.thrusters, AllocationConfig())
    commands = [(100.0, 10.0), (300.0, 50.0), (-50.0, -20.0), (math.nan, 1.0)]
    got, code, log = _exchange('thrust', commands, tmp_path)
    assert len(got['achieved']) == 4, log
    for k, (tau_u, tau_r) in enumerate(commands):
        expected = core.allocate(*((tau_u, tau_r) if math.isfinite(tau_u) else (0.0, 0.0)))
        assert (got['port'][k], got['starboard'][k]) == pytest.approx(expected.thrusts)
        a = got['achieved'][k]
        assert a.header.stamp.sec == k and a.header.frame_id == 'base_link'
        assert (a.wrench.force.x, a.wrench.torque.z) == pytest.approx(
            (expected.surge, expected.yaw))
    # The SIL's plant allocates inside itself: the same setpoints as the node on the boat.
    from ship_plant.thruster_dynamics import SimulatedThrusters
    plant = SimulatedThrusters(otter.thrusters, otter.allocation, 0.02)
    for k, (tau_u, tau_r) in enumerate(commands[:3]):
        plant.step(tau_u, tau_r)
        assert (got['port'][k], got['starboard'][k]) == pytest.approx(plant.setpoints)
    assert got['achieved'][1].wrench.force.x < 300.0  # saturated: yaw first, surge cut
    assert got['achieved'][1].wrench.torque.z == pytest.approx(50.0)
    assert got['port'][-1] == 0.0 and got['starboard'][-1] == 0.0, log  # zero on the way out
    assert code == 130 and '1 refused' in log


def test_the_allocator_node_normalises_for_escs(tmp_path):
    from ship_core.allocation import AllocationConfig, Allocator
    from ship_sil.vessels import load_vessel
    t = load_vessel('otter').thrusters
    thrusts = Allocator(t, AllocationConfig()).allocate(100.0, 10.0).thrusts
    got, code, log = _exchange('normalised', [(100.0, 10.0), (1e4, 0.0)], tmp_path)
    assert len(got['achieved']) == 2, log
    for i, name in enumerate(('port', 'starboard')):
        assert got[name][0] == pytest.approx(math.sqrt(thrusts[i] / 0.01108) / 103.9)
        assert got[name][1] == pytest.approx(1.0)  # full ahead, saturated


def test_an_allocator_without_thrusters_is_refused_in_one_line(tmp_path):
    proc = subprocess.run([sys.executable, '-m', 'ship_allocator.allocator_node'],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2
    assert 'thrusters.names: no thrusters' in proc.stderr and 'Traceback' not in proc.stderr
