"""Stamps of a run: sample k is stamped t_k = k * period, in integer nanoseconds.

Stamps are computed in integer nanoseconds (:func:`stamp_ns`), so they match exactly between
nodes and a command is matched to its odometry and reference by stamp, never by arrival
order.
"""

from builtin_interfaces.msg import Time
from ship_core.config import ConfigError

NS_PER_S = 1_000_000_000


def period_ns(rate_hz: float) -> int:
    """Return the control period in integer nanoseconds; the rate must divide 1 s evenly."""
    ns = NS_PER_S / rate_hz
    if abs(ns - round(ns)) > 1e-6:
        raise ConfigError(f'control_rate: {rate_hz:g} Hz gives a period of {ns:.3f} ns; use a '
                          f'rate whose period is a whole number of nanoseconds (e.g. 50, 100)')
    return int(round(ns))


def stamp_ns(k: int, period: int) -> int:
    """Return the stamp of sample k in nanoseconds."""
    return k * period


def to_time(ns: int) -> Time:
    """Return a builtin_interfaces/Time for ns nanoseconds."""
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def from_time(t: Time) -> int:
    """Return the nanoseconds of a builtin_interfaces/Time."""
    return t.sec * NS_PER_S + t.nanosec
