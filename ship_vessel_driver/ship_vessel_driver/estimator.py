"""Navigation estimate of an NMEA vessel: parsed sentences in, the vessel's state out.

Pure Python, no ROS. The driver node feeds every accepted sentence with its arrival time
(:meth:`NavigationEstimator.update`) and asks for the state at the time it publishes
odometry (:meth:`NavigationEstimator.estimate`).

* Position: the newest valid GGA or RMC fix, in the local ENU frame of the datum.
* Heading: the newest HDT, as ROS yaw (counter-clockwise from east).
* Velocity over ground: the newest VTG (or RMC) speed and course. When the course is absent
  (a receiver leaves it empty at rest) the velocity is taken along the heading.
* Yaw rate: the newest valid ROT. A vessel that sends no ROT gets the rate of change of its
  last two headings instead.

The sources arrive at different times (a GNSS compass sends 10 fixes a second, the driver
publishes at the control rate), so the estimate extrapolates each of them to the requested
time with constant velocity and yaw rate: position by the velocity over ground, yaw by the
yaw rate. Body velocities are the ground velocity turned into base_link (FLU) at the
extrapolated yaw. With water currents this is the velocity over ground, which is what the
model's kinematics (and the controller) use.

When any source is older than ``stale_timeout`` (a GPS dropout, a silent compass, a dead
link) there is no estimate: :meth:`estimate` returns None and the reason, and the driver
publishes nothing, so the controller's own watchdog takes over.
"""

from dataclasses import dataclass
import math
from typing import Optional

from ship_core.frames import wrap_angle

from ship_vessel_driver.nmea import (enu_yaw, Fix, Heading, LocalFrame, RateOfTurn, Velocity,
                                     yaw_rate)


@dataclass
class _Sample:
    value: tuple
    t: float  # arrival time [s]


class NavigationEstimator:
    """Fuses the newest position, heading, velocity and yaw rate into one state."""

    SOURCES = ('position', 'heading', 'velocity', 'yaw_rate')

    def __init__(self, frame: LocalFrame, stale_timeout: float = 0.5):
        if not stale_timeout > 0:
            raise ValueError(f'stale_timeout must be positive, got {stale_timeout}')
        self.frame = frame
        self.stale_timeout = stale_timeout
        self.samples = dict.fromkeys(self.SOURCES)
        self._headings = []  # the last two (yaw, t), for a vessel that sends no ROT
        self._have_rot = False

    def update(self, msg, t: float) -> None:
        """Take one parsed sentence that arrived at time t [s]."""
        if isinstance(msg, Fix):
            if not msg.valid:
                return  # a dropout: the position only ages
            self.samples['position'] = _Sample(self.frame.to_local(msg.lat_deg, msg.lon_deg), t)
            if msg.sog_mps is not None:
                self.samples['velocity'] = _Sample((msg.sog_mps, msg.cog_deg), t)
        elif isinstance(msg, Heading):
            yaw = enu_yaw(msg.heading_deg)
            self.samples['heading'] = _Sample((yaw,), t)
            self._headings = (self._headings + [(yaw, t)])[-2:]
            if not self._have_rot and len(self._headings) == 2:
                (y0, t0), (y1, t1) = self._headings
                if t1 > t0:
                    self.samples['yaw_rate'] = _Sample(
                        (wrap_angle(y1 - y0) / (t1 - t0),), t)
        elif isinstance(msg, Velocity):
            self.samples['velocity'] = _Sample((msg.sog_mps, msg.cog_deg), t)
        elif isinstance(msg, RateOfTurn) and msg.valid:
            self._have_rot = True
            self.samples['yaw_rate'] = _Sample((yaw_rate(msg.rate_deg_per_min),), t)

    def stale(self, t: float) -> Optional[str]:
        """Return why there is no estimate at time t (e.g. 'position 0.62 s old'), or None."""
        for name in self.SOURCES:
            s = self.samples[name]
            if s is None:
                return f'no {name.replace("_", " ")} received yet'
            if t - s.t > self.stale_timeout:
                return f'{name.replace("_", " ")} {t - s.t:.2f} s old'
        return None

    def estimate(self, t: float):
        """Return ((x, y, yaw, u, v, r), None) at time t, or (None, reason) when stale."""
        reason = self.stale(t)
        if reason is not None:
            return None, reason
        pos, head, vel, rate = (self.samples[n] for n in self.SOURCES)
        r = rate.value[0]
        yaw = wrap_angle(head.value[0] + r * (t - head.t))
        sog, cog = vel.value
        if cog is None:
            course = yaw
        else:
            course = enu_yaw(cog)
        ve, vn = sog * math.cos(course), sog * math.sin(course)  # ground velocity, ENU
        dt = t - pos.t
        x, y = pos.value[0] + ve * dt, pos.value[1] + vn * dt
        c, s = math.cos(yaw), math.sin(yaw)
        return (x, y, yaw, c * ve + s * vn, -s * ve + c * vn, r), None
