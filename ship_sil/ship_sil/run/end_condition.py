"""The end-of-run condition of ``run_sil.py --until``: a status message that ends the run.

``--until TOPIC:KEY=VALUE[,VALUE...]`` names a recorded diagnostic_msgs/DiagnosticArray
topic and a value: the first message on TOPIC with a status whose KEY is one of the VALUEs
(e.g. ``trial/phase:phase=done,aborted``, the trial node's end) meets the condition, and
the run ends ``grace`` seconds later, so that what the nodes publish just after it (a
trial's zero-thrust commands) is in the bag too. The grace is counted in sim time (the
recorder's /clock) when the run has one, else on the steady clock from the moment the
message was taken (a vessel on the wall clock, whose odometry may have stopped).

Pure: no ROS. The recorder (ship_sil.bags.recorder) feeds it the key/value pairs of the
messages it records on TOPIC and says on its stdout when it is due; run_sil.py then stops
the run as a run that went to its end (the bag is finalised, exit 0).
"""

from dataclasses import dataclass
import math
import re

#: A ROS topic name, relative or absolute (no ':' or '=': they separate the fields).
_TOPIC = re.compile(r'^/?[A-Za-z_~{][A-Za-z0-9_{}]*(/[A-Za-z_{][A-Za-z0-9_{}]*)*$')
#: The example said with every mistake.
EXAMPLE = 'trial/phase:phase=done,aborted'


@dataclass(frozen=True)
class Until:
    """The parsed condition: a message on topic whose status has key = one of values."""

    topic: str
    key: str
    values: tuple

    def __str__(self) -> str:
        return f'{self.topic}:{self.key}={",".join(self.values)}'


def parse_until(text: str) -> Until:
    """Return the Until of 'TOPIC:KEY=VALUE[,VALUE...]' (ValueError: one line, the fix)."""
    topic, colon, rest = text.partition(':')
    key, equals, values = rest.partition('=')
    names = tuple(v.strip() for v in values.split(','))
    if not colon or not equals or not key.strip() or not all(names):
        raise ValueError(f'expected TOPIC:KEY=VALUE[,VALUE...], e.g. {EXAMPLE}, got {text!r}')
    if not _TOPIC.match(topic):
        raise ValueError(f'{topic!r} is not a ROS topic name (e.g. {EXAMPLE})')
    return Until(topic, key.strip(), names)


class EndCondition:
    """Whether the run's end condition has been met, and when the run is to end.

    until: the Until; grace: how long the run goes on after the message that met it [s].
    """

    def __init__(self, until: Until, grace: float):
        if not (math.isfinite(grace) and grace >= 0):
            raise ValueError(f'grace must be a finite number of seconds >= 0, got {grace}')
        self.until = until
        self.grace = grace
        self.met_ns = None  # the stamp of the message that met it [ns]
        self.met_steady = None  # the steady time it was taken at [s]
        self.said = None  # 'KEY=VALUE' of that message

    @property
    def met(self) -> bool:
        """Tell whether a message has met the condition."""
        return self.met_ns is not None

    def take(self, stamp_ns: int, statuses, steady: float) -> bool:
        """Take one message: its stamp and each status's {key: value}; True if it met it now.

        Only the first message that meets the condition counts; later ones change nothing.
        """
        if self.met:
            return False
        for values in statuses:
            value = values.get(self.until.key)
            if value in self.until.values:
                self.met_ns, self.met_steady = stamp_ns, steady
                self.said = f'{self.until.key}={value}'
                return True
        return False

    def due(self, clock_ns, steady: float) -> bool:
        """Tell whether the run is to end now.

        clock_ns: the run's newest sim time [ns], None without a /clock: the grace is then
        counted on the steady clock [s] from the moment the message was taken.
        """
        if not self.met:
            return False
        if clock_ns is not None:
            return clock_ns >= self.met_ns + round(self.grace * 1e9)
        return steady >= self.met_steady + self.grace

    def report(self) -> dict:
        """Return what the recorder's progress line says of it ({}: not met yet)."""
        if not self.met:
            return {}
        return {'t': self.met_ns * 1e-9, 'said': f'{self.until.topic}: {self.said}'}
