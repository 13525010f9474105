"""Controller node: the backstepping law between odometry, reference and the vessel.

Subscribes ``odom`` (nav_msgs/Odometry) and ``reference`` (ship_interfaces/ReferenceState);
publishes ``cmd_wrench`` (geometry_msgs/WrenchStamped, force.x = tau_u [N], torque.z =
tau_r [N m]) and ``controller/diagnostics`` (ship_interfaces/ControllerDiagnostics), both
stamped like the odometry they answer.

Pairing odometry with a reference (parameter ``mode``):

* ``lockstep``: odometry k is paired with the reference of the same stamp, whichever arrives
  first; nothing depends on arrival order or on the wall clock.
* ``realtime`` (SIL paced to the wall clock) and ``external`` (a real or emulated vessel on
  the wall clock): each odometry sample is paired with the newest reference whose stamp is
  not later than its own, and answered at once. Odometry with no such reference, or with
  only one older than ``stale_timeout``, gets no command (counted as ``no_reference``).

Watchdog (``realtime`` and ``external``, armed by the first command): a timer on the node's
clock checks, at the control rate, when odometry last arrived and how new the newest
reference is. When either is older than ``stale_timeout``, the controller publishes zero
commands, with diagnostics whose status says why (STATUS_STALE_ODOMETRY,
STATUS_STALE_REFERENCE), logs it once, and logs again when data returns; the law's commands
resume with the first fresh pair.

Odometry or references that are not finite or not physically possible
(ship_plant.ros_interface.plausible_*) are rejected (counted, logged throttled) and produce
no command; a command the law makes non-finite is replaced by zero thrust.
"""

from collections import deque
import sys
import time

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from ship_controller.backstepping import BacksteppingController, Gains
from ship_controller.ros_messages import diagnostics_fields, DiagnosticsCdr, watchdog_fields
from ship_core.config import from_dict
from ship_core.limits import ActuatorLimits
from ship_core.limits import plausible_command, plausible_state
from ship_core.model import ShipParams
from ship_core.reference import plausible_reference
from ship_interfaces.msg import ControllerDiagnostics, ReferenceState
from ship_ros_common.conversions import OdometryCdr, WrenchCdr
from ship_ros_common.parameters import declare_record, declare_simple, read_record
from ship_ros_common.reference_messages import ReferenceCdr
from ship_ros_common.runner import run_node
from ship_ros_common.stamps import period_ns
from ship_ros_common.startup import (finish_publishers, ReadySignal, wait_for_publishers,
                                     wait_for_subscribers)
from ship_ros_common.timing import Timing
from ship_ros_common.topics import (QOS_DATA, TOPIC_COMMAND, TOPIC_DIAGNOSTICS, TOPIC_ODOM,
                                    TOPIC_REFERENCE)

RECORDS = (('model', ShipParams()), ('gains', Gains()), ('limits', ActuatorLimits()))


class ControllerNode(Node):
    """Computes one command per odometry sample."""

    def __init__(self):
        super().__init__('controller')
        rate = declare_simple(self, 'control_rate', 50.0, 'control rate', 'Hz', gt=0.0,
                              le=1000.0)
        duration = declare_simple(self, 'duration', 450.0, 'duration of the run; 0 runs until '
                                  'shut down', 's', ge=0.0)
        self.mode = declare_simple(self, 'mode', 'lockstep', 'lockstep, realtime or external '
                                   '(see the module documentation)',
                                   choices=('lockstep', 'realtime', 'external'))
        self.stale_timeout = declare_simple(self, 'stale_timeout', 0.5, 'realtime and '
                                            'external: command zero when odometry or '
                                            'reference is older than this', 's', gt=0.0)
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
        self.last_step = int(round(duration * rate)) - 1 if duration else None
        self.pub_cmd = self.create_publisher(WrenchStamped, TOPIC_COMMAND, QOS_DATA)
        self.pub_diag = self.create_publisher(ControllerDiagnostics, TOPIC_DIAGNOSTICS,
                                              QOS_DATA)
        self.sub_ref = None
        # Odometry and references in, commands and diagnostics out, as serialized CDR
        # (ship_ros_common.cdr): the bytes rclpy would make, without its message objects.
        self.sub_odom = self.create_subscription(Odometry, TOPIC_ODOM, self.on_odom, QOS_DATA,
                                                 raw=True)
        self.ready = None
        if self.mode != 'external':
            self.subscribe_reference()
            self.ready = ReadySignal(self)
        self.refs = {}  # lockstep: stamp ns -> (step, Reference), waiting for their odometry
        self.states = {}  # lockstep: stamp ns -> state, waiting for their reference
        self.queue = deque()  # realtime/external: (stamp ns, step, Reference), oldest first
        self.stale_ns = int(self.stale_timeout * 1e9)
        self.odom_arrival = None  # node clock [ns] when the newest odometry arrived
        self.watchdog = None  # status of the watchdog's zero commands while they last
        if self.mode != 'lockstep':
            self.create_timer(1.0 / rate, self.on_watchdog)
        self.published = 0
        self.zero_commands = 0
        self.t_odom = 0.0
        self.cmd_cdr = WrenchCdr()
        self.diag_cdr = DiagnosticsCdr()
        self.watchdog_zero = 0
        self.counts = {'rejected_odom': 0, 'rejected_reference': 0, 'no_reference': 0,
                       'unsafe_command': 0, 'stale_odometry': 0, 'stale_reference': 0,
                       'reference_out_of_order': 0}
        self.done = False
        self.exit_code = 0

    def subscribe_reference(self) -> None:
        """Subscribe to the reference (the planner waits for this subscription)."""
        self.sub_ref = self.create_subscription(ReferenceState, TOPIC_REFERENCE,
                                                self.on_reference, QOS_DATA, raw=True)

    def start(self) -> None:
        """Wait for the run's subscribers of commands and diagnostics; report ready.

        With a simulated plant: once the odometry and reference readers have matched their
        writers, say so on ``sil/ready``; the plant's sample 0 waits for it
        (ship_plant.ros_interface, Start-up).

        External mode: first wait until the odometry subscription has matched the vessel's
        driver, and only then subscribe to the reference. The planner starts the reference
        once this subscription has matched, so the controller hears the vessel from the
        reference's first sample on.

        (Endpoints are otherwise all made in the constructor: one created late is announced
        to the other processes with the next discovery heartbeat, measured up to 3 s later,
        which a realtime run cannot wait for.)
        """
        if self.mode == 'external':
            wait_for_publishers(self.sub_odom, 1)
            self.subscribe_reference()
        wait_for_subscribers(self, ((self.pub_cmd, self.gates[0]),
                                    (self.pub_diag, self.gates[1])))
        if self.ready is not None:  # a simulated plant waits for this (see the handshake)
            wait_for_publishers(self.sub_odom, 1)
            wait_for_publishers(self.sub_ref, 1)
            self.ready.send()

    # The two rejection branches below log from separate call sites on purpose: rclpy throttles
    # per call site, and a shared helper would let one kind of rejection hide the other.
    def on_odom(self, raw: bytes) -> None:
        self.t_odom = time.perf_counter()
        if self.ready is not None and self.ready.timer is not None:
            self.ready.stop()
        try:
            ns, state = OdometryCdr.decode(raw)
        except ValueError as exc:
            self.counts['rejected_odom'] += 1
            self.get_logger().error(f'rejected odometry: {exc} ({self.counts["rejected_odom"]} '
                                    f'so far)', throttle_duration_sec=1.0)
            return
        if not plausible_state(*state):
            self.counts['rejected_odom'] += 1
            self.get_logger().error(f'rejected odometry {state}: not finite or not possible '
                                    f'({self.counts["rejected_odom"]} so far)',
                                    throttle_duration_sec=1.0)
            return
        if self.mode != 'lockstep':
            self.odom_arrival = self.get_clock().now().nanoseconds
            q = self.queue
            while len(q) > 1 and q[1][0] <= ns:  # drop references newer ones replace
                q.popleft()
            if q and ns - self.stale_ns <= q[0][0] <= ns:
                self.command(ns, state, *q[0][1:])
            elif q or self.published:  # (odometry before the reference's start is expected)
                self.counts['no_reference'] += 1
            return
        pair = self.refs.pop(ns, None)
        if pair is None:
            self.states[ns] = state
        else:
            self.command(ns, state, *pair)

    def on_reference(self, raw: bytes) -> None:
        try:
            ns, step, ref = ReferenceCdr.decode(raw)
        except ValueError as exc:
            self.counts['rejected_reference'] += 1
            self.get_logger().error(f'rejected a reference: {exc} '
                                    f'({self.counts["rejected_reference"]} so far)',
                                    throttle_duration_sec=1.0)
            return
        if not plausible_reference(ref):
            self.counts['rejected_reference'] += 1
            self.get_logger().error(f'rejected a reference that is not finite or not possible '
                                    f'({self.counts["rejected_reference"]} so far)',
                                    throttle_duration_sec=1.0)
            return
        if self.mode != 'lockstep':
            if self.queue and ns <= self.queue[-1][0]:
                self.counts['reference_out_of_order'] += 1
                return
            self.queue.append((ns, step, ref))
            return
        state = self.states.pop(ns, None)
        if state is None:
            self.refs[ns] = (step, ref)
        else:
            self.command(ns, state, step, ref)

    def command(self, ns: int, state: tuple, step: int, ref) -> None:
        """Publish the command for stamp ns (reference sample step), and its diagnostics."""
        c = self.law.compute(*state, ref)
        if not plausible_command(c.tau_u, c.tau_r):  # never send garbage to the actuators
            self.counts['unsafe_command'] += 1
            self.get_logger().error(f'the law gave ({c.tau_u}, {c.tau_r}); sent zero thrust',
                                    throttle_duration_sec=1.0)
            c = c._replace(tau_u=0.0, tau_r=0.0)
        self.pub_cmd.publish(self.cmd_cdr.encode(ns, c.tau_u, c.tau_r))
        self.timing.add(time.perf_counter() - self.t_odom)
        self.pub_diag.publish(self.diag_cdr.encode(ns, diagnostics_fields(c, step)))
        self.published += 1
        if len(self.refs) > 1000:  # references of odometry samples that were lost
            for old in [t for t in self.refs if t < ns]:
                del self.refs[old]
        if self.watchdog is not None:
            self.get_logger().info(f'tracking resumed after {self.watchdog_zero} zero commands')
            self.watchdog = None
        if self.last_step is not None and step >= self.last_step:
            self.done = True

    def on_watchdog(self) -> None:
        """Command zero while odometry or reference is stale (realtime and external)."""
        if self.published == 0 or self.done:
            return  # armed by the first command
        now = self.get_clock().now().nanoseconds
        if now - self.odom_arrival > self.stale_ns:
            status, what = ControllerDiagnostics.STATUS_STALE_ODOMETRY, 'odometry'
            age = now - self.odom_arrival
        elif not self.queue or now - self.queue[-1][0] > self.stale_ns:
            status, what = ControllerDiagnostics.STATUS_STALE_REFERENCE, 'reference'
            age = now - self.queue[-1][0] if self.queue else 0
        else:
            return
        if self.watchdog != status:
            self.counts['stale_' + what] += 1
            self.watchdog_zero = 0
            self.get_logger().warning(f'{what} is stale ({age * 1e-9:.2f} s > '
                                      f'{self.stale_timeout:g} s): commanding zero thrust')
            self.watchdog = status
        step = self.queue[-1][1] if self.queue else 0
        self.pub_cmd.publish(self.cmd_cdr.encode(now, 0.0, 0.0))
        self.pub_diag.publish(self.diag_cdr.encode(now, watchdog_fields(status, step)))
        self.zero_commands += 1
        self.watchdog_zero += 1

    def finish(self) -> None:
        """Wait until the plant and recorder have every command."""
        finish_publishers((self.pub_cmd, self.pub_diag))
        n = self.published + self.zero_commands
        self.get_logger().info(f'published {self.pub_cmd.topic_name}={n} '
                               f'{self.pub_diag.topic_name}={n}')
        self.timing.report(self, 'odom_to_command')
        bad = {k: v for k, v in self.counts.items() if v}
        if bad:
            self.get_logger().warning(f'finished with {bad}')


def main(args=None) -> int:
    """Run the controller node."""
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    sys.exit(main(sys.argv))
