"""ROS 2 node of the twin hull: a lockstep plant for the ship SIL (docs/plant_interface.md).

Written against the plant contract alone: it imports rclpy, message packages, PyYAML and its
own hull model, nothing of the SIL. It reads ``control_rate``, ``duration`` and
``initial_state`` from the scenario file given as ``scenario`` and then, in ``lockstep``:

1. waits until ``odom`` and ``/clock`` count the subscribers it is told to expect and
   ``cmd_wrench`` a publisher, then asks every node at the other end of its topics for its
   ``use_sim_time`` parameter (the standard ``get_parameters`` service) until each has
   answered and every one of its endpoints has matched as many as the ROS graph lists;
2. publishes sample k: ``odom`` (nav_msgs/Odometry) then ``/clock``, stamped t_k = k * period;
3. waits for the ``cmd_wrench`` stamped t_k (any other is counted and ignored), turns it into
   two propeller thrusts, integrates one period, publishes ``thrusters/state`` stamped t_k and
   goes on with sample k + 1;
4. after the command of the last sample, waits until every sample is acknowledged and exits 0.

In ``realtime`` a wall-clock timer paces the same steps and each applies the newest command
(zero thrust once it is older than ``command_timeout``). SIGINT ends it cleanly at any time.

``fault`` breaks the contract on purpose at sample ``fault_at`` (for tests of the SIL):
``double`` publishes it twice, ``skip`` leaves it out, ``stop`` stops publishing (the process
stays), ``off_grid`` stamps it half a period late, ``no_clock`` never publishes /clock,
``exit`` exits with code 0 instead of publishing it; ``no_clock_publisher`` makes no /clock
publisher at all (from the start).
"""

from dataclasses import fields
import math
import sys
import time

from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.clock import Clock as RosClock, ClockType
import rclpy.duration
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from twin_hull_plant.hull import HullParams, quaternion_z, step, thrusts
import yaml

QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.VOLATILE)
FAULTS = ('none', 'double', 'skip', 'stop', 'off_grid', 'no_clock', 'exit',
          'no_clock_publisher')
STATE_KEYS = ('x', 'y', 'psi', 'u', 'v', 'r')
UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'  # what the graph names a node it has not learnt yet


class StartupError(Exception):
    """A bad parameter or scenario, or a start-up that timed out; the message says which."""


def to_time(ns: int) -> Time:
    sec, nanosec = divmod(ns, 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def read_scenario(path: str) -> tuple:
    """Return (control_rate, duration, initial state) of the scenario file at path."""
    if not path:
        raise StartupError('scenario: no scenario file given; add -p scenario:={scenario}')
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
        rate, duration = float(data['control_rate']), float(data['duration'])
        init = data.get('initial_state') or {}
        state = tuple(float(init.get(k, 0.0)) for k in STATE_KEYS)
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
        raise StartupError(f'scenario: cannot read {path}: {exc}') from None
    if not (math.isfinite(rate) and rate > 0 and math.isfinite(duration) and duration > 0):
        raise StartupError(f'scenario: {path}: control_rate and duration must be positive')
    period = 1e9 / rate
    if abs(period - round(period)) > 1e-6:
        raise StartupError(f'scenario: control_rate {rate:g} Hz has no whole-nanosecond period')
    return rate, duration, state


class TwinHullPlant(Node):
    """The hull behind odom, /clock and cmd_wrench, one period per command."""

    def __init__(self):
        super().__init__('twin_hull_plant')

        def param(name, default, text):
            return self.declare_parameter(name, default,
                                          ParameterDescriptor(description=text)).value

        self.hull = HullParams(**{f.name: float(param(f.name, f.default, f.metadata['doc']))
                                  for f in fields(HullParams)})
        problems = self.hull.problems()
        if problems:
            raise StartupError('; '.join(problems))
        rate, duration, self.state = read_scenario(param(
            'scenario', '', 'path of the YAML file of the resolved scenario (run_sil.py: '
            '{scenario}); control_rate, duration and initial_state are read from it'))
        self.mode = param('mode', 'lockstep', 'lockstep (wait for each command) or realtime '
                          '(a wall-clock timer paces the steps)')
        self.substeps = param('substeps', 4, 'RK4 steps per control period')
        self.expected = {'odom': param('odom_subscribers', 1, 'subscribers of odom to wait '
                                       'for before sample 0'),
                         'clock': param('clock_subscribers', 1, 'subscribers of /clock to '
                                        'wait for before sample 0'),
                         'cmd': param('command_publishers', 1, 'publishers of cmd_wrench to '
                                      'wait for before sample 0')}
        self.startup_timeout = param('startup_timeout', 30.0, 'how long the start-up may take '
                                     '[s]')
        self.command_timeout = param('command_timeout', 0.5, 'realtime: zero thrust when the '
                                     'newest command is older than this [s]')
        self.fault = param('fault', 'none', 'break the contract on purpose: ' + ', '.join(FAULTS))
        self.fault_at = param('fault_at', 100, 'the sample at which fault happens')
        if self.mode not in ('lockstep', 'realtime'):
            raise StartupError(f'mode: expected lockstep or realtime, got {self.mode!r}')
        if self.fault not in FAULTS:
            raise StartupError(f'fault: expected one of {", ".join(FAULTS)}, got {self.fault!r}')
        if self.substeps < 1:
            raise StartupError(f'substeps: must be at least 1, got {self.substeps}')
        self.period_ns = int(round(1e9 / rate))
        self.dt = self.period_ns * 1e-9
        self.steps = int(round(duration * rate))
        self.pub_odom = self.create_publisher(Odometry, 'odom', QOS)
        self.pub_clock = None if self.fault == 'no_clock_publisher' else \
            self.create_publisher(Clock, '/clock', QOS)
        self.pub_thrust = self.create_publisher(JointState, 'thrusters/state', QOS)
        self.sub_cmd = self.create_subscription(WrenchStamped, 'cmd_wrench', self.on_command,
                                                QOS)
        self.k = 0
        self.started = self.done = False
        self.exit_early = False
        self.latest = None  # realtime: (stamp ns, force x, torque z) of the newest command
        self.ignored = 0  # commands for another sample, or before sample 0
        self.sent = 0

    # --- start-up -------------------------------------------------------------------------

    def _others(self, ep) -> list:
        if ep is self.sub_cmd:
            return self.get_publishers_info_by_topic(ep.topic_name)
        return self.get_subscriptions_info_by_topic(ep.topic_name)

    def _matched(self, ep) -> int:
        return ep.get_publisher_count() if ep is self.sub_cmd else ep.get_subscription_count()

    def start(self, executor) -> None:
        """Wait until every reader and writer at the other end has matched, as said above."""
        deadline = time.monotonic() + self.startup_timeout
        gates = tuple((ep, n) for ep, n in ((self.pub_odom, self.expected['odom']),
                                            (self.pub_clock, self.expected['clock']),
                                            (self.sub_cmd, self.expected['cmd']))
                      if ep is not None)
        while any(self._matched(ep) < n for ep, n in gates):
            if time.monotonic() > deadline:
                said = ', '.join(f'{ep.topic_name} {self._matched(ep)} of {n}' for ep, n in gates)
                raise StartupError(f"start-up: the run's nodes did not match within "
                                   f'{self.startup_timeout:g} s ({said})')
            executor.spin_once(timeout_sec=0.005)
        endpoints = tuple(ep for ep in (self.pub_odom, self.pub_clock, self.pub_thrust,
                                        self.sub_cmd) if ep is not None)
        me = self.get_fully_qualified_name()
        clients, futures, answered, last = {}, {}, set(), {}
        while True:
            graph = {ep: self._others(ep) for ep in endpoints}
            names = {f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                     for infos in graph.values() for i in infos} - {me}
            known = not any(i.node_name == UNKNOWN_NODE for infos in graph.values()
                            for i in infos)
            for peer in sorted(names - answered):
                if any(f.done() and f.result() is not None for f in futures.get(peer, ())):
                    answered.add(peer)
                    self.destroy_client(clients.pop(peer))
                    continue
                client = clients.get(peer)
                if client is None:
                    client = clients[peer] = self.create_client(GetParameters,
                                                                f'{peer}/get_parameters')
                if client.service_is_ready() and time.monotonic() - last.get(peer, 0.0) > 0.2:
                    futures.setdefault(peer, []).append(client.call_async(
                        GetParameters.Request(names=['use_sim_time'])))
                    last[peer] = time.monotonic()
            if known and names <= answered and all(self._matched(ep) >= len(infos)
                                                   for ep, infos in graph.items()):
                break
            if time.monotonic() > deadline:
                raise StartupError(f'start-up: no answer to get_parameters from '
                                   f'{", ".join(sorted(names - answered)) or "(none)"} within '
                                   f'{self.startup_timeout:g} s')
            executor.spin_once(timeout_sec=0.01)
        self.get_logger().info(f'start-up: {len(answered)} nodes matched '
                               f'({", ".join(sorted(answered))}); sample 0 goes out')
        self.started = True
        self.publish_sample()
        if self.mode == 'realtime':
            self.create_timer(self.dt, self.on_tick,
                              clock=RosClock(clock_type=ClockType.STEADY_TIME))

    # --- the loop -------------------------------------------------------------------------

    def publish_sample(self) -> None:
        """Publish odom and /clock of sample k (or break the rule as fault asks)."""
        k, ns = self.k, self.k * self.period_ns
        at = self.fault_at == k
        if (self.fault == 'stop' and k >= self.fault_at) or (self.fault == 'exit' and at):
            self.exit_early = self.fault == 'exit'
            return
        if self.fault == 'skip' and at:  # on to the next sample, the command held
            self.integrate(*self.held)
            k, ns = self.k, self.k * self.period_ns
        if self.fault == 'off_grid' and at:
            ns += self.period_ns // 2
        x, y, psi, u, v, r = self.state
        odom = Odometry()
        odom.header.stamp = to_time(ns)
        odom.header.frame_id = 'odom'
        odom.child_frame_id = 'base_link'
        odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
        q = odom.pose.pose.orientation
        q.x, q.y, q.z, q.w = quaternion_z(psi)
        odom.twist.twist.linear.x, odom.twist.twist.linear.y = u, v
        odom.twist.twist.angular.z = r
        clock = Clock(clock=to_time(ns))
        for _ in range(2 if self.fault == 'double' and at else 1):
            self.pub_odom.publish(odom)
            if self.pub_clock is not None and self.fault != 'no_clock':
                self.pub_clock.publish(clock)
            self.sent += 1

    held = (0.0, 0.0)

    def integrate(self, force_x: float, torque_z: float) -> None:
        """Integrate one period from sample k with the command; publish the thrusts, k += 1."""
        port, starboard = thrusts(self.hull, force_x, torque_z)
        self.state = step(self.hull, self.state, port, starboard, self.dt, self.substeps)
        msg = JointState(name=['port', 'starboard'], effort=[port, starboard])
        msg.header.stamp = to_time(self.k * self.period_ns)
        msg.header.frame_id = 'base_link'
        self.pub_thrust.publish(msg)
        self.held = (force_x, torque_z)
        self.k += 1

    def advance(self, force_x: float, torque_z: float) -> None:
        if not (math.isfinite(force_x) and math.isfinite(torque_z)):
            force_x = torque_z = 0.0  # the propellers stop for a command they cannot make
        self.integrate(force_x, torque_z)
        if self.k >= self.steps:
            self.done = True
        else:
            self.publish_sample()

    def on_command(self, msg: WrenchStamped) -> None:
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        tau = (msg.wrench.force.x, msg.wrench.torque.z)
        if not self.started or self.done:
            self.ignored += 1
        elif self.mode == 'realtime':
            if self.latest is None or ns > self.latest[0]:
                self.latest = (ns, *tau)
            else:
                self.ignored += 1
        elif ns == self.k * self.period_ns:
            self.advance(*tau)
        else:
            self.ignored += 1

    def on_tick(self) -> None:
        if self.done or self.exit_early:
            return
        now = self.k * self.period_ns
        tau = (0.0, 0.0)
        if self.latest is not None and 0 <= now - self.latest[0] <= self.command_timeout * 1e9:
            tau = self.latest[1:]
        self.advance(*tau)

    def finish(self) -> None:
        """Wait until every subscriber has every sample; log the counts."""
        for pub in (p for p in (self.pub_odom, self.pub_clock, self.pub_thrust) if p is not None):
            pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10.0))
        self.get_logger().info(f'done: {self.sent} samples sent, {self.k} periods integrated, '
                               f'{self.ignored} commands ignored')


def main(args=None) -> int:
    rclpy.init(args=args)
    node = None
    try:
        node = TwinHullPlant()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        node.start(executor)
        while not (node.done or node.exit_early):
            executor.spin_once(timeout_sec=0.1)
        if node.done:
            node.finish()
        return 0
    except StartupError as exc:
        print(f'twin_hull_plant: {exc}', file=sys.stderr)
        return 1 if 'start-up' in str(exc) else 2
    except InvalidParameterTypeException as exc:
        print(f'twin_hull_plant: bad parameter: {exc} (give floats with a decimal point)',
              file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main(sys.argv))
