"""rosbag2-layout bags in MCAP: writing (for the recorder) and reading (for analysis).

A bag is a directory ``<name>/`` holding ``<name>_0.mcap`` and ``metadata.yaml`` (rosbag2
format version 9, storage ``mcap``), as ``ros2 bag record -s mcap`` makes it:

* every channel has a ``ros2msg`` schema with the full message definition (dependencies
  appended rosbag2-style), ``cdr`` message encoding and its publishers' offered QoS
  profiles in the channel metadata;
* chunks are zstd-compressed and end at :data:`CHUNK_SIZE` bytes before compression or when
  the recorder flushes (every 0.5 s of wall time), so a writer killed mid-run loses at most
  the last half second; :func:`recover` turns what is left into a valid bag;
* the run's scenario, software revision and command line are stored both in the MCAP
  metadata record ``ship_sil`` and in metadata.yaml's ``custom_data``.

Only pure-Python libraries are used (mcap, rosbags), so bags are read without ROS.
"""

from functools import lru_cache
from pathlib import Path
import struct

from mcap.writer import CompressionType, Writer
import yaml

CHUNK_SIZE = 256 * 1024
METADATA_NAME = 'ship_sil'  # the MCAP metadata record with scenario, revision, command line
INFINITE = {'sec': 9223372036, 'nsec': 854775807}  # rmw's "infinite" duration


class BagError(Exception):
    """A path is not a bag, or the bag lacks what is asked of it."""


@lru_cache(maxsize=1)
def typestore():
    """Return a rosbags type store with ROS 2 Jazzy's types and ship_interfaces."""
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    msg_dir = _interfaces_msg_dir()
    types = {}
    for f in sorted(msg_dir.glob('*.msg')):
        types.update(get_types_from_msg(f.read_text(), f'ship_interfaces/msg/{f.stem}'))
    store.register(types)
    return store


def _interfaces_msg_dir() -> Path:
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('ship_interfaces')) / 'msg'
    except (ImportError, LookupError, ValueError):
        return Path(__file__).resolve().parents[3] / 'ship_interfaces' / 'msg'


def qos_dicts(profiles) -> list:
    """Return rclpy QoSProfiles as rosbag2 (v9) offered_qos_profiles entries."""
    def duration(d):
        ns = d.nanoseconds
        return dict(INFINITE) if ns == 0 else {'sec': ns // 10**9, 'nsec': ns % 10**9}
    return [{
        'history': p.history.name.lower(),
        'depth': int(p.depth),
        'reliability': p.reliability.name.lower(),
        'durability': p.durability.name.lower(),
        'deadline': duration(p.deadline),
        'lifespan': duration(p.lifespan),
        'liveliness': p.liveliness.name.lower(),
        'liveliness_lease_duration': duration(p.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(p.avoid_ros_namespace_conventions),
    } for p in profiles]


class BagWriter:
    """Write a rosbag2/MCAP bag from serialized (CDR) messages."""

    def __init__(self, directory: Path, custom_data: dict, chunk_size: int = CHUNK_SIZE):
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.file_name = f'{self.dir.name}_0.mcap'
        self.file = open(self.dir / self.file_name, 'xb')
        self.mcap = Writer(self.file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self.mcap.start(profile='ros2', library='ship_sil')
        # Written first, so that a bag whose writer is killed still says what run it was.
        self.custom = {k: str(v) for k, v in custom_data.items()}
        self.mcap.add_metadata(METADATA_NAME, self.custom)
        self.schemas = {}
        self.topics = {}  # channel id -> [topic, type, qos, count, hash]
        self.t_min, self.t_max = None, None

    def add_topic(self, topic: str, msgtype: str, qos: list) -> int:
        """Register a topic; return its channel id for :meth:`write`."""
        store = typestore()
        if msgtype not in self.schemas:
            text, _ = store.generate_msgdef(msgtype, ros_version=2)
            self.schemas[msgtype] = self.mcap.register_schema(
                name=msgtype, encoding='ros2msg', data=text.encode())
        rihs = store.hash_rihs01(msgtype)
        cid = self.mcap.register_channel(
            topic=topic, message_encoding='cdr', schema_id=self.schemas[msgtype],
            metadata={'offered_qos_profiles': yaml.safe_dump(qos, sort_keys=False),
                      'topic_type_hash': rihs})
        self.topics[cid] = [topic, msgtype, qos, 0, rihs]
        return cid

    def write(self, cid: int, data: bytes, log_ns: int, publish_ns: int, sequence: int) -> None:
        """Append one serialized message to a channel."""
        self.mcap.add_message(cid, log_time=log_ns, data=data, publish_time=publish_ns,
                              sequence=sequence)
        self.topics[cid][3] += 1
        if self.t_min is None or log_ns < self.t_min:
            self.t_min = log_ns
        if self.t_max is None or log_ns > self.t_max:
            self.t_max = log_ns

    def flush(self) -> None:
        """End the chunk in progress and hand everything to the OS (survives a SIGKILL)."""
        self.mcap.flush()

    def counts(self) -> dict:
        """Return {topic: messages written}."""
        return {t[0]: t[3] for t in self.topics.values()}

    def close(self) -> None:
        """Finish the MCAP file (summary, index) and write metadata.yaml."""
        custom = self.custom
        self.mcap.finish()
        self.file.close()
        start = self.t_min or 0
        duration = (self.t_max or 0) - start
        total = sum(t[3] for t in self.topics.values())
        info = {
            'version': 9,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': total,
            'topics_with_message_count': [{
                'topic_metadata': {
                    'name': topic, 'type': msgtype, 'serialization_format': 'cdr',
                    'offered_qos_profiles': qos, 'type_description_hash': rihs},
                'message_count': count,
            } for topic, msgtype, qos, count, rihs in self.topics.values()],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self.file_name],
            'files': [{'path': self.file_name,
                       'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration}, 'message_count': total}],
            'custom_data': custom,
            'ros_distro': 'jazzy',
        }
        tmp = self.dir / 'metadata.yaml.part'
        tmp.write_text(yaml.safe_dump({'rosbag2_bagfile_information': info}, sort_keys=False))
        tmp.rename(self.dir / 'metadata.yaml')


def read_messages(bag: Path, topics=None) -> dict:
    """Return {topic: [(log time ns, message), ...]} of a bag, decoded without ROS.

    :raises BagError: when bag is not a readable rosbag2 directory
    """
    from rosbags.highlevel import AnyReader, AnyReaderError
    bag = Path(bag)
    if not (bag / 'metadata.yaml').is_file():
        raise BagError(f'{bag}: not a bag directory (no metadata.yaml); if its recorder was '
                       f'killed, recover it first')
    out = {}
    try:
        with AnyReader([bag]) as reader:
            conns = [c for c in reader.connections if topics is None or c.topic in topics]
            for c in conns:
                out.setdefault(c.topic, [])
            for conn, ts, raw in reader.messages(connections=conns):
                out[conn.topic].append((ts, reader.deserialize(raw, conn.msgtype)))
    except AnyReaderError as exc:
        raise BagError(f'{bag}: cannot read the bag ({exc})') from None
    return out


def bag_metadata(bag: Path) -> dict:
    """Return the ship_sil custom data (scenario, revision, command line) of a bag."""
    bag = Path(bag)
    try:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        raise BagError(f'{bag}: not a bag directory (no readable metadata.yaml)') from None
    return info.get('custom_data') or {}


def recover(src: Path, dst: Path) -> dict:
    """Salvage every complete chunk of a damaged bag (e.g. its recorder was killed) into dst.

    Reads the MCAP file of src as a stream, up to the first incomplete or corrupt record, and
    writes a new, valid bag with all the messages read. Returns a report: messages recovered
    per topic, whether the tail was incomplete, and, when the bag names its scenario, the
    messages the scenario plans per topic and how many of them are not in the recovered bag.

    :raises BagError: when src holds no MCAP file, or not one message can be read
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader
    src, dst = Path(src), Path(dst)
    files = sorted(src.glob('*.mcap')) if src.is_dir() else [src]
    if not files or not files[0].is_file():
        raise BagError(f'{src}: no .mcap file to recover')
    if dst.exists():
        raise BagError(f'{dst}: exists; choose another output directory')
    schemas, channels, cids, custom = {}, {}, {}, {}
    writer, truncated, error = None, False, ''
    seq = {}
    with open(files[0], 'rb') as f:
        try:
            for rec in StreamReader(f, validate_crcs=True).records:
                if isinstance(rec, Metadata) and rec.name == METADATA_NAME:
                    custom = dict(rec.metadata)
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    if writer is None:
                        writer = BagWriter(dst, custom)
                    if rec.channel_id not in cids:
                        ch = channels[rec.channel_id]
                        qos = yaml.safe_load(ch.metadata.get('offered_qos_profiles', '')) or []
                        cids[rec.channel_id] = writer.add_topic(ch.topic, schemas[ch.schema_id],
                                                                qos)
                    cid = cids[rec.channel_id]
                    writer.write(cid, rec.data, rec.log_time, rec.publish_time,
                                 seq.setdefault(cid, 0))
                    seq[cid] += 1
        except (McapError, EOFError, ValueError, KeyError, OSError, struct.error) as exc:
            # Whatever the cut looks like (mid-header, mid-chunk, bad CRC), the data ends here.
            truncated, error = True, f'{type(exc).__name__}: {exc}'
    if writer is None:
        raise BagError(f'{files[0]}: not one complete message could be read ({error})')
    writer.close()
    counts = writer.counts()
    report = {'source': str(files[0]), 'output': str(dst), 'recovered': counts,
              'incomplete_tail': truncated, 'stopped_at': error}
    if 'scenario' in custom:
        sc = yaml.safe_load(custom['scenario'])
        planned = int(round(sc['duration'] * sc['control_rate']))
        report['planned_per_topic'] = planned
        report['not_recovered'] = {t: planned - n for t, n in counts.items()}
    return report
