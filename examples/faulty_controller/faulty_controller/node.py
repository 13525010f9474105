"""A deliberately faulty controller: the reference's feedforward, with faults on request.

An example for docs/controller_interface.md: written against the contract alone (rclpy and
message packages only), it answers each odometry sample with the reference's feedforward
(tau_u, tau_r of the reference of the same stamp: open loop, no feedback) and breaks the
contract in the ways its parameters ask for, counting on the step index k = stamp / period:

* ``nan_every`` N: every N-th sample is answered with NaN thrust;
* ``twice_every`` N: every N-th sample is answered twice;
* ``late_every`` N and ``delay`` D: every N-th answer is sent D seconds of wall time late;
* ``skip_at`` K: sample K is never answered (in lockstep the run then stops there);
* ``exit_at`` K: the process exits with code 3 on sample K (a crash);
* ``early``: zero commands on a timer of its own until the first odometry (a "safe" default
  that the contract does not allow: the plant has not sent a sample yet);
* ``timer_rate`` R: also publish its newest command again on a timer of its own at R Hz,
  the whole run long and after its end;
* ``command_reliability`` best_effort: a BEST_EFFORT publisher of cmd_wrench;
* ``reference_depth`` N: subscribe reference with KEEP_LAST N instead of KEEP_ALL;
* ``start_delay`` S: wait S seconds of wall time before creating the node (a controller
  that loads a model first);
* ``parameter_services`` false: create the node without its standard parameter services.

The last two are read from the command line before the node exists (``-p name:=value``
after ``--ros-args``, as the others).

0 (or -1 for the two steps) turns a fault off. What the SIL reports of each is in
docs/controller_interface.md, section "What happens when a controller breaks the rule".
"""

import math
import sys
import time

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from ship_interfaces.msg import ReferenceState

#: The parameters: name -> (default, description); 0 or -1 turns a fault off.
PARAMETERS = {
    'control_rate': (50.0, 'control rate [Hz]: the step index of a sample is its stamp times '
                     'this'),
    'nan_every': (100, 'answer every N-th sample with NaN thrust'),
    'twice_every': (150, 'answer every N-th sample twice'),
    'late_every': (0, 'send every N-th answer late, by delay'),
    'delay': (0.2, 'how late a late answer is [s of wall time]'),
    'skip_at': (-1, 'never answer this sample'),
    'exit_at': (-1, 'exit with code 3 on this sample'),
    'early': (False, 'publish zero commands on a timer of its own (10 Hz, stamped with the '
              'node clock) until the first odometry'),
    'timer_rate': (0.0, 'also publish the newest command again at this rate [Hz], all run '
                   'long'),
    'command_reliability': ('reliable', 'reliability of the cmd_wrench publisher: reliable '
                            'or best_effort'),
    'reference_depth': (0, 'KEEP_LAST depth of the reference subscription (0: KEEP_ALL)'),
    'start_delay': (0.0, 'seconds of wall time to wait before creating the node'),
    'parameter_services': (True, 'create the node with its standard parameter services'),
}
QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.VOLATILE)


def stamp_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class FaultyController(Node):
    """Answers odometry with the feedforward, and the faults of its parameters."""

    def __init__(self, parameter_services: bool = True):
        super().__init__('faulty_controller', start_parameter_services=parameter_services)
        for name, (default, doc) in PARAMETERS.items():
            value = self.declare_parameter(name, default,
                                           ParameterDescriptor(description=doc)).value
            setattr(self, name, value)
        self.refs = {}  # stamp ns -> (tau_u, tau_r)
        self.waiting = {}  # stamp ns -> odometry waiting for its reference
        pub_qos = QOS if self.command_reliability != 'best_effort' else QoSProfile(
            history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.pub = self.create_publisher(WrenchStamped, 'cmd_wrench', pub_qos)
        ref_qos = QOS if self.reference_depth <= 0 else QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=self.reference_depth,
            reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(ReferenceState, 'reference', self.on_reference, ref_qos)
        self.last_cmd = None
        if self.timer_rate > 0.0:  # a steady-clock timer: it runs on after the last sample
            self.create_timer(1.0 / self.timer_rate, self.on_repeat,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_subscription(Odometry, 'odom', self.on_odom, QOS)
        # (a steady-clock timer: on sim time no clock runs before the plant's first sample)
        self.timer = self.create_timer(0.1, self.on_timer, clock=Clock(
            clock_type=ClockType.STEADY_TIME)) if self.early else None

    def on_repeat(self) -> None:
        if self.last_cmd is not None:
            self.pub.publish(self.last_cmd)

    def on_timer(self) -> None:
        cmd = WrenchStamped()
        cmd.header.stamp = self.get_clock().now().to_msg()
        self.pub.publish(cmd)

    def on_reference(self, m: ReferenceState) -> None:
        ns = stamp_ns(m.header.stamp)
        self.refs[ns] = (m.tau_u, m.tau_r)
        if self.waiting.pop(ns, None) is not None:
            self.answer(ns)

    def on_odom(self, m: Odometry) -> None:
        if self.timer is not None:
            self.timer.cancel()
            self.timer = None
        ns = stamp_ns(m.header.stamp)
        if ns in self.refs:
            self.answer(ns)
        else:
            self.waiting[ns] = m

    def every(self, n: int, k: int) -> bool:
        return n > 0 and k > 0 and k % n == 0

    def answer(self, ns: int) -> None:
        tau_u, tau_r = self.refs.pop(ns)
        k = int(round(ns * 1e-9 * self.control_rate))
        if k == self.exit_at:
            self.get_logger().error(f'exiting on sample {k}, as asked (exit_at)')
            raise SystemExit(3)
        if k == self.skip_at:
            return
        if self.every(self.nan_every, k):
            tau_u = math.nan
        if self.every(self.late_every, k):
            time.sleep(self.delay)
        cmd = WrenchStamped()
        cmd.header.stamp.sec, cmd.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        cmd.header.frame_id = 'base_link'
        cmd.wrench.force.x = tau_u
        cmd.wrench.torque.z = tau_r
        self.pub.publish(cmd)
        self.last_cmd = cmd
        if self.every(self.twice_every, k):
            self.pub.publish(cmd)


def _early_parameter(args, name: str, default):
    """Return a -p name:=value of the command line, read before the node exists."""
    for a in args or []:
        if a.startswith(f'{name}:='):
            value = a.split(':=', 1)[1]
            return value.lower() == 'true' if isinstance(default, bool) else type(default)(value)
    return default


def main(args=None) -> int:
    args = sys.argv if args is None else args
    time.sleep(_early_parameter(args, 'start_delay', 0.0))
    rclpy.init(args=args)
    node = FaultyController(_early_parameter(args, 'parameter_services', True))
    code = 0
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except SystemExit as exc:
        code = exc.code
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main(sys.argv))
