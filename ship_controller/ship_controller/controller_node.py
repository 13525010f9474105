"""Controller node: the backstepping law between odometry, reference and the vessel.

Subscribes ``odom`` (nav_msgs/Odometry) and ``reference`` (ship_interfaces/ReferenceState);
publishes ``cmd_wrench`` (geometry_msgs/WrenchStamped, force.x = tau_u [N], torque.z =
tau_r [N m]) and ``controller/diagnostics`` (ship_interfaces/ControllerDiagnostics), both
stamped like the odometry they answer; with the robust law (``controller.law: robust``) also
``controller/estimate`` (ship_interfaces/ControllerEstimate): its estimator's state, one
message per command, stamped like it.

Pairing odometry with a reference (parameter ``mode``: ``lockstep``, ``realtime`` or
``external``) and the watchdog that commands zero thrust when odometry or reference is older
than ``stale_timeout`` (``realtime`` and ``external``) are decided by the ROS-free core
:mod:`ship_controller.pairing`, whose documentation gives their rules; this node logs what
they report and publishes the commands.

Every odometry sample with a readable stamp gets exactly one command stamped like it in
lockstep (the plant waits for it). A sample that is not finite or not physically possible
(ship_core.limits.plausible_state) is refused (counted as ``refused_odometry``, logged
throttled, naming the bad variable): in lockstep it is answered at once with zero thrust and
diagnostics status ``STATUS_REFUSED_ODOMETRY``, in realtime and external it gets no command
(ship_controller.pairing). A payload that cannot be decoded at all has no stamp to answer: it
is counted as ``rejected_odom`` and gets no command (the plant's own samples always decode;
were one of them unreadable in transit, the lockstep plant would wait for it, and run_sil
would report the run stalled). References that are not plausible
(ship_core.reference.plausible_reference) are rejected (``rejected_reference``) and pair with
nothing. When the law gives no usable command for a pair (an arithmetic error inside it:
``law_failed``; a command not finite or beyond MAX_EFFORT: ``unsafe_command``), zero thrust
is sent with status ``STATUS_LAW_FAILED`` (BacksteppingController.safe_compute).
"""

import sys
import time

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from ship_controller.backstepping import Gains, LAW_RAISED
from ship_controller.laws import LawChoice, make_law
from ship_controller.pairing import (LAW_FAILED, LockstepPairing, OK, RealtimePairing,
                                     REFUSED_ODOMETRY, STALE_ODOMETRY, STALE_REFERENCE,
                                     STALE_WHAT, Watchdog)
from ship_controller.ros_messages import (diagnostics_fields, DiagnosticsCdr, estimate_msg,
                                          watchdog_fields, zero_fields)
from ship_core.allocation import AllocationConfig
from ship_core.config import from_dict
from ship_core.limits import ActuatorLimits
from ship_core.limits import implausible_state, plausible_state
from ship_core.model import ShipParams
from ship_core.reference import plausible_reference
from ship_core.thrusters import Thrusters
from ship_interfaces.msg import ControllerDiagnostics, ControllerEstimate, ReferenceState
from ship_ros_common.conversions import OdometryCdr, WrenchCdr
from ship_ros_common.parameters import declare_record, declare_simple, read_record
from ship_ros_common.reference_messages import ReferenceCdr
from ship_ros_common.runner import run_node
from ship_ros_common.stamps import period_ns
from ship_ros_common.startup import (finish_publishers, wait_for_publishers,
                                     wait_for_subscribers)
from ship_ros_common.timing import Timing
from ship_ros_common.topics import (QOS_DATA, TOPIC_COMMAND, TOPIC_DIAGNOSTICS, TOPIC_ESTIMATE,
                                    TOPIC_ODOM, TOPIC_REFERENCE)
from ship_ros_common.usage import own_arguments

RECORDS = (('model', ShipParams()), ('gains', Gains()), ('limits', ActuatorLimits()),
           ('controller', LawChoice()), ('thrusters', Thrusters()),
           ('allocation', AllocationConfig()))
#: The core's statuses as ControllerDiagnostics statuses (the same values).
STATUS = {OK: ControllerDiagnostics.STATUS_OK,
          STALE_ODOMETRY: ControllerDiagnostics.STATUS_STALE_ODOMETRY,
          STALE_REFERENCE: ControllerDiagnostics.STATUS_STALE_REFERENCE,
          REFUSED_ODOMETRY: ControllerDiagnostics.STATUS_REFUSED_ODOMETRY,
          LAW_FAILED: ControllerDiagnostics.STATUS_LAW_FAILED}
assert all(k == v for k, v in STATUS.items()), STATUS
#: The counts logged at the end (those not zero), in this order.
COUNTS = ('rejected_odom', 'refused_odometry', 'rejected_reference', 'no_reference',
          'law_failed', 'unsafe_command', 'stale_odometry', 'stale_reference',
          'reference_out_of_order')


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
                                     'controller/diagnostics to wait for', ge=0),
                      declare_simple(self, 'estimate_subscribers', 0, 'subscribers of '
                                     'controller/estimate to wait for (robust law only)',
                                     ge=0))
        self.timing = Timing(declare_simple(
            self, 'report_timing', False, 'log the wall time from odometry arrival to '
            'command publication (p50, p99) at the end'))
        cfg = {}
        for name, default in RECORDS:
            declare_record(self, name + '.', default)
            cfg[name] = from_dict(type(default), read_record(self, name + '.', default),
                                  name + '.')
        self.law = make_law(cfg['controller'], cfg['model'], cfg['gains'], cfg['limits'],
                            1.0 / rate, cfg['thrusters'], cfg['allocation'])
        self.period_ns = period_ns(rate)
        self.last_step = int(round(duration * rate)) - 1 if duration else None
        self.pub_cmd = self.create_publisher(WrenchStamped, TOPIC_COMMAND, QOS_DATA)
        self.pub_diag = self.create_publisher(ControllerDiagnostics, TOPIC_DIAGNOSTICS,
                                              QOS_DATA)
        # The robust law's estimator, as message objects (not on the paper law's path).
        self.pub_est = None
        self.est_msg = None
        if cfg['controller'].law == 'robust':
            self.pub_est = self.create_publisher(ControllerEstimate, TOPIC_ESTIMATE, QOS_DATA)
            self.est_msg = ControllerEstimate()
        self.estimates = 0
        self.sub_ref = None
        # Odometry and references in, commands and diagnostics out, as serialized CDR
        # (ship_ros_common.cdr): the bytes rclpy would make, without its message objects.
        self.sub_odom = self.create_subscription(Odometry, TOPIC_ODOM, self.on_odom, QOS_DATA,
                                                 raw=True)
        if self.mode != 'external':
            self.subscribe_reference()
        stale_ns = int(self.stale_timeout * 1e9)
        self.watchdog = None  # realtime and external only
        if self.mode == 'lockstep':
            self.pairing = LockstepPairing(self.last_step)
        else:
            self.pairing = RealtimePairing(stale_ns, self.last_step)
            self.watchdog = Watchdog(self.pairing, stale_ns)
            self.create_timer(1.0 / rate, self.on_watchdog)
        self.t_odom = 0.0
        self.cmd_cdr = WrenchCdr()
        self.diag_cdr = DiagnosticsCdr()
        self.counts = {'rejected_odom': 0, 'rejected_reference': 0, 'law_failed': 0,
                       'unsafe_command': 0}
        self.exit_code = 0

    @property
    def done(self) -> bool:
        """Return whether the command of the run's last step has been made."""
        return self.pairing.done

    def subscribe_reference(self) -> None:
        """Subscribe to the reference (the planner waits for this subscription)."""
        self.sub_ref = self.create_subscription(ReferenceState, TOPIC_REFERENCE,
                                                self.on_reference, QOS_DATA, raw=True)

    def start(self) -> None:
        """Wait for the run's subscribers of commands and diagnostics.

        With a simulated plant that is all: the plant and the planner make sure that this
        node's readers have matched them before they send anything (ship_ros_common.startup
        PeerProbe), as they do for a controller of any other project.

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
                                    (self.pub_diag, self.gates[1]))
                             + (((self.pub_est, self.gates[2]),) if self.pub_est else ()))

    # The rejection branches below log from separate call sites on purpose: rclpy throttles
    # per call site, and a shared helper would let one kind of rejection hide the other.
    def on_odom(self, raw: bytes) -> None:
        self.t_odom = time.perf_counter()
        try:
            ns, state = OdometryCdr.decode(raw)
        except ValueError as exc:  # no stamp: nothing to answer
            self.counts['rejected_odom'] += 1
            self.get_logger().error(f'rejected odometry: {exc} ({self.counts["rejected_odom"]} '
                                    f'so far); no command', throttle_duration_sec=1.0)
            return
        if not plausible_state(*state):
            if self.pairing.refuse(ns):
                self.send_zero(ns, REFUSED_ODOMETRY, ns // self.period_ns)
                self.get_logger().error(
                    f'rejected odometry stamped {ns * 1e-9:.3f} s: {implausible_state(*state)}; '
                    f'answered with zero thrust ({self.pairing.refusals} refused so far)',
                    throttle_duration_sec=1.0)
            else:
                self.get_logger().error(
                    f'rejected odometry stamped {ns * 1e-9:.3f} s: {implausible_state(*state)}; '
                    f'no command ({self.pairing.refusals} refused so far)',
                    throttle_duration_sec=1.0)
            return
        if self.watchdog is None:
            pair = self.pairing.odometry(ns, state)
        else:
            pair = self.pairing.odometry(ns, state, self.get_clock().now().nanoseconds)
        if pair is not None:
            self.command(ns, *pair)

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
        pair = self.pairing.reference(ns, step, ref)
        if pair is not None:
            self.command(ns, *pair)

    def command(self, ns: int, state: tuple, step: int, ref) -> None:
        """Publish the command for stamp ns (reference sample step), and its diagnostics."""
        c, failure, why = self.law.safe_compute(*state, ref)  # never garbage to the actuators
        status = OK
        if failure is not None:
            status = LAW_FAILED
            self.counts[failure] += 1
            if failure == LAW_RAISED:
                self.get_logger().error(f'the law failed at {ns * 1e-9:.3f} s ({why}); sent zero '
                                        f'thrust ({self.counts[failure]} so far)',
                                        throttle_duration_sec=1.0)
            else:
                self.get_logger().error(f'{why}; sent zero thrust ({self.counts[failure]} so '
                                        f'far)', throttle_duration_sec=1.0)
        self.pub_cmd.publish(self.cmd_cdr.encode(ns, c.tau_u, c.tau_r))
        self.timing.add(time.perf_counter() - self.t_odom)
        self.pub_diag.publish(self.diag_cdr.encode(ns, diagnostics_fields(c, step, status)))
        self.publish_estimate(ns, step)
        if self.watchdog is not None:
            zeros = self.watchdog.command()
            if zeros is not None:
                self.get_logger().info(f'tracking resumed after {zeros} zero commands')

    def send_zero(self, ns: int, status: int, step: int) -> None:
        """Publish zero thrust stamped ns, with diagnostics of status (errors NaN)."""
        self.pub_cmd.publish(self.cmd_cdr.encode(ns, 0.0, 0.0))
        self.timing.add(time.perf_counter() - self.t_odom)
        self.pub_diag.publish(self.diag_cdr.encode(ns, zero_fields(STATUS[status], step)))
        self.publish_estimate(ns, step)

    def publish_estimate(self, ns: int, step: int) -> None:
        """Publish the robust law's estimator state stamped ns (none with the paper law).

        The state after the command of stamp ns: held from the law's last command when the law
        did not make this one (a refusal, a failure, the watchdog).
        """
        if self.pub_est is None:
            return
        self.pub_est.publish(estimate_msg(self.law.estimate, self.law.crab, step, ns,
                                          self.est_msg))
        self.estimates += 1

    def on_watchdog(self) -> None:
        """Command zero while odometry or reference is stale (realtime and external)."""
        now = self.get_clock().now().nanoseconds
        zero = self.watchdog.tick(now)
        if zero is None:
            return
        if zero.changed:
            self.get_logger().warning(f'{STALE_WHAT[zero.status]} is stale ('
                                      f'{zero.age_ns * 1e-9:.2f} s > {self.stale_timeout:g} '
                                      f's): commanding zero thrust')
        self.pub_cmd.publish(self.cmd_cdr.encode(now, 0.0, 0.0))
        self.pub_diag.publish(self.diag_cdr.encode(now, watchdog_fields(STATUS[zero.status],
                                                                        zero.step)))
        self.publish_estimate(now, zero.step)

    def finish(self) -> None:
        """Wait until the plant and recorder have every command."""
        finish_publishers((self.pub_cmd, self.pub_diag) + ((self.pub_est,) if self.pub_est
                                                           else ()))
        n = self.pairing.commands + self.pairing.zero_commands + \
            (self.watchdog.zero_commands if self.watchdog else 0)
        estimates = f' {self.pub_est.topic_name}={self.estimates}' if self.pub_est else ''
        self.get_logger().info(f'published {self.pub_cmd.topic_name}={n} '
                               f'{self.pub_diag.topic_name}={n}{estimates}')
        self.timing.report(self, 'odom_to_command')
        counts = {**self.counts, **self.pairing.counts,
                  'refused_odometry': self.pairing.refusals,
                  **(self.watchdog.counts if self.watchdog else {})}
        bad = {k: counts[k] for k in COUNTS if counts.get(k)}
        if bad:
            self.get_logger().warning(f'finished with {bad}')


def main(args=None) -> int:
    """Run the controller node."""
    code = own_arguments(args, 'ship_controller', 'controller', __file__, __doc__.splitlines()[0])
    return run_node(ControllerNode, args) if code is None else code


if __name__ == '__main__':
    sys.exit(main(sys.argv))
