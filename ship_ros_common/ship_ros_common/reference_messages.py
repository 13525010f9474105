"""Conversions between the planner's Reference and ship_interfaces/ReferenceState.

As message objects (reference_msg, reference_of) and as serialized CDR (ReferenceCdr, what
the planner publishes and the controller takes; ship_ros_common.cdr).
"""

from ship_core.frames import WORLD_FRAME
from ship_core.reference import Reference
from ship_interfaces.msg import ReferenceState
from ship_ros_common import cdr
from ship_ros_common.conversions import decode_or_deserialize
from ship_ros_common.stamps import from_time, to_time

#: ReferenceState after its header: uint64 step, then the 11 float64 of Reference after t.
LAYOUT = cdr.StampedLayout('ReferenceState', 'Q' + 'd' * 11)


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


class ReferenceCdr:
    """ReferenceState as serialized CDR: the bytes rclpy makes of reference_msg()."""

    def __init__(self):
        self.encoder = LAYOUT.encoder(WORLD_FRAME)

    def encode(self, ref: Reference, k: int, ns: int) -> bytes:
        """Return the CDR of reference_msg(ref, k, ns)."""
        return self.encoder.encode(ns, k, *ref[1:])

    @staticmethod
    def decode(raw: bytes) -> tuple:
        """Return (stamp ns, step, Reference) of a received payload; ValueError if broken."""
        ns, (step, ref) = decode_or_deserialize(LAYOUT, raw, _of_primitives, ReferenceState,
                                                _of_msg)
        return ns, step, ref


def _of_primitives(ns: int, f: tuple) -> tuple:
    return f[0], Reference(ns * 1e-9, *f[1:])  # (step, Reference)


def _of_msg(msg: ReferenceState) -> tuple:
    return msg.step, reference_of(msg)
