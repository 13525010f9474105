"""Pairing odometry with references, and the watchdog of a controller on the wall clock.

Pure Python, no ROS: stamps are integer nanoseconds; states and references are opaque values,
handed back as they came. The controller node decodes and checks the messages, asks a
pairing which (state, step, reference) to command, and asks the watchdog when to command zero
thrust; it logs and publishes what they decide.

Pairing odometry with a reference (the node's parameter ``mode``):

* ``lockstep`` (:class:`LockstepPairing`): odometry k is paired with the reference of the same
  stamp, whichever arrives first; nothing depends on arrival order or on the wall clock. The
  first of the two waits for the other. When, after a pair, more than :data:`MAX_WAITING`
  references wait, those older than the pair's stamp are dropped: their odometry was lost.
* ``realtime`` (SIL paced to the wall clock) and ``external`` (a real or emulated vessel on
  the wall clock), :class:`RealtimePairing`: each odometry sample is paired with the newest
  reference whose stamp is not later than its own, and answered at once. Odometry with no
  such reference, or with only one older than ``stale_timeout``, gets no command (counted as
  ``no_reference``), except while no reference has arrived yet (expected at start-up). A
  reference whose stamp is not later than the newest one held is dropped (counted as
  ``reference_out_of_order``).

Refused odometry (a sample the node decoded, stamp and all, but refused as not finite or not
possible; :meth:`LockstepPairing.refuse`, :meth:`RealtimePairing.refuse`, counted in
``refusals``, the node's ``refused_odometry``): in lockstep the plant waits for a command of
that very stamp, so the node answers it at once with zero thrust and status
:data:`REFUSED_ODOMETRY`, unpaired; its reference (waiting, or still to come) is dropped. In
``realtime`` and ``external`` it gets no command: the actuators keep the last one, and the
watchdog commands zero once no usable odometry came for ``stale_timeout``. A payload that
cannot be decoded has no stamp to answer and never reaches a pairing.

A pairing is done once it has paired, or refused the odometry of, the reference of the run's
last step (if the run has one).

Watchdog (:class:`Watchdog`, realtime and external; armed by the first command, quiet once
the pairing is done): a timer on the node's clock calls :meth:`Watchdog.tick` at the control
rate. When odometry last arrived longer than ``stale_timeout`` ago, the controller publishes a
zero command with status :data:`STALE_ODOMETRY`; else, when the newest reference's stamp is
older than ``stale_timeout``, with status :data:`STALE_REFERENCE`. Each change of status is
reported once (the node logs it) and counted (``stale_odometry``, ``stale_reference``); a
status holds until the law's next command, which :meth:`Watchdog.command` reports with the
number of zero commands since the status last changed.
"""

from collections import deque
from typing import Any, Deque, Dict, NamedTuple, Optional, Set, Tuple

#: Statuses of a command; the values of ship_interfaces/ControllerDiagnostics STATUS_*.
OK = 0  # the law's command for an odometry/reference pair
STALE_ODOMETRY = 1  # watchdog: no odometry for longer than stale_timeout
STALE_REFERENCE = 2  # watchdog: no reference newer than stale_timeout
REFUSED_ODOMETRY = 3  # lockstep: zero thrust answering a refused odometry sample
LAW_FAILED = 4  # zero thrust: the law gave no usable command for the pair

#: What is stale, per watchdog status (the count is ``'stale_' + STALE_WHAT[status]``).
STALE_WHAT = {STALE_ODOMETRY: 'odometry', STALE_REFERENCE: 'reference'}

#: Lockstep: references that may wait for their odometry before the lost ones are dropped.
MAX_WAITING = 1000

#: What to command: (state, step, reference) of one odometry sample and its reference.
Pair = Tuple[Any, int, Any]


class LockstepPairing:
    """Pair odometry and the reference of the same stamp, whichever arrives first."""

    def __init__(self, last_step: Optional[int] = None):
        """Make an empty pairing; last_step: step that ends the run (None: never done)."""
        self.last_step = last_step
        self.refs: Dict[int, Tuple[int, Any]] = {}  # stamp -> (step, reference) waiting
        self.states: Dict[int, Any] = {}  # stamp -> state waiting for its reference
        self.refused: Set[int] = set()  # stamps of refused odometry whose reference is to come
        self.commands = 0  # pairs made
        self.refusals = 0  # refused odometry samples
        self.zero_commands = 0  # refused odometry samples answered with zero thrust
        self.done = False
        self.counts: Dict[str, int] = {}  # (nothing is dropped but lost references)

    def refuse(self, ns: int) -> bool:
        """Take the refused odometry stamped ns; return True: answer it at once, zero thrust.

        Its reference is dropped, now or when it comes; the run is done if it is the last
        step's.
        """
        self.refusals += 1
        self.zero_commands += 1
        waiting = self.refs.pop(ns, None)
        if waiting is None:
            self.refused.add(ns)
        else:
            self._ended(waiting[0])
        return True

    def _ended(self, step: int) -> None:
        if self.last_step is not None and step >= self.last_step:
            self.done = True

    def odometry(self, ns: int, state: Any) -> Optional[Pair]:
        """Take the state stamped ns; return the pair to command, or None while it waits."""
        waiting = self.refs.pop(ns, None)
        if waiting is None:
            self.states[ns] = state
            return None
        step = waiting[0]
        self.commands += 1
        if len(self.refs) > MAX_WAITING:
            self.drop_before(ns)
        if self.last_step is not None and step >= self.last_step:
            self.done = True
        return state, step, waiting[1]

    def reference(self, ns: int, step: int, ref: Any) -> Optional[Pair]:
        """Take reference step stamped ns; return the pair to command, or None while it waits."""
        if ns in self.refused:  # its odometry was refused and answered already
            self.refused.discard(ns)
            self._ended(step)
            return None
        state = self.states.pop(ns, None)
        if state is None:
            self.refs[ns] = (step, ref)
            return None
        self.commands += 1
        if len(self.refs) > MAX_WAITING:
            self.drop_before(ns)
        if self.last_step is not None and step >= self.last_step:
            self.done = True
        return state, step, ref

    def drop_before(self, ns: int) -> None:
        """Drop the waiting references stamped before ns (their odometry was lost)."""
        for old in [t for t in self.refs if t < ns]:
            del self.refs[old]


class RealtimePairing:
    """Pair each odometry sample with the newest reference not later than it, at once."""

    def __init__(self, stale_ns: int, last_step: Optional[int] = None):
        """Make an empty pairing refusing references older than stale_ns nanoseconds."""
        self.stale_ns = stale_ns
        self.last_step = last_step
        self.queue: Deque[Tuple[int, int, Any]] = deque()  # (stamp, step, ref), oldest first
        self.odom_arrival: Optional[int] = None  # when the newest odometry arrived [ns]
        self.commands = 0  # pairs made
        self.refusals = 0  # refused odometry samples
        self.zero_commands = 0  # (refused odometry gets no command here)
        self.done = False
        self.counts = {'no_reference': 0, 'reference_out_of_order': 0}

    def refuse(self, ns: int) -> bool:
        """Take the refused odometry stamped ns; return False: it gets no command.

        The actuators keep the last command; the watchdog commands zero thrust once no usable
        odometry has come for stale_timeout (the arrival of refused odometry is not noted).
        """
        self.refusals += 1
        return False

    def odometry(self, ns: int, state: Any, arrival_ns: int) -> Optional[Pair]:
        """Take the state stamped ns, arrived at arrival_ns; return the pair to command or None.

        None: no reference is at most ``stale_ns`` older than ns and not later (counted as
        ``no_reference`` once any reference has arrived).
        """
        self.odom_arrival = arrival_ns
        q = self.queue
        while len(q) > 1 and q[1][0] <= ns:  # drop references newer ones replace
            q.popleft()
        if q and ns - self.stale_ns <= q[0][0] <= ns:
            step = q[0][1]
            self.commands += 1
            if self.last_step is not None and step >= self.last_step:
                self.done = True
            return state, step, q[0][2]
        if q or self.commands:  # (odometry before the reference's start is expected)
            self.counts['no_reference'] += 1
        return None

    def reference(self, ns: int, step: int, ref: Any) -> Optional[Pair]:
        """Take reference step stamped ns; return None (odometry is what gets answered).

        A reference not later than the newest one held is dropped and counted.
        """
        if self.queue and ns <= self.queue[-1][0]:
            self.counts['reference_out_of_order'] += 1
            return None
        self.queue.append((ns, step, ref))
        return None


class ZeroCommand(NamedTuple):
    """A watchdog's zero command: why, for which step, and whether the status just changed."""

    status: int  # STALE_ODOMETRY or STALE_REFERENCE
    step: int  # step of the newest reference (0 when there is none)
    age_ns: int  # age of what is stale [ns] (0: no reference at all)
    changed: bool  # a new status: the node logs it (see Watchdog.tick)


class Watchdog:
    """Decide when a controller on the wall clock commands zero thrust, and why."""

    def __init__(self, pairing: RealtimePairing, stale_ns: int):
        """Watch the odometry and references of pairing; stale after stale_ns nanoseconds."""
        self.pairing = pairing
        self.stale_ns = stale_ns
        self.status: Optional[int] = None  # status of the zero commands while they last
        self.zero_since_change = 0  # zero commands since status last changed
        self.zero_commands = 0  # zero commands in all
        self.counts = {'stale_odometry': 0, 'stale_reference': 0}

    def tick(self, now_ns: int) -> Optional[ZeroCommand]:
        """Return the zero command to publish at now_ns (node clock), or None for none.

        Its ``changed`` is true for the first zero command after a law's command, and when
        the status differs from the previous zero command's.
        """
        p = self.pairing
        if not p.commands or p.done:
            return None  # armed by the first command
        if now_ns - p.odom_arrival > self.stale_ns:
            status, age = STALE_ODOMETRY, now_ns - p.odom_arrival
        elif not p.queue or now_ns - p.queue[-1][0] > self.stale_ns:
            status = STALE_REFERENCE
            age = now_ns - p.queue[-1][0] if p.queue else 0
        else:
            return None
        changed = self.status != status
        if changed:
            self.counts['stale_' + STALE_WHAT[status]] += 1
            self.zero_since_change = 0
            self.status = status
        self.zero_since_change += 1
        self.zero_commands += 1
        return ZeroCommand(status, p.queue[-1][1] if p.queue else 0, age, changed)

    def command(self) -> Optional[int]:
        """Note a law's command; return the zero commands it ends (since the last change).

        None when no zero command preceded it.
        """
        if self.status is None:
            return None
        self.status = None
        return self.zero_since_change
