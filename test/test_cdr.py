"""The hand-written CDR codecs (ship_plant.cdr) against rclpy's own serialization."""

import math
import random
import struct

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from ship_plant import cdr
from ship_plant.ros_interface import odometry, OdometryCdr, state_of, wrench, WrenchCdr


def _same_but_padding(mine: bytes, theirs: bytes) -> bool:
    """Equal bytes, except where rclpy left its padding uninitialised (ours is zero)."""
    return len(mine) == len(theirs) and all(
        a == 0 for a, b in zip(mine, theirs) if a != b)


def _odometry_msg(ns, frame, child, pose, twist):
    m = Odometry()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 10**9)
    m.header.frame_id, m.child_frame_id = frame, child
    p, o = m.pose.pose.position, m.pose.pose.orientation
    p.x, p.y, p.z, o.x, o.y, o.z, o.w = pose
    t = m.twist.twist
    t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z = twist
    return m


def test_odometry_bytes_are_rclpys_for_random_samples_and_frame_ids():
    rng = random.Random(7)
    for _ in range(300):
        frame, child = 'f' * rng.randrange(13), 'c' * rng.randrange(13)
        ns = rng.randrange(10**13)
        pose = tuple(rng.uniform(-1e4, 1e4) for _ in range(7))
        twist = tuple(rng.uniform(-1e2, 1e2) for _ in range(6))
        theirs = serialize_message(_odometry_msg(ns, frame, child, pose, twist))
        mine = cdr.OdometryEncoder(frame, child).encode(ns, pose, twist)
        assert _same_but_padding(mine, theirs), (frame, child)
        assert cdr.decode_odometry(theirs) == (ns, pose, twist)
        back = deserialize_message(mine, Odometry)  # rclpy reads ours back exactly
        assert (back.header.frame_id, back.child_frame_id) == (frame, child)
        assert back.pose.pose.orientation.w == pose[6] and back.twist.twist.angular.z == twist[5]
        assert not back.pose.covariance.any() and not back.twist.covariance.any()


def test_wrench_bytes_are_rclpys_for_random_samples_and_frame_ids():
    rng = random.Random(8)
    for _ in range(300):
        frame = 'b' * rng.randrange(13)
        ns = rng.randrange(10**13)
        values = tuple(rng.uniform(-1e5, 1e5) for _ in range(6))
        m = WrenchStamped()
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 10**9)
        m.header.frame_id = frame
        f, t = m.wrench.force, m.wrench.torque
        f.x, f.y, f.z, t.x, t.y, t.z = values
        theirs = serialize_message(m)
        mine = cdr.WrenchEncoder(frame).encode(ns, values[:3], values[3:])
        assert _same_but_padding(mine, theirs), frame
        assert cdr.decode_wrench(theirs) == (ns, values)
        assert deserialize_message(mine, WrenchStamped).header.frame_id == frame


def test_the_nodes_codecs_agree_with_the_message_conversions():
    # OdometryCdr / WrenchCdr are what the plant and the controller use; odometry(), wrench()
    # and state_of() are the message-object conversions of the same conventions.
    for psi in (-math.pi + 1e-9, -1.0, 0.0, 0.5, math.pi):
        state = (12.5, -3.25, psi, 0.3, -0.02, 0.07)
        raw = OdometryCdr().encode(123_456_789_012, *state)
        assert _same_but_padding(raw, serialize_message(odometry(123_456_789_012, *state)))
        ns, decoded = OdometryCdr.decode(raw)
        assert ns == 123_456_789_012
        assert decoded == state_of(odometry(0, *state))
    raw = WrenchCdr().encode(20_000_000, 570.25, -36.5)
    assert _same_but_padding(raw, serialize_message(wrench(20_000_000, 570.25, -36.5)))
    assert WrenchCdr.decode(raw) == (20_000_000, (570.25, -36.5))


def test_big_endian_cdr_goes_through_rclpys_deserializer():
    # A writer may send big-endian CDR (representation 0x0000): the decoder says it cannot
    # read it, and WrenchCdr falls back to rclpy's deserializer.
    frame = b'base_link\0'
    be = (b'\x00\x00\x00\x00' + struct.pack('>iI', 3, 500) + struct.pack('>I', len(frame))
          + frame + bytes(2) + struct.pack('>6d', 1.5, 0.0, 0.0, 0.0, 0.0, -2.5))
    assert cdr.decode_wrench(be) is None
    assert WrenchCdr.decode(be) == (3_000_000_500, (1.5, -2.5))


@pytest.mark.parametrize('cut', [3, 8, 15, 40, 700])
def test_a_truncated_payload_is_a_value_error(cut):
    raw = OdometryCdr().encode(1, 1.0, 2.0, 0.3, 1.0, 0.1, 0.01)
    with pytest.raises(ValueError):
        OdometryCdr.decode(raw[:cut])
    if cut < 68:
        with pytest.raises(ValueError):
            WrenchCdr.decode(WrenchCdr().encode(1, 2.0, 3.0)[:cut])
