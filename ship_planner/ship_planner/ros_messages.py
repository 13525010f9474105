"""Conversions between the planner's Reference and ship_interfaces/ReferenceState."""

from ship_interfaces.msg import ReferenceState
from ship_planner.planner import Reference
from ship_plant.frames import WORLD_FRAME
from ship_plant.ros_interface import from_time, to_time


def reference_msg(ref: Reference, k: int, ns: int, msg: ReferenceState = None) -> ReferenceState:
    """Fill (or make) the message of reference sample k stamped ns nanoseconds."""
    msg = msg or ReferenceState()
    msg.header.stamp = to_time(ns)
    msg.header.frame_id = WORLD_FRAME
    msg.step = k
    (msg.x, msg.y, msg.yaw, msg.u, msg.v, msg.r, msg.du, msg.dv, msg.dr, msg.tau_u,
     msg.tau_r) = ref[1:]
    return msg


def reference_of(msg: ReferenceState) -> Reference:
    """Return the Reference carried by a message (t in seconds from its stamp)."""
    return Reference(from_time(msg.header.stamp) * 1e-9, msg.x, msg.y, msg.yaw, msg.u, msg.v,
                     msg.r, msg.du, msg.dv, msg.dr, msg.tau_u, msg.tau_r)
