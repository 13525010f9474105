"""Recorder node: every topic of the run into a rosbag2/MCAP bag (see ship_sil.bags.mcap_io).

Subscribes to the topics given in ``topics`` (``name|package/msg/Type`` entries) with raw
(serialized) subscriptions, RELIABLE + KEEP_ALL like their publishers, and writes the CDR
bytes as they came. Each message is logged at its sim time: the header stamp for stamped
types and the clock value for /clock (both the first 8 bytes after the CDR header), so a
bag's log times do not depend on scheduling.

From what it records it also makes the run's visual topics, ``travelled_path`` and
``markers`` (ship_sil.live.visuals, parameter ``visuals``), and publishes and records them:
no node of the loop needs another reader for them, and they are the same bytes in every run
of a deterministic scenario. With ``live_address`` set it serves every recorded topic to
Foxglove clients (ship_sil.live.server), throttled to ``live_rate`` messages per second per topic.

It stops on SIGINT or SIGTERM: it first takes every message still queued, then finishes
the MCAP file and writes metadata.yaml. While it runs it prints one JSON line about twice a
second on stdout (sim time, or the time since the first reference when there is no /clock;
messages; position error) for run_sil.py's progress display,
and a final ``{"final": {topic: count}, "first_step": t, "last_message": t}`` line, with
the CLOCK_MONOTONIC times of the loop's first step (the first /clock, or the first message of
a run without /clock) and of the last message (run_sil.py reports bring-up, stepping and
shut-down from them).

With ``check_plant`` (a lockstep plant of another project: docs/plant_interface.md) it
judges the stamps of ``odom`` and ``/clock`` as it records them
(ship_sil.run.plant_check.StampJudge, on the grid of ``control_rate`` and ``duration``) and
puts the first rule the plant broke in every later progress line and the final one, as
``plant_fault``; run_sil.py then ends the run.

With ``until`` (``TOPIC:KEY=VALUE[,VALUE...]``, run_sil.py --until: a recorded
diagnostic_msgs/DiagnosticArray topic) it judges the run's end condition
(ship_sil.run.end_condition.EndCondition) on what it records there: the first message with
a status whose KEY is one of the VALUEs meets it, and ``until_grace`` seconds later (sim
time of /clock; without /clock, the steady clock) the run is due to end. From the moment it
is met every progress line, and the final one, has ``end`` ({"t": its stamp [s], "said":
what met it}); once it is due they have ``"stop": true``, and the line that first says so is
printed at once (run_sil.py then stops the run).
"""

import importlib
import json
import math
import signal
import struct
import sys
import time

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Path
import rclpy
from rclpy.clock import Clock as RosClock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from ship_core.config import ConfigError
from ship_core.frames import WORLD_FRAME
from ship_ros_common.cdr import encode_marker_array, encode_path, TWIST
from ship_ros_common.conversions import decode_or_deserialize, OdometryCdr
from ship_ros_common.parameters import declare_simple
from ship_ros_common.reference_messages import ReferenceCdr
from ship_ros_common.runner import declare_runner_parameters, make_executor
from ship_ros_common.startup import PeerProbe, ReadySignal
from ship_ros_common.topics import (QOS_DATA, QOS_LATCHED, QOS_VIEW, TOPIC_CURRENT,
                                    TOPIC_DIAGNOSTICS, TOPIC_MARKERS, TOPIC_ODOM,
                                    TOPIC_REFERENCE, TOPIC_TRAVELLED_PATH, TOPIC_WIND)
from ship_ros_common.usage import own_arguments

from ship_sil.bags.mcap_io import BagError, BagWriter, disk_full_text, is_disk_full
from ship_sil.bags.mcap_io import qos_dicts, seal
from visualization_msgs.msg import MarkerArray

_STAMP = struct.Struct('<iI')  # builtin_interfaces/Time after the 4-byte CDR (LE) header


def message_class(type_name: str):
    """Return the Python class of 'package/msg/Type'."""
    pkg, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def _kind(topic: str, type_name: str):
    """Return what the progress or the visual topics read a topic as (None: nothing)."""
    if type_name == 'rosgraph_msgs/msg/Clock':
        return 'clock'
    for kind, name in (('diagnostics', TOPIC_DIAGNOSTICS), ('reference', TOPIC_REFERENCE),
                       ('odom', TOPIC_ODOM), ('current', TOPIC_CURRENT),
                       ('wind', TOPIC_WIND)):
        if topic.endswith('/' + name):
            return kind
    return None


def _reference_pose(raw: bytes) -> tuple:
    """Return (x, y, psi) of a reference payload (ValueError if it cannot be read)."""
    _, _, ref = ReferenceCdr.decode(raw)
    return ref.x, ref.y, ref.psi


def _velocity_of_fields(ns: int, f: tuple) -> tuple:
    return f[0], f[1]  # TwistStamped: linear x, y


def _velocity_of_msg(msg) -> tuple:
    return msg.twist.linear.x, msg.twist.linear.y


class RecorderNode(Node):
    """Writes every message of the configured topics to a bag."""

    def __init__(self):
        super().__init__('recorder')
        from rcl_interfaces.msg import ParameterDescriptor
        from rclpy.parameter import Parameter
        self.declare_parameter('topics', Parameter.Type.STRING_ARRAY, ParameterDescriptor(
            name='topics', read_only=True, description='topics to record, each as '
            "'name|package/msg/Type', or 'name|package/msg/Type|optional' for a topic whose "
            "publisher is not waited for, or '...|latched' for a transient-local topic "
            "(relative names resolve in the node's namespace)"))
        topics = self.get_parameter('topics').value
        output = declare_simple(self, 'output', '', 'bag directory to create (required)')
        if not output:
            raise ConfigError('output: no bag directory given; add -p output:=DIR')
        self.custom = json.loads(declare_simple(self, 'custom_data', '{}', 'JSON object '
                                                'stored in the bag (scenario, revision, ...)'))
        self.writer = BagWriter(output, self.custom)
        # With a simulated plant, sample 0 waits until this recorder's readers have matched
        # their writers (ship_ros_common.startup), so it misses nothing.
        self.ready = ReadySignal(self) if declare_simple(
            self, 'announce_ready', False, 'say on sil/ready when every subscription has '
            'matched its publisher and each publishing node has answered the probe (see '
            'check_ready)') else None
        self.entries = []  # see below
        self.diag_raw = None
        self.clock_ns = None
        self.origin_ns = None  # stamp of the first reference: t = 0 of a run without /clock
        self.diag_ns = 0
        self.required = []  # per entry: wait for its publisher before the ready word
        self.probe = None
        for entry in topics:
            name, _, type_name = entry.partition('|')
            type_name, _, flag = type_name.partition('|')
            if flag not in ('', 'optional', 'latched'):
                raise ConfigError(f'topics: {entry!r}: the third field may only be optional '
                                  f'or latched')
            self.required.append(flag != 'optional')
            cls = message_class(type_name)
            i = len(self.entries)
            sub = self.create_subscription(cls, name, lambda data, i=i: self.on_message(i, data),
                                           QOS_LATCHED if flag == 'latched' else QOS_DATA,
                                           raw=True)
            # [subscription, type, channel id, count, kind, stamp of the newest message,
            #  live channel key, latched]
            self.entries.append([sub, type_name, None, 0, _kind(sub.topic_name, type_name),
                                 None, None, flag == 'latched'])
        self.total = 0
        # Wall times of the loop's first step (the first /clock; the first message of a run
        # without /clock) and of the last message: the reported stepping time, nothing else.
        self.first_wall = self.last_wall = None
        self.has_clock = any(e[4] == 'clock' for e in self.entries)
        self.judge = None
        if declare_simple(self, 'check_plant', False, "judge the plant's odom and /clock "
                          'stamps (a plant of another project)'):
            from ship_ros_common.stamps import period_ns
            from ship_sil.run.plant_check import StampJudge
            rate = declare_simple(self, 'control_rate', 50.0, "check_plant: the grid's rate",
                                  'Hz', gt=0.0, le=1000.0)
            duration = declare_simple(self, 'duration', 450.0, "check_plant: the run's "
                                      'duration', 's', gt=0.0)
            self.judge = StampJudge(period_ns(rate), int(round(duration * rate)))
        self.track = self.own = None
        if declare_simple(self, 'visuals', True, 'make, publish and record travelled_path '
                          'and markers from the recorded odometry, reference and environment'):
            self._start_visuals()
        self.end = None
        self.end_entry = None  # the index of the entry the end condition reads
        self.stop_said = False
        until = declare_simple(self, 'until', '', 'end condition: TOPIC:KEY=VALUE[,VALUE...], '
                               'a recorded DiagnosticArray topic (empty: none)')
        grace = declare_simple(self, 'until_grace', 2.0, 'how long the run goes on after the '
                               'end condition was met', 's', ge=0.0)
        if until:
            self._start_end_condition(until, grace)
        self.live = None
        address = declare_simple(self, 'live_address', '', 'serve every recorded topic to '
                                 'Foxglove clients on HOST:PORT (empty: no server)')
        rate = declare_simple(self, 'live_rate', 20.0, 'messages per wall-clock second per '
                              'topic that a Foxglove client gets', 'Hz', gt=0.0, le=1000.0)
        if address:
            self._start_live(address, rate)

    def _start_end_condition(self, text: str, grace: float) -> None:
        from ship_sil.run.end_condition import EndCondition, parse_until
        try:
            until = parse_until(text)
        except ValueError as exc:
            raise ConfigError(f'until: {exc}') from None
        name = self.resolve_topic_name(until.topic)
        found = [i for i, e in enumerate(self.entries) if e[0].topic_name == name]
        if not found or self.entries[found[0]][1] != 'diagnostic_msgs/msg/DiagnosticArray':
            raise ConfigError(f'until: {name} is not a recorded diagnostic_msgs/msg/'
                              f'DiagnosticArray topic')
        self.end = EndCondition(until, grace)
        self.end_entry = found[0]

    def _take_end(self, data: bytes, ns: int) -> None:
        """Feed a message of the end condition's topic to it; say at once when it is met."""
        from diagnostic_msgs.msg import DiagnosticArray
        try:
            msg = deserialize_message(data, DiagnosticArray)
        except Exception as exc:  # noqa: B902 - a payload that cannot be read meets nothing
            self.get_logger().warning(f'until: cannot read a message: {exc}',
                                      throttle_duration_sec=1.0)
            return
        statuses = [{kv.key: kv.value for kv in st.values} for st in msg.status]
        if self.end.take(ns, statuses, time.monotonic()):
            self.get_logger().info(f'end condition met at t = {ns * 1e-9:.3f} s: '
                                   f'{self.end.report()["said"]}; the run ends '
                                   f'{self.end.grace:g} s later')
            self.check_end()
            if not self.stop_said:
                print(json.dumps(self.progress()), flush=True)

    def check_end(self) -> None:
        """Print a progress line at once when the end condition has just become due."""
        if self.end is None or self.stop_said or \
                not self.end.due(self.clock_ns, time.monotonic()):
            return
        self.stop_said = True
        print(json.dumps(self.progress()), flush=True)

    def _start_visuals(self) -> None:
        from ship_sil.live.visuals import VisualTrack
        length = declare_simple(self, 'hull_length', 3.0, 'length of the drawn hull', 'm',
                                gt=0.0)
        beam = declare_simple(self, 'hull_beam', 1.2, 'beam of the drawn hull', 'm', gt=0.0)
        env = [e[4] for e in self.entries if e[4] in ('current', 'wind')]
        has_ref = any(e[4] == 'reference' for e in self.entries)
        self.track = VisualTrack(WORLD_FRAME, env, has_reference=has_ref,
                                 reference_pose=_reference_pose, hull_length=length,
                                 hull_beam=beam)
        self.unreadable = 0  # payloads the visual topics could not read
        self.own = {}  # 'path' / 'markers' -> [publisher, channel id, count, live key, type]
        for what, topic, type_name, cls in (
                ('path', TOPIC_TRAVELLED_PATH, 'nav_msgs/msg/Path', Path),
                ('markers', TOPIC_MARKERS, 'visualization_msgs/msg/MarkerArray', MarkerArray)):
            pub = self.create_publisher(cls, topic, QOS_VIEW)
            cid = self.writer.add_topic(pub.topic_name, type_name, qos_dicts([QOS_VIEW]))
            self.own[what] = [pub, cid, 0, None, type_name]

    def _start_live(self, address: str, rate: float) -> None:
        from ship_sil.live.server import AddressError, LiveServer, parse_address
        self.live = LiveServer(rate)
        for entry in self.entries:
            entry[6] = self.live.add_channel(entry[0].topic_name, entry[1], latched=entry[7],
                                             clock=entry[4] == 'clock')
        for own in (self.own or {}).values():
            own[3] = self.live.add_channel(own[0].topic_name, own[4])
        try:
            self.live.start(*parse_address(address))
        except AddressError as exc:
            raise ConfigError(f'live_address: {exc}') from None
        self.create_timer(0.05, self.live.poll, clock=RosClock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'Foxglove live view on {self.live.url}, {rate:g} messages/s '
                               f'per topic')

    def check_ready(self) -> None:
        """Send the ready word once the run's writers and this recorder have matched.

        Every subscription of a required topic must have matched a publisher, and then every
        node publishing a recorded topic must have answered the recorder's probe (PeerProbe:
        it has matched the recorder's subscriptions). An optional topic (a controller's
        diagnostics that a controller of another project may not publish) is not waited for.
        """
        if self.ready is None or self.ready.sent:
            return
        if self.probe is None:
            if any(e[0].get_publisher_count() < 1 for e, req in zip(self.entries,
                                                                    self.required) if req):
                return
            self.probe = PeerProbe(self, [e[0] for e in self.entries])
        if self.probe.poll():
            self.ready.send()

    def _channel(self, i: int) -> int:
        sub, type_name, cid = self.entries[i][:3]
        if cid is None:
            infos = self.get_publishers_info_by_topic(sub.topic_name)
            profiles = [info.qos_profile for info in infos] or [QOS_DATA]
            cid = self.writer.add_topic(sub.topic_name, type_name, qos_dicts(profiles))
            self.entries[i][2] = cid
        return cid

    def on_message(self, i: int, data: bytes) -> None:
        self.last_wall = time.monotonic()
        sec, nsec = _STAMP.unpack_from(data, 4)
        ns = sec * 1_000_000_000 + nsec
        entry = self.entries[i]
        self.writer.write(self._channel(i), data, ns, ns, entry[3])
        entry[3] += 1
        entry[5] = ns
        self.total += 1
        kind = entry[4]
        if self.first_wall is None and (kind == 'clock' or not self.has_clock):
            self.first_wall = self.last_wall  # (references come before the plant starts)
        if self.judge is not None and kind in ('clock', 'odom') and \
                self.judge.fault is None and self.judge.take(kind, ns) is not None:
            self.get_logger().error(f'the plant broke the contract: {self.judge.fault}')
        if kind == 'clock':
            if self.clock_ns is None and self.ready is not None:
                self.ready.stop()  # the plant has started
            self.clock_ns = ns
            self.check_end()
        elif kind == 'diagnostics':
            self.diag_raw = data
            self.diag_ns = ns
        elif kind == 'reference' and self.origin_ns is None:
            self.origin_ns = ns
        if i == self.end_entry:
            self._take_end(data, ns)
        if self.live is not None:
            self.live.message(entry[6], data, ns)
        if self.track is not None and kind in ('odom', 'reference', 'current', 'wind'):
            self._visual(kind, data, ns)

    def _visual(self, kind: str, data: bytes, ns: int) -> None:
        """Feed a sample to the visual track; publish and record what it completes.

        A payload that cannot be read is recorded as it came (on_message) and left out of the
        visual topics, with a warning.
        """
        track = self.track
        try:
            if kind == 'odom':
                if not track.wants_odometry(ns):
                    return
                ns, (x, y, psi, *_) = OdometryCdr.decode(data)
                out = track.on_odometry(ns, x, y, psi)
            elif kind == 'reference':  # decoded only if a ghost is drawn at it
                out = track.on_reference(ns, data)
            else:
                ns, (vx, vy) = decode_or_deserialize(TWIST, data, _velocity_of_fields,
                                                     TwistStamped, _velocity_of_msg)
                out = track.on_environment(kind, ns, vx, vy)
        except ValueError as exc:
            self.unreadable += 1
            self.get_logger().warning(f'left out of the visual topics: {exc} ({self.unreadable} '
                                      f'so far)', throttle_duration_sec=1.0)
            return
        self._emit(out)

    def _emit(self, outputs) -> None:
        for what, ns, content in outputs:
            data = encode_path(ns, WORLD_FRAME, content) if what == 'path' else \
                encode_marker_array(content)
            own = self.own[what]
            own[0].publish(data)
            self.writer.write(own[1], data, ns, ns, own[2])
            own[2] += 1
            self.total += 1
            if self.live is not None:
                self.live.message(own[3], data, ns)

    def progress(self) -> dict:
        """Return what the progress display shows."""
        if self.clock_ns is not None:
            t = self.clock_ns * 1e-9
        elif self.origin_ns is not None:  # external vessel: time since the reference began
            t = max(0.0, (self.diag_ns - self.origin_ns) * 1e-9)
        else:
            t = 0.0
        # The newest stamp per topic [s]: what names the node that stopped when a run stalls.
        out = {'t': t, 'n': self.total,
               'last': {e[0].topic_name: e[5] * 1e-9 for e in self.entries if e[5] is not None}}
        if self.judge is not None and self.judge.fault is not None:
            out['plant_fault'] = self.judge.fault
        out.update(self.end_report())
        if self.diag_raw is not None:
            from ship_interfaces.msg import ControllerDiagnostics
            d = deserialize_message(self.diag_raw, ControllerDiagnostics)
            out['pos_err'] = math.hypot(d.x_e, d.y_e)
            out['psi_err'] = abs(d.psi_e)
        return out

    def end_report(self) -> dict:
        """Return the end condition's part of a progress line ({}: none, or not met)."""
        if self.end is None or not self.end.met:
            return {}
        return {'end': self.end.report(), **({'stop': True} if self.stop_said else {})}

    def drain(self, executor) -> None:
        """Take what is still queued: until three passes in a row bring nothing new.

        A live publisher that never stops (an external vessel's driver) ends it after 3 s.
        """
        quiet, seen = 0, -1
        drain_end = time.monotonic() + 3.0
        while quiet < 3 and time.monotonic() < drain_end:
            executor.spin_once(timeout_sec=0.02)
            quiet = quiet + 1 if self.total == seen else 0
            seen = self.total

    def close(self) -> dict:
        """Register topics that got no message, finish the bag; return the final report.

        The report is the last JSON line of the stdout protocol (module documentation).
        """
        if self.track is not None:
            self._emit(self.track.finish())
        for i in range(len(self.entries)):
            self._channel(i)
        try:
            self.writer.close()
        finally:
            if self.live is not None:  # after the bag: nothing of the server can cost it
                self.live.close()
                self.get_logger().info('Foxglove live view: ' + ' '.join(
                    f'{e[0].topic_name}={self.live.sent[e[6]]}' for e in self.entries))
        out = {'final': self.writer.counts(), 'first_step': self.first_wall,
               'last_message': self.last_wall}
        if self.judge is not None and self.judge.fault is not None:
            out['plant_fault'] = self.judge.fault
        out.update(self.end_report())
        return out


def stop_on_full_disk(writer: BagWriter) -> int:
    """Keep what a writer whose disk is full has written: end its bag in place; return 1.

    Says so in one line on stderr: the directory, what is free, what the bag keeps (or,
    when even ending it in place does not fit, where to recover it to).
    """
    full = disk_full_text(writer.dir)  # (before the room set aside is given back)
    writer.abandon()
    try:
        report = seal(writer.dir)
        kept = sum(report['recovered'].values())
        until = report.get('last_message_ns')
        what = f'the bag keeps the {kept} messages written before' + \
            (f' (up to t = {until * 1e-9:.2f} s)' if until is not None else '')
        line = f'{full}; recording stopped; {what}: {writer.dir}'
    except BagError as exc:
        line = f'{full}; recording stopped ({exc})'
    print(f'recorder: {line}', file=sys.stderr, flush=True)
    return 1


def main(args=None) -> int:
    """Run the recorder until SIGINT/SIGTERM, then finalise the bag (--help: its usage).

    Exit codes: 0 done, 2 a bad parameter or argument (one line), 1 a failure; a full disk
    stops the recording, keeps what was written as a valid bag and says so in one line
    (exit 1).
    """
    code = own_arguments(args, 'ship_sil', 'recorder', __file__,
                         __doc__.splitlines()[0] + ' Runs until SIGINT or SIGTERM, then '
                         'finishes the bag (run_sil.py starts it for every run).',
                         required='-p output:=DIR ')
    if code is not None:
        return code
    stop = []
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    node = None
    try:
        node = RecorderNode()
        executor = make_executor(declare_runner_parameters(node)[0])
        executor.add_node(node)
        print(json.dumps({'ready': True}), flush=True)
        last = time.monotonic()
        while not stop and node.writer.full is None:
            node.check_ready()
            node.check_end()  # (without /clock the grace is counted here)
            executor.spin_once(timeout_sec=0.01 if node.ready and not node.ready.sent
                               else 0.1)
            if time.monotonic() - last > 0.5:  # wall time: display and flushing only
                last = time.monotonic()
                node.writer.flush()
                print(json.dumps(node.progress()), flush=True)
        if node.writer.full is None:
            node.drain(executor)
        try:
            final = node.close() if node.writer.full is None else None
        except OSError as exc:
            if not is_disk_full(exc):
                raise
        if node.writer.full is not None:
            return stop_on_full_disk(node.writer)
        print(json.dumps(final), flush=True)
        return 0
    except (ConfigError, BagError) as exc:
        print(f'recorder: bad parameter: {exc}', file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: B902 - report one line, keep the bag closable
        print(f'recorder: {type(exc).__name__}: {exc}', file=sys.stderr)
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main(sys.argv))
