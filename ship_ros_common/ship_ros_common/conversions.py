"""Conversions between the planar state, the command and their standard messages.

Odometry (nav_msgs/Odometry: pose in ``odom``, twist in ``base_link``, REP-105) and the
surge/yaw command (geometry_msgs/WrenchStamped: force.x = tau_u [N], torque.z = tau_r [N m])
as message objects (:func:`odometry`, :func:`state_of`, :func:`wrench`, :func:`command_of`)
and as serialized CDR (:class:`OdometryCdr`, :class:`WrenchCdr`: the bytes rclpy would make,
laid out by :mod:`ship_ros_common.cdr`). Both paths share :func:`pose_twist` and
:func:`state_of_fields`, so each convention is written once. ``/clock`` is read by
:func:`clock_of`; the reference's conversions are in :mod:`ship_ros_common.reference_messages`.
Like ``sensor_msgs_py``, nothing here makes a Node.
"""

import typing

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from ship_core.frames import BODY_FRAME, quaternion_from_yaw, WORLD_FRAME, yaw_from_quaternion
from ship_ros_common import cdr
from ship_ros_common.stamps import from_time, to_time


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
    """Return (stamp ns, value) of a received payload of layout (ship_ros_common.cdr).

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
    """Odometry as serialized CDR (ship_ros_common.cdr): the bytes rclpy makes of odometry()."""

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
