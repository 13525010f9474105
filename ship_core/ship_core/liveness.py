"""Liveness of a link: has the other side answered within a timeout? (wall time, no ROS).

Fault detection only, never control: a lockstep node that waits for an answer uses it to end
a run whose partner stopped answering, with a named cause, instead of waiting for ever.
"""

from typing import Optional


class Liveness:
    """Time since the last answer, against a timeout [s of a monotonic clock]."""

    def __init__(self, timeout: float):
        """Watch answers that must come at most timeout seconds apart."""
        self.timeout = timeout
        self.last: Optional[float] = None

    def answered(self, now: float) -> None:
        """Note an answer (or the start of the wait) at now."""
        self.last = now

    def silence(self, now: float) -> Optional[float]:
        """Return how long it has been silent when that exceeds the timeout, else None."""
        if self.last is None:
            return None
        quiet = now - self.last
        return quiet if quiet > self.timeout else None
