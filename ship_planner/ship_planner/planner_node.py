"""Planner node: publishes the reference state and feedforward, ahead of the loop.

Publishes ``reference`` (ship_interfaces/ReferenceState), one sample per control step, stamped
t_k = k * period. The reference does not depend on the ship, so the planner runs up to
``lookahead`` steps ahead of ``/clock``: the controller finds reference k waiting when
odometry k arrives, and the planner stays off the lockstep critical path. It stops after the
last step of ``duration``.

Start-up (lockstep and realtime): once its /clock reader has matched the plant, every reader
of the reference (the controller, the recorder) has answered its probe (it has matched the
planner's writer) and the reader nodes of ``ready_nodes`` (the recorder) have said on
``sil/ready`` that their readers have matched their writers, the planner publishes its first
window, waits until every reader has acknowledged it, and only then says so itself; the plant
sends sample 0 only when every reader node has (see ship_ros_common.startup). So reference 0 is
in the controller before odometry 0 exists, in realtime as in lockstep. Nothing else moves
the planner on: with both ends of every link matched before the first sample, a
RELIABLE, KEEP_ALL /clock loses nothing, and the planner needs no wall-clock liveness check
of its own.

On a route (path kinds ``waypoints`` and ``survey``) the planner also publishes the mission's
progress on ``planner/status`` (diagnostic_msgs/DiagnosticArray): the reference's active leg
and its distances to go along the route (the reference's progress, not the ship's: what the
ship reached is the analysis's), at the stamp of every reference sample that starts a second
of the run and of the last one (values in docs/missions.md).

In ``external`` mode (a real or emulated vessel, no /clock, the node clock is the wall clock)
the reference starts when the vessel does: the planner waits up to ``odom_timeout`` for the
first odometry, takes that moment as t_0, stamps sample k with t_0 + k * period, and a timer
on the node clock keeps ``lookahead`` samples published ahead of now.
"""

import sys

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry, Path
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from ship_core.config import ConfigError, from_dict
from ship_core.frames import quaternion_from_yaw, WORLD_FRAME
from ship_core.model import ShipParams
from ship_interfaces.msg import ReferenceState
from ship_planner.paths import path_from_dict, PATHS, REQUIRED, Sinusoid
from ship_planner.planner import (check_duration, check_turns, Planner, PlannerError,
                                  ReferenceInitial, sample_path)
from ship_ros_common.cdr import encode_diagnostic_array, encode_path
from ship_ros_common.conversions import clock_of
from ship_ros_common.parameters import declare_record, declare_simple, read_record
from ship_ros_common.reference_messages import ReferenceCdr
from ship_ros_common.runner import run_node
from ship_ros_common.stamps import period_ns, stamp_ns
from ship_ros_common.startup import (finish_publishers, PeerProbe, ReadyGate, ReadySignal,
                                     wait_for_publishers, wait_for_subscribers)
from ship_ros_common.topics import (QOS_DATA, QOS_LATCHED, QOS_LATEST, TOPIC_CLOCK,
                                    TOPIC_ODOM, TOPIC_PLANNER_STATUS, TOPIC_REFERENCE,
                                    TOPIC_REFERENCE_PATH)
from ship_ros_common.usage import own_arguments


class PlannerNode(Node):
    """Steps the regular-formulation planner and publishes its samples."""

    def __init__(self):
        super().__init__('planner')
        rate = declare_simple(self, 'control_rate', 50.0, 'reference rate', 'Hz', gt=0.0,
                              le=1000.0)
        duration = declare_simple(self, 'duration', 450.0, 'duration of the reference', 's',
                                  gt=0.0)
        substeps = declare_simple(self, 'substeps', 1, 'RK4 steps per control period',
                                  ge=1, le=1000)
        self.lookahead = declare_simple(self, 'lookahead', 50, 'steps published ahead of '
                                        '/clock', ge=1, le=100000)
        self.gate = declare_simple(self, 'reference_subscribers', 1, 'subscribers of '
                                   'reference to wait for before the first sample', ge=0)
        self.mode = declare_simple(self, 'mode', 'lockstep', 'lockstep or realtime (follow '
                                   '/clock), external (start at the first odometry, follow '
                                   'the node clock)',
                                   choices=('lockstep', 'realtime', 'external'))
        self.odom_timeout = declare_simple(self, 'odom_timeout', 30.0, 'external: how long to '
                                           'wait for the first odometry', 's', gt=0.0)
        kind = declare_simple(self, 'path.kind', Sinusoid.kind, 'kind of path',
                              choices=tuple(PATHS))
        declare_record(self, 'model.', ShipParams())
        given = getattr(self, '_parameter_overrides', {})  # what the parameters file sets
        for key, example in REQUIRED.get(kind, {}).items():
            if f'path.{key}' not in given:
                raise ConfigError(f'path.{key}: a {kind} path needs it; set it in the '
                                  f'parameters file, e.g. {example} (as one flat list)')
        declare_record(self, 'path.', PATHS[kind]())
        declare_record(self, 'reference_initial.', ReferenceInitial())
        model = from_dict(ShipParams, read_record(self, 'model.', ShipParams()), 'model.')
        path = path_from_dict({'kind': kind, **read_record(self, 'path.', PATHS[kind]())})
        init = from_dict(ReferenceInitial, read_record(self, 'reference_initial.',
                                                       ReferenceInitial()),
                         'reference_initial.')
        self.period_ns = period_ns(rate)
        self.steps = int(round(duration * rate))
        self.planner = Planner(model, path, 1.0 / rate, substeps, init=init)
        check_turns(path, 1.0 / rate)
        check_duration(path, duration)
        self.path_spacing = declare_simple(self, 'path_spacing', 0.5, 'time between the poses '
                                           'of reference_path (published once per run)', 's',
                                           gt=0.0)
        self.path, self.duration = path, duration
        self.pub = self.create_publisher(ReferenceState, TOPIC_REFERENCE, QOS_DATA)
        self.pub_path = self.create_publisher(Path, TOPIC_REFERENCE_PATH, QOS_LATCHED)
        self.status_gate = declare_simple(self, 'status_subscribers', 0, 'subscribers of '
                                          'planner/status (routes only) to wait for before the '
                                          'first sample', ge=0)
        self.route = getattr(path, 'route', None)
        self.pub_status = None
        if self.route is not None:
            self.pub_status = self.create_publisher(DiagnosticArray, TOPIC_PLANNER_STATUS,
                                                    QOS_DATA)
        self.status_every = max(1, int(round(rate)))  # one progress report per second
        self.statuses = 0
        if self.mode != 'external':
            self.sub_clock = self.create_subscription(Clock, TOPIC_CLOCK, self.on_clock,
                                                      QOS_LATEST, raw=True)
            self.ready = ReadySignal(self)
            self.readers = ReadyGate.declare(self, 'the first window')
        self.t0_ns = 0  # stamp of sample 0
        self.ref_cdr = ReferenceCdr()  # published as serialized CDR (ship_ros_common.cdr)
        # With a plant (lockstep, realtime) the planner stays until the plant has started (its
        # first /clock): a run shorter than the first window would otherwise be published
        # whole, and the planner gone, before the plant's readers of its word and its /clock
        # subscription had matched.
        self.plant_started = self.mode == 'external'
        # The newest /clock taken while start() was still waiting (a plant of another project
        # does not wait for this planner's word): the window it asks for goes out only once
        # every reader has matched, so that the recorder misses no reference.
        self.started = False
        self.early_clock = None
        self.done = False
        self.exit_code = 0

    def start(self) -> None:
        """Wait for the run's subscribers; with a plant, send the first window, then say ready.

        With a simulated plant (lockstep, realtime) see Start-up above. External mode: the
        reference starts at the vessel's first odometry.
        """
        gates = [(self.pub, self.gate)]
        if self.pub_status:
            gates.append((self.pub_status, self.status_gate))
        wait_for_subscribers(self, gates)
        if self.mode == 'external':
            self.wait_for_vessel()
            self.publish_path()
            self.create_timer(self.planner.period / 2, self.on_timer)
            self.publish_until(self.lookahead)
        else:
            wait_for_publishers(self.sub_clock, 1)
            PeerProbe(self, [g[0] for g in gates]).wait(self.executor, self.readers.timeout)
            self.readers.wait(self.executor)
            self.publish_path()
            self.publish_until(self.lookahead)
            if not finish_publishers((self.pub,), timeout=self.readers.timeout):
                raise TimeoutError(f'{self.pub.topic_name}: the first window was not '
                                   f'acknowledged within {self.readers.timeout:g} s')
            self.ready.send()
            self.started = True
            if self.early_clock is not None:
                self.publish_until(self.early_clock // self.period_ns + 1 + self.lookahead)

    def publish_path(self) -> None:
        """Publish the whole path of the run once on reference_path (latched), stamped t_0.

        Pose i is stamped t_0 + t_i; its orientation is the direction of travel
        (ship_planner.planner.sample_path).
        """
        poses = [(self.t0_ns + int(round(t * 1e9)), x, y, 0.0, *quaternion_from_yaw(course))
                 for t, x, y, course in sample_path(self.path, self.duration,
                                                    self.path_spacing)]
        self.pub_path.publish(encode_path(self.t0_ns, WORLD_FRAME, poses))

    def wait_for_vessel(self) -> None:
        """External mode: block until the first odometry; it starts the reference."""
        from rclpy.wait_for_message import wait_for_message
        topic = self.resolve_topic_name(TOPIC_ODOM)
        ok, _ = wait_for_message(Odometry, self, TOPIC_ODOM, qos_profile=QOS_DATA,
                                 time_to_wait=self.odom_timeout)
        if not ok:
            raise TimeoutError(f'no odometry on {topic} within {self.odom_timeout:g} s: is the '
                               f'vessel driver running, in this ROS domain and namespace?')
        self.t0_ns = self.get_clock().now().nanoseconds
        self.get_logger().info(f'odometry on {topic}: the reference starts now')

    def on_timer(self) -> None:
        now = self.get_clock().now().nanoseconds - self.t0_ns
        self.publish_until(now // self.period_ns + 1 + self.lookahead)

    def publish_until(self, k_end: int) -> None:
        """Publish every sample k < min(k_end, steps) not yet published.

        A reference that cannot be continued (PlannerError: singular, overflowed, not
        plausible) ends the run: one line naming it, nothing more published, exit 1.
        """
        if self.exit_code:
            return  # the reference ended early
        k_end = min(k_end, self.steps)
        pl = self.planner
        try:
            while pl.k < k_end:
                k, ref = pl.k, pl.reference()
                pl.advance()  # first: sample k goes out only if the reference goes on
                ns = self.t0_ns + stamp_ns(k, self.period_ns)
                self.pub.publish(self.ref_cdr.encode(ref, k, ns))
                if self.pub_status and (k % self.status_every == 0 or k == self.steps - 1):
                    self.publish_progress(ref.t, ns)
        except PlannerError as exc:
            self.exit_code = 1
            self.done = True
            self.get_logger().error(f'{exc}; ending the run after {pl.k} references')
            return
        self.done = pl.k >= self.steps and self.plant_started

    def publish_progress(self, t: float, ns: int) -> None:
        """Publish where the route's reference is at t on planner/status, stamped ns."""
        p = self.route.progress(t)
        if p.legs_completed >= p.legs:
            message = f'reference: route finished, {p.legs} of {p.legs} legs'
        else:
            message = (f'reference: leg {p.leg} of {p.legs} ({self.route.names.ends(p.leg - 1)}): '
                       f'{p.leg_to_go:.1f} m to its end, {p.route_to_go:.1f} m to the last '
                       f'waypoint')
        values = [('progress_of', 'reference'), ('leg', str(p.leg)), ('legs', str(p.legs)),
                  ('legs_completed', str(p.legs_completed)),
                  ('leg_to_go_m', f'{p.leg_to_go:.3f}'),
                  ('route_to_go_m', f'{p.route_to_go:.3f}'),
                  ('travelled_m', f'{p.travelled:.3f}')]
        status = (0, f'{self.get_fully_qualified_name()}: mission', message, 'route', values)
        self.pub_status.publish(encode_diagnostic_array(ns, '', [status]))
        self.statuses += 1

    def on_clock(self, raw: bytes) -> None:
        self.ready.stop()
        self.plant_started = True
        try:
            ns = clock_of(raw)
        except ValueError as exc:
            self.get_logger().error(f'ignored a /clock sample: {exc}', throttle_duration_sec=1.0)
            return
        if not self.started:
            self.early_clock = ns
            return
        self.publish_until(ns // self.period_ns + 1 + self.lookahead)

    def finish(self) -> None:
        """Wait until the controller and recorder have every sample."""
        pubs = (self.pub, self.pub_path) + ((self.pub_status,) if self.pub_status else ())
        finish_publishers(pubs, timeout=60.0)
        status = f' {self.pub_status.topic_name}={self.statuses}' if self.pub_status else ''
        self.get_logger().info(f'published {self.pub.topic_name}={self.planner.k} '
                               f'{self.pub_path.topic_name}=1{status}')


def main(args=None) -> int:
    """Run the planner node."""
    code = own_arguments(args, 'ship_planner', 'planner', __file__, __doc__.splitlines()[0])
    return run_node(PlannerNode, args) if code is None else code


if __name__ == '__main__':
    sys.exit(main(sys.argv))
