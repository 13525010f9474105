"""Frames and conventions: the one module that converts between the paper and ROS.

The paper's planar model (eq. (4)) uses an earth-fixed frame (x, y) with heading psi measured
from +x towards +y, and body velocities (u, v, r): surge along the bow, sway perpendicular to it
(90 deg from the bow in the direction of increasing psi), yaw rate r = psi_dot. The equations
only need both frames to have the same handedness, so they hold unchanged in ROS conventions:

* world frame ``odom`` (REP-105), ENU as in REP-103: x = east, y = north, z up; psi is the
  yaw about +z, counter-clockwise from +x, so the paper's (x, y, psi) are odom's (x, y, yaw);
* body frame ``base_link`` (REP-103), FLU: x forward (u), y to port (v), z up (r = angular z).

A user whose plant or data is NED/FRD (x north, y east, heading clockwise from north, y to
starboard) must convert at the vessel boundary; :func:`ned_to_enu_pose` does it for poses,
:func:`yaw_of_heading` and :func:`heading_of_yaw` for headings.
Heading differences are wrapped with :func:`wrap_angle` to (-pi, pi].
"""

import math

WORLD_FRAME = 'odom'
BODY_FRAME = 'base_link'


def wrap_angle(a: float) -> float:
    """Return a wrapped to the interval (-pi, pi]."""
    w = math.remainder(a, 2.0 * math.pi)  # in [-pi, pi]
    return math.pi if w == -math.pi else w


def quaternion_from_yaw(yaw: float) -> tuple:
    """Return the unit quaternion (x, y, z, w) of a rotation by yaw about +z."""
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Return the yaw in (-pi, pi] of a quaternion (x, y, z, w), ZYX (roll-pitch-yaw) order."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def measured_yaw(yaw: float) -> float:
    """Return yaw as a receiver of Odometry sees it: through a quaternion and back.

    The offline closed loop applies the same round trip as the ROS nodes, so the two give
    the same numbers.
    """
    return yaw_from_quaternion(*quaternion_from_yaw(yaw))


def yaw_of_heading(heading: float) -> float:
    """Return the ENU yaw in (-pi, pi] of a heading [rad] clockwise from north."""
    return wrap_angle(0.5 * math.pi - heading)


def heading_of_yaw(yaw: float) -> float:
    """Return the heading [rad] in [0, 2 pi), clockwise from north, of an ENU yaw."""
    return (0.5 * math.pi - yaw) % (2.0 * math.pi)


def ned_to_enu_pose(north: float, east: float, heading: float) -> tuple:
    """Return (x, y, yaw) in ENU for a NED position and a heading clockwise from north."""
    return east, north, yaw_of_heading(heading)
