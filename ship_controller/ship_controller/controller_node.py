"""Controller node: the backstepping law between odometry, reference and the vessel.

Subscribes ``odom`` (nav_msgs/Odometry) and ``reference`` (ship_interfaces/ReferenceState);
publishes ``cmd_wrench`` (geometry_msgs/WrenchStamped, force.x = tau_u [N], torque.z =
tau_r [N m]) and ``controller/diagnostics`` (ship_interfaces/ControllerDiagnostics), both
stamped like the odometry they answer.

Odometry k is paired with the reference of the same stamp, whichever arrives first; nothing
depends on arrival order or on the wall clock. In ``realtime`` mode, odometry whose
reference has not arrived yet uses the newest earlier reference and is counted as
``reference_late``. Odometry or references that are not finite or not physically possible
(ship_plant.ros_interface.plausible_*) are rejected (counted, logged throttled) and produce
no command; a command the law makes non-finite is replaced by zero thrust.
"""

import sys
import time

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from ship_controller.backstepping import BacksteppingController, Gains
from ship_controller.ros_messages import diagnostics_msg
from ship_interfaces.msg import ControllerDiagnostics, ReferenceState
from ship_planner.ros_messages import reference_of
from ship_plant.config import from_dict
from ship_plant.model import ShipParams
from ship_plant.plant import ActuatorLimits
from ship_plant.ros_interface import (declare_record, declare_simple,
                                      finish_publishers, from_time, period_ns,
                                      plausible_command, plausible_reference, plausible_state,
                                      QOS_DATA,
                                      read_record, run_node, state_of, Timing, TOPIC_COMMAND,
                                      TOPIC_DIAGNOSTICS, TOPIC_ODOM, TOPIC_REFERENCE,
                                      wait_for_subscribers, wrench)

RECORDS = (('model', ShipParams()), ('gains', Gains()), ('limits', ActuatorLimits()))


class ControllerNode(Node):
    """Computes one command per odometry sample."""

    def __init__(self):
        super().__init__('controller')
        rate = declare_simple(self, 'control_rate', 50.0, 'control rate', 'Hz', gt=0.0,
                              le=1000.0)
        duration = declare_simple(self, 'duration', 450.0, 'duration of the run; 0 runs until '
                                  'shut down', 's', ge=0.0)
        self.mode = declare_simple(self, 'mode', 'lockstep', 'lockstep or realtime',
                                   choices=('lockstep', 'realtime'))
        self.gates = (declare_simple(self, 'command_subscribers', 1, 'subscribers of '
                                     'cmd_wrench to wait for before the first command', ge=0),
                      declare_simple(self, 'diagnostics_subscribers', 0, 'subscribers of '
                                     'controller/diagnostics to wait for', ge=0))
        self.timing = Timing(declare_simple(
            self, 'report_timing', False, 'log the wall time from odometry arrival to '
            'command publication (p50, p99) at the end'))
        cfg = {}
        for name, default in RECORDS:
            declare_record(self, name + '.', default)
            cfg[name] = from_dict(type(default), read_record(self, name + '.', default),
                                  name + '.')
        self.law = BacksteppingController(cfg['model'], cfg['gains'], cfg['limits'])
        self.period_ns = period_ns(rate)
        self.last_ns = (int(round(duration * rate)) - 1) * self.period_ns if duration else None
        self.pub_cmd = self.create_publisher(WrenchStamped, TOPIC_COMMAND, QOS_DATA)
        self.pub_diag = self.create_publisher(ControllerDiagnostics, TOPIC_DIAGNOSTICS,
                                              QOS_DATA)
        self.create_subscription(Odometry, TOPIC_ODOM, self.on_odom, QOS_DATA)
        self.create_subscription(ReferenceState, TOPIC_REFERENCE, self.on_reference, QOS_DATA)
        self.refs = {}  # stamp ns -> Reference, waiting for their odometry
        self.states = {}  # stamp ns -> state, waiting for their reference
        self.newest_ref = None
        self.published = 0
        self.t_odom = 0.0
        self.cmd_msg = WrenchStamped()
        self.diag_msg = ControllerDiagnostics()
        self.counts = {'rejected_odom': 0, 'rejected_reference': 0, 'reference_late': 0,
                       'unsafe_command': 0}
        self.done = False
        self.exit_code = 0

    def start(self) -> None:
        """Wait for the run's subscribers of commands and diagnostics."""
        wait_for_subscribers(self, ((self.pub_cmd, self.gates[0]),
                                    (self.pub_diag, self.gates[1])))

    # The two rejection branches below log from separate call sites on purpose: rclpy throttles
    # per call site, and a shared helper would let one kind of rejection hide the other.
    def on_odom(self, msg: Odometry) -> None:
        self.t_odom = time.perf_counter()
        state = state_of(msg)
        if not plausible_state(*state):
            self.counts['rejected_odom'] += 1
            self.get_logger().error(f'rejected odometry {state}: not finite or not possible '
                                    f'({self.counts["rejected_odom"]} so far)',
                                    throttle_duration_sec=1.0)
            return
        ns = from_time(msg.header.stamp)
        ref = self.refs.pop(ns, None)
        if ref is None and self.mode == 'realtime' and self.newest_ref is not None \
                and self.newest_ref.t * 1e9 < ns:
            self.counts['reference_late'] += 1
            ref = self.newest_ref
        if ref is None:
            self.states[ns] = state
        else:
            self.command(ns, state, ref)

    def on_reference(self, msg: ReferenceState) -> None:
        ref = reference_of(msg)
        if not plausible_reference(ref):
            self.counts['rejected_reference'] += 1
            self.get_logger().error(f'rejected a reference that is not finite or not possible '
                                    f'({self.counts["rejected_reference"]} so far)',
                                    throttle_duration_sec=1.0)
            return
        ns = from_time(msg.header.stamp)
        self.newest_ref = ref
        state = self.states.pop(ns, None)
        if state is None:
            self.refs[ns] = ref
        else:
            self.command(ns, state, ref)

    def command(self, ns: int, state: tuple, ref) -> None:
        """Publish the command for stamp ns, and its diagnostics."""
        c = self.law.compute(*state, ref)
        if not plausible_command(c.tau_u, c.tau_r):  # never send garbage to the actuators
            self.counts['unsafe_command'] += 1
            self.get_logger().error(f'the law gave ({c.tau_u}, {c.tau_r}); sent zero thrust',
                                    throttle_duration_sec=1.0)
            c = c._replace(tau_u=0.0, tau_r=0.0)
        k = ns // self.period_ns
        self.pub_cmd.publish(wrench(ns, c.tau_u, c.tau_r, self.cmd_msg))
        self.timing.add(time.perf_counter() - self.t_odom)
        self.pub_diag.publish(diagnostics_msg(c, k, ns, self.diag_msg))
        self.published += 1
        if self.mode == 'realtime':  # forget references that can no longer be used
            for old in [t for t in self.refs if t <= ns]:
                del self.refs[old]
        if self.last_ns is not None and ns >= self.last_ns:
            self.done = True

    def finish(self) -> None:
        """Wait until the plant and recorder have every command."""
        finish_publishers((self.pub_cmd, self.pub_diag))
        self.get_logger().info(f'published {self.pub_cmd.topic_name}={self.published} '
                               f'{self.pub_diag.topic_name}={self.published}')
        self.timing.report(self, 'odom_to_command')
        bad = {k: v for k, v in self.counts.items() if v}
        if bad:
            self.get_logger().warning(f'finished with {bad}')


def main(args=None) -> int:
    """Run the controller node."""
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    sys.exit(main(sys.argv))
