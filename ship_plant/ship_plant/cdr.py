"""CDR codecs of the two messages on the lockstep's critical path: Odometry, WrenchStamped.

Every lockstep step is one round trip: the plant's odometry to the controller, the
controller's command back. rclpy turns a received message into a tree of Python objects
(Odometry: 11 of them and two numpy arrays, 37 us here) and a published one back into C
structs, which is most of what the nodes do per step besides waiting. The plant and the
controller therefore publish and take these two types as serialized CDR (rclpy's ``raw``
subscriptions, ``publish(bytes)``), encoded and decoded here with :mod:`struct`. The bytes
are exactly those of ``rclpy.serialization.serialize_message`` (test_cdr.py checks it for
random values and frame ids), so every other reader, and the bag, sees no difference.

Layout (OMG CDR, little endian, encapsulation ``00 01 00 00``): a primitive is aligned to
its size counted from the end of the 4-byte encapsulation header; a string is a uint32
length that counts its NUL, then its bytes and the NUL.

* std_msgs/Header: int32 sec, uint32 nanosec, string frame_id.
* nav_msgs/Odometry: Header, string child_frame_id, then 85 float64: pose position (3),
  orientation (4), covariance (36), twist linear (3), angular (3), covariance (36).
* geometry_msgs/WrenchStamped: Header, then 6 float64: force (3), torque (3).

Decoders return None for a payload that is not plain little-endian CDR (another
representation is legal in DDS; ship_plant.ros_interface then falls back to rclpy's
deserializer) and raise ValueError for one that is too short for its own lengths. No rclpy
here: this is pure byte layout.
"""

import struct

#: Encapsulation header of plain CDR, little endian (representation id 0x0001, options 0).
CDR_LE = b'\x00\x01\x00\x00'
_HEADER = 4
_STAMP_LEN = struct.Struct('<iII')  # sec, nanosec, frame_id length
_U32 = struct.Struct('<I')
_POSE = struct.Struct('<7d')  # position x, y, z, orientation x, y, z, w
_TWIST = struct.Struct('<6d')  # linear x, y, z, angular x, y, z
_STAMP = struct.Struct('<iI')
_COVARIANCE = 36 * 8
NS_PER_S = 1_000_000_000


def _align(offset: int, size: int) -> int:
    """Return offset (from the payload's start) moved up to a multiple of size in the data."""
    return _HEADER + -(-(offset - _HEADER) // size) * size


def _string(text: str, offset: int) -> bytes:
    """Return the CDR bytes of a string that starts at offset (padding before it included)."""
    data = text.encode() + b'\0'
    return bytes(_align(offset, 4) - offset) + _U32.pack(len(data)) + data


def _skip_string(raw: bytes, offset: int) -> int:
    """Return the offset after the string at offset (aligned to 4 first)."""
    offset = _align(offset, 4)
    (n,) = _U32.unpack_from(raw, offset)
    return offset + 4 + n


def _decode_header(raw: bytes, what: str):
    """Return (stamp ns, offset after frame_id) of a stamped message, or None if not CDR LE."""
    if raw[:2] != CDR_LE[:2]:
        return None
    try:
        sec, nsec, n = _STAMP_LEN.unpack_from(raw, _HEADER)
    except struct.error as exc:
        raise ValueError(f'truncated {what} ({len(raw)} bytes): {exc}') from None
    end = _HEADER + 12 + n
    _check_length(raw, end, what)
    return sec * NS_PER_S + nsec, end


def _check_length(raw: bytes, end: int, what: str) -> None:
    if len(raw) < end:
        raise ValueError(f'truncated {what}: {len(raw)} bytes, its fields need {end}')


def _stamped(frame_id: str) -> bytes:
    """Return the header bytes of a stamped message with a zero stamp."""
    return CDR_LE + _STAMP.pack(0, 0) + _string(frame_id, _HEADER + 8)


class OdometryEncoder:
    """Serializes Odometry samples with fixed frame ids: pose, twist, stamp; zero covariance."""

    def __init__(self, frame_id: str, child_frame_id: str):
        head = _stamped(frame_id)
        head += _string(child_frame_id, len(head))
        self.pose_at = _align(len(head), 8)
        self.twist_at = self.pose_at + _POSE.size + _COVARIANCE
        size = self.twist_at + _TWIST.size + _COVARIANCE
        self.buf = bytearray(head + bytes(size - len(head)))

    def encode(self, ns: int, pose: tuple, twist: tuple) -> bytes:
        """Return the CDR of the sample stamped ns [ns]; pose (x, y, z, qx, qy, qz, qw)."""
        buf = self.buf
        _STAMP.pack_into(buf, _HEADER, ns // NS_PER_S, ns % NS_PER_S)
        _POSE.pack_into(buf, self.pose_at, *pose)
        _TWIST.pack_into(buf, self.twist_at, *twist)
        return bytes(buf)


def decode_odometry(raw: bytes):
    """Return (stamp ns, pose 7-tuple, twist 6-tuple) of an Odometry's CDR, or None."""
    header = _decode_header(raw, 'Odometry')
    if header is None:
        return None
    ns, offset = header
    try:
        offset = _align(_skip_string(raw, offset), 8)  # child_frame_id
    except struct.error as exc:
        raise ValueError(f'truncated Odometry ({len(raw)} bytes): {exc}') from None
    twist_at = offset + _POSE.size + _COVARIANCE
    _check_length(raw, twist_at + _TWIST.size + _COVARIANCE, 'Odometry')
    return ns, _POSE.unpack_from(raw, offset), _TWIST.unpack_from(raw, twist_at)


class WrenchEncoder:
    """Serializes WrenchStamped samples with a fixed frame id."""

    def __init__(self, frame_id: str):
        head = _stamped(frame_id)
        self.wrench_at = _align(len(head), 8)
        self.buf = bytearray(head + bytes(self.wrench_at + _TWIST.size - len(head)))

    def encode(self, ns: int, force: tuple, torque: tuple) -> bytes:
        """Return the CDR of the wrench stamped ns [ns]; force [N], torque [N m] (x, y, z)."""
        buf = self.buf
        _STAMP.pack_into(buf, _HEADER, ns // NS_PER_S, ns % NS_PER_S)
        _TWIST.pack_into(buf, self.wrench_at, *force, *torque)
        return bytes(buf)


def decode_wrench(raw: bytes):
    """Return (stamp ns, (fx, fy, fz, tx, ty, tz)) of a WrenchStamped's CDR, or None."""
    header = _decode_header(raw, 'WrenchStamped')
    if header is None:
        return None
    ns, offset = header
    offset = _align(offset, 8)
    _check_length(raw, offset + _TWIST.size, 'WrenchStamped')
    return ns, _TWIST.unpack_from(raw, offset)
