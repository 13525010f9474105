"""Trial node: the boat-side manoeuvring trials (ship_core.trials) as a ROS 2 node.

Subscribes ``odom`` (nav_msgs/Odometry: pose in odom, twist in base_link) and answers each
sample with one ``cmd_wrench`` (geometry_msgs/WrenchStamped: force.x = surge force tau_u [N],
torque.z = yaw moment tau_r [N m], stamped with the odometry's stamp: the controller
contract of docs/controller_interface.md, so that the SIL runs it as a lockstep controller
with ``run_sil.py --controller CMD``). The trial set, a YAML file (``trial_set``: the
manoeuvres and the safety rules, see ship_trials.trial_core), is sailed open loop, one
manoeuvre after the other, from the first odometry on.

Each phase is published on ``trial/phase`` (diagnostic_msgs/DiagnosticArray) as it starts:
``header.stamp`` = its start (the odometry's time base), one status named ``trial`` whose
level is OK (ERROR for ``aborted``), message ``<manoeuvre>: <phase>``, and the values
``manoeuvre`` (index in the trial set, -1 for the trial's end), ``name`` (zigzag 10/10 port
first, speed steps, ...), ``phase`` (approach, zig, zag, turn, release, step 1, ...; done or
aborted at the end), ``start_s`` (the start [s], the stamp as seconds), ``tau_u_N`` (surge
force [N]) and ``tau_r_Nm`` (yaw moment [N m]) commanded in the phase, and ``reason`` (why
the trial ended; empty before). Zig-zag switches are the starts of their zig and zag phases.

The safety rules are the trial machine's own (geofence, speed limit, time limit, stale or
non-finite odometry): breaking one ends the trial, and zero thrust is commanded from then on.
On the wall clock (``mode: wall``, against a vessel) a watchdog on the steady clock passes the
time since the newest odometry to the trial machine, which aborts when it is older than
``odom_timeout``: a zero command is published then, whether odometry comes or not. On every
way out (Ctrl-C, SIGTERM, shutdown) zero thrust is published (in lockstep only when the last
command was not zero already: the plant has stopped by then). The node also subscribes
``reference`` (what the SIL's planner waits for a controller to read) and ignores it.
Imports neither the simulator nor the SIL tooling.
"""

import signal
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from ship_core.config import ConfigError
from ship_core.trials import ABORTED, Odometry as TrialOdometry
from ship_interfaces.msg import ReferenceState
from ship_ros_common.conversions import state_of, wrench
from ship_ros_common.parameters import declare_simple
from ship_ros_common.runner import run_node
from ship_ros_common.stamps import from_time, to_time
from ship_ros_common.topics import (QOS_DATA, TOPIC_COMMAND, TOPIC_ODOM, TOPIC_REFERENCE,
                                    TOPIC_TRIAL_PHASE)
from ship_ros_common.usage import own_arguments
from ship_trials.trial_core import load_trial_set, MODES, TrialRunner


def _steady() -> float:
    return time.monotonic()


def phase_message(p, ns: int) -> DiagnosticArray:
    """Return the trial/phase message of a PhaseStart that started at ns [ns]."""
    msg = DiagnosticArray()
    msg.header.stamp = to_time(ns)
    level = DiagnosticStatus.ERROR if p.phase == ABORTED else DiagnosticStatus.OK
    text = f'{p.name}: {p.phase}' + (f' ({p.reason})' if p.reason else '')
    status = DiagnosticStatus(level=level, name='trial', message=text)
    status.values = [KeyValue(key=k, value=v) for k, v in (
        ('manoeuvre', str(p.manoeuvre)), ('name', p.name), ('phase', p.phase),
        ('start_s', repr(float(p.stamp))), ('tau_u_N', repr(float(p.tau_u))),
        ('tau_r_Nm', repr(float(p.tau_r))), ('reason', p.reason))]
    msg.status = [status]
    return msg


class TrialNode(Node):
    """odom in; cmd_wrench and trial/phase out."""

    def __init__(self):
        super().__init__('trial_node')
        path = declare_simple(self, 'trial_set', '', 'the trial set: a YAML file of '
                              'manoeuvres and safety rules (ship_trials.trial_core)')
        if not path:
            raise ConfigError('trial_set: no trial set given; add -p trial_set:=FILE (a YAML '
                              'file of manoeuvres and safety, e.g. '
                              'share/ship_trials/config/trials_paper.yaml)')
        mode = declare_simple(self, 'mode', 'wall', 'time base: lockstep (the SIL steps on '
                              'the commands: no watchdog) or wall (a vessel: a watchdog on the '
                              'steady clock ends the trial on stale odometry)', choices=MODES)
        period = declare_simple(self, 'watchdog_period', 0.05, 'wall: how often the '
                                'watchdog looks at the age of the odometry', 's', gt=0.0, le=1.0)
        self.runner = TrialRunner(load_trial_set(path), mode)
        self.pub = self.create_publisher(WrenchStamped, TOPIC_COMMAND, QOS_DATA)
        self.pub_phase = self.create_publisher(DiagnosticArray, TOPIC_TRIAL_PHASE, QOS_DATA)
        self.create_subscription(Odometry, TOPIC_ODOM, self.on_odom, QOS_DATA)
        self.create_subscription(ReferenceState, TOPIC_REFERENCE, lambda msg: None, QOS_DATA)
        if mode == 'wall':
            self.create_timer(period, self.on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.path = path
        self.done = False  # runs until it is stopped
        self.exit_code = 0
        self.answered = 0
        # Ctrl-C must leave the ROS context up until zero thrust is out: rclpy's own handler
        # would shut it down first, and then nothing can be published (safe_stop). The spin
        # loop ends at its next look at done (50 ms), and the zero goes out then.
        signal.signal(signal.SIGINT, self.on_signal)
        signal.signal(signal.SIGTERM, self.on_signal)

    def on_signal(self, signum, frame) -> None:
        """End the spin (exit 130 for SIGINT, 143 for SIGTERM), the ROS context still up."""
        self.done = True
        self.exit_code = 128 + signum

    def start(self) -> None:
        """Nothing to wait for: the trial starts at the first odometry."""
        trials = self.runner.trials
        self.get_logger().info(f'trial set {self.path}: {len(trials.manoeuvres)} manoeuvres '
                               f'({", ".join(m.name for m in trials.manoeuvres)}), '
                               f'{self.runner.mode}')

    def on_odom(self, msg: Odometry) -> None:
        """Answer one sample: its command, stamped like it, and the phases that started."""
        ns = from_time(msg.header.stamp)
        odom = TrialOdometry(ns * 1e-9, *state_of(msg))
        cmd, phases = self.runner.on_odometry(_steady(), odom)
        self.send(ns, cmd.tau_u, cmd.tau_r)
        self.answered += 1
        self.publish_phases(phases, ns)  # (each started at this sample)

    def on_tick(self) -> None:
        """Look at the odometry's age: a stale stream ends the trial with zero thrust."""
        out = self.runner.on_tick(_steady())
        if out is not None:
            stamp, cmd, phases = out
            ns = int(round(stamp * 1e9))
            self.send(ns, cmd.tau_u, cmd.tau_r)
            self.publish_phases(phases, ns)

    def send(self, ns: int, tau_u: float, tau_r: float) -> None:
        """Publish one command."""
        self.pub.publish(wrench(ns, float(tau_u), float(tau_r)))
        self.runner.sent(tau_u, tau_r)

    def publish_phases(self, phases, ns: int) -> None:
        """Publish each phase that started at ns [ns], and log the trial's end."""
        for p in phases:
            self.pub_phase.publish(phase_message(p, ns))
            if p.manoeuvre < 0:
                log = self.get_logger().warning if p.phase == ABORTED else \
                    self.get_logger().info
                log(f'trial {p.phase} at t = {p.stamp:.2f} s: {p.reason}')

    def safe_stop(self) -> None:
        """Send zero thrust on the way out (while the ROS context is up)."""
        stamp = self.runner.exit_stamp(_steady())
        if stamp is None:
            said = 'the last command was zero already'
        elif self.context.ok():
            self.send(int(round(stamp * 1e9)), 0.0, 0.0)
            said = 'zero thrust sent'
        else:
            said = 'the ROS context was already down: no zero thrust could be sent'
        self.get_logger().info(f'stopped; {said}; {self.answered} odometry samples answered')

    def finish(self) -> None:
        """Nothing to flush (the node runs until it is stopped)."""


def main(args=None) -> int:
    """Run the trial node."""
    code = own_arguments(args, 'ship_trials', 'trial_node', __file__, __doc__.splitlines()[0],
                         required='-p trial_set:=FILE ')
    return run_node(TrialNode, args) if code is None else code


if __name__ == '__main__':
    sys.exit(main(sys.argv))
