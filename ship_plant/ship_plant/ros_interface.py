"""The ROS side of the vessel boundary: topics, QoS, message conversions, parameters, start-up.

Every node of the SIL (plant, planner, controller, recorder, vessel drivers) takes its topic
names, QoS profiles and message conversions from here, so that each convention exists once.
The numeric cores never import this module.

Topics (relative names, resolved in the run's namespace, ``/ship`` by default):

============================  ================================  ==========  ==================
topic                         type                              publisher   subscribers
============================  ================================  ==========  ==================
``odom``                      nav_msgs/msg/Odometry             plant       controller, rec.
``odom/ground_truth``         nav_msgs/msg/Odometry             plant (*)   recorder
``cmd_wrench``                geometry_msgs/msg/WrenchStamped   controller  plant, recorder
``reference``                 ship_interfaces/ReferenceState    planner     controller, rec.
``controller/diagnostics``    ship_interfaces/ControllerDiag..  controller  recorder
``/clock``                    rosgraph_msgs/msg/Clock           plant       every node
``nmea/status``               diagnostic_msgs/DiagnosticArray   NMEA drv.   recorder
``sil/ready``                 std_msgs/msg/String               readers     plant
============================  ================================  ==========  ==================

(*) only when the scenario's odometry is imperfect (noise, dropouts): the true state.

An external vessel (run_sil.py --plant) replaces the plant: its driver publishes ``odom`` on
the wall clock and there is no ``/clock``.

QoS: every data topic is RELIABLE + KEEP_ALL + VOLATILE (:data:`QOS_DATA`). Each sample is a
step of a deterministic run that the controller or the plant depends on and the recorder
must store: RELIABLE so none is dropped, KEEP_ALL so a slow reader (the recorder) applies
back-pressure instead of losing samples, VOLATILE because late joiners are excluded by the
start-up gate (:func:`wait_for_subscribers`), not by replaying history. ``/clock`` is published
the same way; its readers that only need the latest time use :data:`QOS_LATEST`.

Start-up: no sample may be sent before both ends of every link have matched. A writer
counting a reader (:func:`wait_for_subscribers`) is not enough: DDS discovery is two one-way
announcements, and a reader may learn of a writer up to one discovery heartbeat (about 3 s
with Fast DDS) after the writer learned of it; a RELIABLE writer then sends to a reader that
drops the data as coming from an unknown writer. So every node that reads the loop's
topics waits until its own readers have matched their writers
(:func:`wait_for_publishers`) and then says so on ``sil/ready`` (:class:`ReadySignal`,
repeated until the plant has started, since the plant's reader of the word may match late
too); the plant publishes sample 0 only when every reader node of the run has
(:class:`ReadyGate`). The planner also waits for the controller's and the recorder's words,
and for their acknowledgement of its first window, before it sends its own.

Messages: the SIL's nodes publish and take their per-step messages as serialized CDR
(ship_plant.cdr): odometry and commands through :class:`OdometryCdr` and :class:`WrenchCdr`,
the bytes rclpy would make from :func:`odometry` and :func:`wrench` (both paths share
:func:`pose_twist` and :func:`state_of_fields`, so each convention is still written once);
/clock through :func:`clock_of` and ship_plant.cdr.encode_clock; the reference and the
diagnostics in ship_planner.ros_messages and ship_controller.ros_messages.

Time: sample k of a run is stamped t_k = k * period, computed in integer nanoseconds
(:func:`stamp_ns`), so stamps match exactly between nodes and a command is matched to its
odometry and reference by stamp, never by arrival order.
"""

import dataclasses
import math
import os
import sys
import time
import typing

from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
import rclpy
from rclpy.clock import Clock as RosClock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from ship_plant import cdr
from ship_plant.config import check_value, ConfigError, Spec, spec_of
from ship_plant.frames import BODY_FRAME, quaternion_from_yaw, WORLD_FRAME, yaw_from_quaternion
from std_msgs.msg import String

TOPIC_ODOM = 'odom'
TOPIC_TRUTH = 'odom/ground_truth'
TOPIC_COMMAND = 'cmd_wrench'
TOPIC_REFERENCE = 'reference'
TOPIC_DIAGNOSTICS = 'controller/diagnostics'
TOPIC_CLOCK = '/clock'
TOPIC_NMEA_STATUS = 'nmea/status'
TOPIC_READY = 'sil/ready'

QOS_DATA = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
QOS_LATEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)

#: The start-up handshake: kept for late readers (one sample per writer).
QOS_READY = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)

NS_PER_S = 1_000_000_000


def period_ns(rate_hz: float) -> int:
    """Return the control period in integer nanoseconds; the rate must divide 1 s evenly."""
    ns = NS_PER_S / rate_hz
    if abs(ns - round(ns)) > 1e-6:
        raise ConfigError(f'control_rate: {rate_hz:g} Hz gives a period of {ns:.3f} ns; use a '
                          f'rate whose period is a whole number of nanoseconds (e.g. 50, 100)')
    return int(round(ns))


def stamp_ns(k: int, period: int) -> int:
    """Return the stamp of sample k in nanoseconds."""
    return k * period


def to_time(ns: int) -> Time:
    """Return a builtin_interfaces/Time for ns nanoseconds."""
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def from_time(t: Time) -> int:
    """Return the nanoseconds of a builtin_interfaces/Time."""
    return t.sec * NS_PER_S + t.nanosec


def pose_twist(x: float, y: float, psi: float, u: float, v: float,
               r: float) -> typing.Tuple[tuple, tuple]:
    """Return the (pose, twist) fields of Odometry for a planar state.

    pose (x, y, z, qx, qy, qz, qw) in odom, twist (linear x, y, z, angular x, y, z) in
    base_link (REP-105).
    """
    return (x, y, 0.0, *quaternion_from_yaw(psi)), (u, v, 0.0, 0.0, 0.0, r)


def state_of_fields(pose: tuple, twist: tuple) -> tuple:
    """Return (x, y, psi, u, v, r) of Odometry fields (pose_twist's layout); psi in (-pi, pi]."""
    return (pose[0], pose[1], yaw_from_quaternion(*pose[3:7]), twist[0], twist[1], twist[5])


def odometry(ns: int, x: float, y: float, psi: float, u: float, v: float, r: float,
             msg: Odometry = None) -> Odometry:
    """Fill (or make) an Odometry: pose in odom, twist in base_link (REP-105)."""
    msg = msg or Odometry()
    msg.header.stamp = to_time(ns)
    msg.header.frame_id = WORLD_FRAME
    msg.child_frame_id = BODY_FRAME
    pose, twist = pose_twist(x, y, psi, u, v, r)
    p = msg.pose.pose
    p.position.x, p.position.y, p.position.z = pose[:3]
    o = p.orientation
    o.x, o.y, o.z, o.w = pose[3:]
    t = msg.twist.twist
    t.linear.x, t.linear.y, t.linear.z = twist[:3]
    t.angular.x, t.angular.y, t.angular.z = twist[3:]
    return msg


def state_of(msg: Odometry) -> tuple:
    """Return (x, y, psi, u, v, r) of an Odometry; psi in (-pi, pi]."""
    p, o, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    return state_of_fields((p.x, p.y, p.z, o.x, o.y, o.z, o.w),
                           (t.linear.x, t.linear.y, t.linear.z,
                            t.angular.x, t.angular.y, t.angular.z))


def wrench(ns: int, tau_u: float, tau_r: float, msg: WrenchStamped = None) -> WrenchStamped:
    """Fill (or make) the surge/yaw command: force.x = tau_u [N], torque.z = tau_r [N m]."""
    msg = msg or WrenchStamped()
    msg.header.stamp = to_time(ns)
    msg.header.frame_id = BODY_FRAME
    msg.wrench.force.x = tau_u
    msg.wrench.torque.z = tau_r
    return msg


def command_of(msg: WrenchStamped) -> tuple:
    """Return (tau_u, tau_r) of a command; the other wrench components must be zero."""
    return msg.wrench.force.x, msg.wrench.torque.z


_ZERO_COVARIANCE = (0.0,) * 36


def decode_or_deserialize(layout: cdr.StampedLayout, raw: bytes, of_fields, msg_type, of_msg):
    """Return (stamp ns, value) of a received payload of layout (ship_plant.cdr).

    value is of_fields(ns, primitives) for plain little-endian CDR, and of_msg(message) for
    any other representation, through rclpy's deserializer: of_msg is the message-object
    conversion of the same convention. ValueError for a payload that cannot be read.
    """
    got = layout.decode(raw)
    if got is not None:
        return got[0], of_fields(*got)
    msg = deserialize(raw, msg_type)
    return from_time(msg.header.stamp), of_msg(msg)


def deserialize(raw: bytes, msg_type):
    """Return rclpy's message of a payload; ValueError if it cannot be read."""
    from rclpy.serialization import deserialize_message
    try:
        return deserialize_message(raw, msg_type)
    except Exception as exc:  # noqa: B902 - rclpy raises its own error types here
        raise ValueError(f'cannot deserialize {msg_type.__name__}: {exc}') from None


class OdometryCdr:
    """Odometry as serialized CDR (ship_plant.cdr): the bytes rclpy makes of odometry()."""

    def __init__(self):
        self.encoder = cdr.ODOMETRY.encoder(WORLD_FRAME, BODY_FRAME)

    def encode(self, ns: int, x: float, y: float, psi: float, u: float, v: float,
               r: float) -> bytes:
        """Return the CDR of odometry(ns, x, y, psi, u, v, r)."""
        pose, twist = pose_twist(x, y, psi, u, v, r)
        return self.encoder.encode(ns, *pose, *_ZERO_COVARIANCE, *twist, *_ZERO_COVARIANCE)

    @staticmethod
    def decode(raw: bytes) -> typing.Tuple[int, tuple]:
        """Return (stamp ns, (x, y, psi, u, v, r)) of received odometry; ValueError if broken."""
        return decode_or_deserialize(cdr.ODOMETRY, raw, _state_of_primitives, Odometry,
                                     state_of)


def _state_of_primitives(ns: int, f: tuple) -> tuple:
    return state_of_fields(f[0:7], f[43:49])  # pose and twist, past the pose covariance


class WrenchCdr:
    """The surge/yaw command as serialized CDR: the bytes rclpy makes of wrench()."""

    def __init__(self):
        self.encoder = cdr.WRENCH.encoder(BODY_FRAME)

    def encode(self, ns: int, tau_u: float, tau_r: float) -> bytes:
        """Return the CDR of wrench(ns, tau_u, tau_r)."""
        return self.encoder.encode(ns, tau_u, 0.0, 0.0, 0.0, 0.0, tau_r)

    @staticmethod
    def decode(raw: bytes) -> typing.Tuple[int, tuple]:
        """Return (stamp ns, (tau_u, tau_r)) of a received command; ValueError if broken."""
        return decode_or_deserialize(cdr.WRENCH, raw, _command_of_primitives, WrenchStamped,
                                     command_of)


def _command_of_primitives(ns: int, f: tuple) -> tuple:
    return f[0], f[5]  # force.x, torque.z


def clock_of(raw: bytes) -> int:
    """Return the nanoseconds of a received /clock payload; ValueError if broken."""
    ns = cdr.decode_clock(raw)
    if ns is not None:
        return ns
    from rosgraph_msgs.msg import Clock
    return from_time(deserialize(raw, Clock).clock)


def all_finite(values) -> bool:
    """Tell whether every value is a finite number."""
    return all(math.isfinite(v) for v in values)


# Bounds beyond which an input is absurd for a surface ship and is refused like a NaN.
MAX_POSITION = 1e7  # [m] from the odom origin
MAX_SPEED = 100.0  # [m/s] surge or sway
MAX_YAW_RATE = 100.0  # [rad/s]
MAX_EFFORT = 1e9  # [N] or [N m]


def plausible_state(x, y, psi, u, v, r) -> bool:
    """Tell whether an odometry state is finite and physically possible."""
    return (all_finite((x, y, psi, u, v, r)) and abs(x) <= MAX_POSITION
            and abs(y) <= MAX_POSITION and abs(u) <= MAX_SPEED and abs(v) <= MAX_SPEED
            and abs(r) <= MAX_YAW_RATE)


def plausible_reference(ref) -> bool:
    """Tell whether a reference sample (x, y, psi, u, v, r, accelerations, tau) is sane."""
    return (all_finite(ref) and plausible_state(ref.x, ref.y, ref.psi, ref.u, ref.v, ref.r)
            and abs(ref.tau_u) <= MAX_EFFORT and abs(ref.tau_r) <= MAX_EFFORT)


def plausible_command(tau_u: float, tau_r: float) -> bool:
    """Tell whether a command is finite and below MAX_EFFORT."""
    return all_finite((tau_u, tau_r)) and abs(tau_u) <= MAX_EFFORT and abs(tau_r) <= MAX_EFFORT


# ---- Parameters -------------------------------------------------------------------------

def _descriptor(name: str, tp, spec) -> ParameterDescriptor:
    doc = spec.doc + (f' [{spec.unit}]' if spec.unit else '')
    d = ParameterDescriptor(name=name, description=doc, read_only=True,
                            additional_constraints=spec.describe())
    lo = spec.ge if spec.ge is not None else spec.gt
    hi = spec.le if spec.le is not None else spec.lt
    if tp is float and lo is not None and hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi))]
    elif tp is int and lo is not None and hi is not None:
        d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    return d


def declare_record(node, prefix: str, record) -> None:
    """Declare one read-only, typed ROS parameter per leaf field of record, default = record.

    Nested records become dotted names (``model.m11``, ``disturbance.current.speed``);
    descriptions, units and ranges come from the fields' Spec.
    """
    hints = typing.get_type_hints(type(record))
    for f in dataclasses.fields(record):
        value = getattr(record, f.name)
        if dataclasses.is_dataclass(value):
            declare_record(node, f'{prefix}{f.name}.', value)
        else:
            name = prefix + f.name
            node.declare_parameter(name, value, _descriptor(name, hints[f.name], spec_of(f)))


def read_record(node, prefix: str, record) -> dict:
    """Return the declared parameters under prefix as the nested dict of record's shape."""
    data = {}
    for f in dataclasses.fields(record):
        value = getattr(record, f.name)
        if dataclasses.is_dataclass(value):
            data[f.name] = read_record(node, f'{prefix}{f.name}.', value)
        else:
            data[f.name] = node.get_parameter(prefix + f.name).value
    return data


def parameter_overrides(prefix: str, record) -> dict:
    """Return {dotted name: value} for every leaf of record (what a params file sets).

    A path record also gives ``<prefix>kind``.
    """
    out = {}
    if hasattr(record, 'kind'):
        out[prefix + 'kind'] = record.kind
    for f in dataclasses.fields(record):
        value = getattr(record, f.name)
        if dataclasses.is_dataclass(value):
            out.update(parameter_overrides(f'{prefix}{f.name}.', value))
        else:
            out[prefix + f.name] = value
    return out


def declare_simple(node, name: str, default, doc: str, unit: str = '', **bounds):
    """Declare one read-only typed parameter and return its validated value."""
    spec = Spec(doc=doc, unit=unit, **bounds)
    value = node.declare_parameter(name, default, _descriptor(name, type(default), spec)).value
    return check_value(name, type(default), value, spec)


# ---- Start-up and shut-down -------------------------------------------------------------

def wait_for_subscribers(node, gates, timeout: float = 30.0) -> None:
    """Block until each (publisher, count) of gates has at least count matched subscribers.

    A RELIABLE writer delivers every sample to a reader it has matched; a reader matched
    later misses what came before. So no node publishes its first sample before its
    publishers have matched every subscriber of the run. This waits on wall time (start-up
    only; nothing is published meanwhile) without spinning, so no callback runs before.
    """
    deadline = time.monotonic() + timeout
    while True:
        missing = [(pub, n) for pub, n in gates if pub.get_subscription_count() < n]
        if not missing:
            return
        if time.monotonic() > deadline:
            pub, n = missing[0]
            raise TimeoutError(f'{pub.topic_name}: {pub.get_subscription_count()} of {n} '
                               f'subscribers matched within {timeout:g} s')
        time.sleep(0.002)


def wait_for_publishers(subscription, count: int, timeout: float = 30.0) -> None:
    """Block until subscription has matched at least count publishers (wall time, start-up)."""
    deadline = time.monotonic() + timeout
    while subscription.get_publisher_count() < count:
        if time.monotonic() > deadline:
            raise TimeoutError(f'{subscription.topic_name}: {subscription.get_publisher_count()} '
                               f'of {count} publishers matched within {timeout:g} s')
        time.sleep(0.002)


class ReadySignal:
    """A reader node's half of the start-up handshake (see the module documentation).

    Made in the node's constructor, with its other endpoints (an endpoint created later is
    announced to the other processes only with the next discovery heartbeat). The word is
    repeated every ``repeat`` seconds of steady time until the node sees that the plant has
    started (:meth:`stop`, at its first /clock or odometry): the plant's reader may not have
    matched this writer yet when the word is first sent, and measured here, even
    TRANSIENT_LOCAL did not always deliver such a sample (in about 1 run in 6, none came
    within 20 s).
    """

    def __init__(self, node, repeat: float = 0.1):
        self.node = node
        self.msg = String(data=node.get_name())
        self.pub = node.create_publisher(String, TOPIC_READY, QOS_READY)
        self.repeat = repeat
        self.timer = None
        self.sent = False

    def send(self) -> None:
        """Say that every reader of this node has matched its writers; repeat until stop()."""
        if self.sent:
            return
        self.pub.publish(self.msg)
        self.sent = True
        self.node.get_logger().info(f'start-up: readers matched; said so on '
                                    f'{self.pub.topic_name}')
        self.timer = self.node.create_timer(self.repeat, lambda: self.pub.publish(self.msg),
                                            clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def stop(self) -> None:
        """Stop repeating the word (the plant has started)."""
        if self.timer is not None:
            self.timer.cancel()
            self.node.destroy_timer(self.timer)
            self.timer = None


class ReadyGate:
    """The waiting half of the handshake: hears ``sil/ready`` from the named nodes.

    Used by the plant (before sample 0), the planner (before its first window) and
    resim_controller.py (before it drives the controller).
    """

    def __init__(self, node, names, timeout: float = 30.0):
        self.expected = set(names)
        self.timeout = timeout
        self.heard = set()
        self.sub = node.create_subscription(String, TOPIC_READY,
                                            lambda m: self.heard.add(m.data), QOS_READY)

    @classmethod
    def declare(cls, node, what: str) -> 'ReadyGate':
        """Declare the node's ``ready_nodes`` and ``startup_timeout``; return their gate.

        what: what waits for the named nodes (for the parameter's description).
        """
        names = declare_simple(node, 'ready_nodes', '', f'comma-separated names of the reader '
                               f'nodes whose word on sil/ready (their readers have matched) '
                               f'{what} waits for; empty: none')
        timeout = declare_simple(node, 'startup_timeout', 20.0, 'how long the start-up gates '
                                 'may take', 's', gt=0.0)
        return cls(node, [n.strip() for n in names.split(',') if n.strip()], timeout)

    def missing(self) -> list:
        """Return the names of the expected nodes not heard yet, sorted."""
        return sorted(self.expected - self.heard)

    def wait(self, executor) -> float:
        """Spin executor until every expected node has said it is ready; return the wait [s].

        Called from start(), before the first sample: the only callbacks that can run are
        this gate's (nothing else has been sent to the node yet).
        """
        start = time.monotonic()
        deadline = start + self.timeout
        while self.missing():
            if time.monotonic() > deadline:
                raise TimeoutError(f'{self.sub.topic_name}: no word from '
                                   f'{", ".join(self.missing())} within {self.timeout:g} s (not '
                                   f'running, or its subscriptions have not matched their '
                                   f'publishers; {self.sub.get_publisher_count()} writers of '
                                   f'{self.sub.topic_name} matched, heard from '
                                   f'{", ".join(sorted(self.heard)) or "none"})')
            executor.spin_once(timeout_sec=0.01)
        return time.monotonic() - start


def finish_publishers(publishers, timeout: float = 10.0) -> bool:
    """Wait until every subscriber has acknowledged every sample of the publishers."""
    ok = True
    for pub in publishers:
        ok = pub.wait_for_all_acked(rclpy.duration.Duration(seconds=timeout)) and ok
    return ok


#: Executors a node can be spun with; ``SHIP_SIL_EXECUTOR`` chooses (run_sil.py --executor).
EXECUTORS = ('events', 'single')


def make_executor():
    """Return the executor named by SHIP_SIL_EXECUTOR (default: events).

    rclpy's EventsExecutor (experimental in Jazzy) dispatches from C++ and halved the time
    per lockstep step here (1.17 vs 2.20 ms, paper scenario); SingleThreadedExecutor is
    the conservative fallback. Node logic does not depend on which one runs it.
    """
    name = os.environ.get('SHIP_SIL_EXECUTOR', 'events')
    if name == 'single':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor()
    if name != 'events':
        raise ConfigError(f'SHIP_SIL_EXECUTOR: must be one of {", ".join(EXECUTORS)}, '
                          f'got {name!r}')
    from rclpy.experimental import EventsExecutor
    return EventsExecutor()


class Timing:
    """Wall-clock samples for reports (latency, period jitter); never used for control."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.samples = []

    def add(self, seconds: float) -> None:
        """Record one sample (if enabled)."""
        if self.enabled:
            self.samples.append(seconds)

    def report(self, node, what: str) -> None:
        """Log 'timing <what> {n, p50_us, p99_us, max_us}' as one JSON line."""
        if not self.enabled or not self.samples:
            return
        import json
        s = sorted(self.samples)

        def pct(q):
            return round(s[min(len(s) - 1, int(q * len(s)))] * 1e6, 1)

        node.get_logger().info(f'timing {what} ' + json.dumps(
            {'n': len(s), 'p50_us': pct(0.5), 'p99_us': pct(0.99), 'max_us': pct(1.0)}))


#: How often a spinning loop looks at its nodes' ``done`` flags [s of wall time]. In between,
#: the executor dispatches every callback without coming back to Python: against one
#: spin_once() per callback that made an in-process lockstep step 238-300 us (median 263)
#: instead of 281-291 us (median 284), in 4 alternating pairs of 200 s runs. A loop so ends
#: at most this much later than its last step (shut-down, not stepping).
DONE_POLL = 0.05


def spin_until_done(executor, nodes, between=None) -> None:
    """Spin until every node's ``done`` is true; call between() at every look (if given)."""
    from rclpy.task import Future
    never = Future()
    while not all(n.done for n in nodes):
        executor.spin_until_future_complete(never, timeout_sec=DONE_POLL)
        if between is not None:
            between()


def run_node(factory, args=None) -> int:
    """Run a SIL node until it is done: the common main() of every node.

    factory() builds the node (declaring and validating its parameters); its ``start()`` is
    called once (start-up gate, first samples), then the node is spun until its ``done`` is
    true, then ``finish()`` waits for its last samples to be acknowledged. A node with a
    ``safe_stop()`` (a vessel driver) has it called on every way out. Exit codes: 0 when
    done, 2 for a bad parameter (one line on stderr), 1 for a start-up timeout or a failed
    run, 130 on Ctrl-C or an external shutdown.
    """
    from rclpy.executors import ExternalShutdownException
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        executor = make_executor()
        executor.add_node(node)
        node.start()
        profile_dir = os.environ.get('SHIP_SIL_PROFILE')
        if profile_dir:  # measurement aid: cProfile of the spin loop, one file per node
            import cProfile
            prof = cProfile.Profile()
            prof.enable()
        spin_until_done(executor, (node,))
        if profile_dir:
            prof.disable()
            prof.dump_stats(os.path.join(profile_dir, f'{node.get_name()}.prof'))
        node.finish()
        return node.exit_code
    except ConfigError as exc:
        name = node.get_name() if node is not None else 'node'
        print(f'{name}: bad parameter: {exc}', file=sys.stderr)
        return 2
    except TimeoutError as exc:
        node.get_logger().error(f'start-up failed: {exc}')
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return 130
    finally:
        if node is not None:
            if hasattr(node, 'safe_stop'):  # a vessel driver: zero thrust, whatever happened
                node.safe_stop()
            node.destroy_node()
        rclpy.try_shutdown()
