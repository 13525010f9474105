"""Limits of the ship: its actuators, and what an input must satisfy to be believed.

:class:`ActuatorLimits` is what the actuators can do (the controller clips and reports
saturation; the simulator also applies rate limits and the delay). The plausibility bounds
say when an odometry sample or a command is absurd for a surface ship and is refused like a
NaN; :func:`implausible_state` and :func:`implausible_command` say which value broke them,
for the one line that reports it.
"""

from dataclasses import dataclass
import math
from typing import Optional

from ship_core.config import param, validate


@dataclass(frozen=True)
class ActuatorLimits:
    """The actuators: symmetric limits (infinity, the default: none), rate limits, delay.

    The controller knows only the limits (it reports saturation); rate limits and the delay
    act in the plant alone.
    """

    tau_u_max: float = param(math.inf, 'largest surge force magnitude (.inf: unlimited)', 'N',
                             gt=0.0, allow_inf=True)
    tau_r_max: float = param(math.inf, 'largest yaw moment magnitude (.inf: unlimited)', 'N m',
                             gt=0.0, allow_inf=True)
    tau_u_rate_max: float = param(math.inf, 'fastest change of the surge force (.inf: '
                                  'unlimited)', 'N/s', gt=0.0, allow_inf=True)
    tau_r_rate_max: float = param(math.inf, 'fastest change of the yaw moment (.inf: '
                                  'unlimited)', 'N m/s', gt=0.0, allow_inf=True)
    delay: float = param(0.0, 'command delay, a whole number of control periods', 's',
                         ge=0.0, le=10.0)

    def __post_init__(self):
        validate(self)

    def clip(self, tau_u: float, tau_r: float) -> tuple:
        """Return (tau_u, tau_r, saturated) with each input clipped to its limit."""
        su = abs(tau_u) > self.tau_u_max
        sr = abs(tau_r) > self.tau_r_max
        if su:
            tau_u = math.copysign(self.tau_u_max, tau_u)
        if sr:
            tau_r = math.copysign(self.tau_r_max, tau_r)
        return tau_u, tau_r, su or sr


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


def plausible_command(tau_u: float, tau_r: float) -> bool:
    """Tell whether a command is finite and below MAX_EFFORT."""
    return all_finite((tau_u, tau_r)) and abs(tau_u) <= MAX_EFFORT and abs(tau_r) <= MAX_EFFORT


#: The bounds of plausible_state per state variable: (name, unit, bound; None: finite only).
STATE_BOUNDS = (('x', 'm', MAX_POSITION), ('y', 'm', MAX_POSITION), ('psi', 'rad', None),
                ('u', 'm/s', MAX_SPEED), ('v', 'm/s', MAX_SPEED), ('r', 'rad/s', MAX_YAW_RATE))
#: The bounds of plausible_command, in the same form.
COMMAND_BOUNDS = (('tau_u', 'N', MAX_EFFORT), ('tau_r', 'N m', MAX_EFFORT))


def why_implausible(bounds, values) -> Optional[str]:
    """Return why values break bounds (the first one that does), or None if none does.

    bounds: (name, unit, bound or None) per value, as STATE_BOUNDS. The reason reads e.g.
    'u = 1.2e+03 m/s is beyond 100 m/s' or 'psi = nan rad is not finite'.
    """
    for (name, unit, bound), value in zip(bounds, values):
        if not math.isfinite(value):
            return f'{name} = {value} {unit} is not finite'
        if bound is not None and abs(value) > bound:
            return f'{name} = {value:.3g} {unit} is beyond {bound:g} {unit}'
    return None


def implausible_state(x, y, psi, u, v, r) -> Optional[str]:
    """Return why plausible_state refuses a state (the first bad variable), or None."""
    return why_implausible(STATE_BOUNDS, (x, y, psi, u, v, r))


def implausible_command(tau_u: float, tau_r: float) -> Optional[str]:
    """Return why plausible_command refuses a command, or None."""
    return why_implausible(COMMAND_BOUNDS, (tau_u, tau_r))
