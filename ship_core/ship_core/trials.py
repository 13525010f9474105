"""Open-loop manoeuvring trials: a state machine fed with (t, odometry), answering a wrench.

The standard manoeuvres of sea trials (IMO MSC.137(76), ITTC 7.5-04-02-01), commanded as a
surge force and a yaw moment, with no controller in the loop:

* ``speed_steps``: surge forces held ``hold`` s each, no yaw moment;
* ``turn``: an approach at the surge force for ``approach`` s, then the yaw moment held for
  ``duration`` s (a turning circle; ``moment`` < 0 turns to starboard);
* ``zigzag``: the approach, whose last heading is the base course; then the yaw moment
  ``moment``, whose sign is switched each time the heading passes ``angle`` degrees from the
  base course towards the side it turns to (zig-zag 10/10, 20/20: the moment's size stands
  for the rudder angle); the manoeuvre ends after ``switches`` switches, or ``duration`` s
  after the approach, whichever is first;
* ``pullout``: the approach, the yaw moment for ``duration`` s (into a steady turn), then no
  moment for ``release`` s (the yaw rate decays to 0 for a stable hull).

The safety rules a skipper requires are the machine's own: a geofence radius around the
first position, a speed limit over ground, a time limit of the whole trial and a deadline on
the odometry's age. Breaking one aborts the trial; every way out (aborted, finished, or
stopped) answers a zero wrench from then on. Each manoeuvre's phases, with their start and
end times and the zig-zag's switch times, are kept as a record (:attr:`Trial.record`).

No ROS and no numerics beyond the standard library: a boat-side node feeds :meth:`Trial.step`
from its odometry and publishes what it answers.
"""

from dataclasses import dataclass
import math

from ship_core.config import ConfigError, param, validate

KINDS = ('speed_steps', 'turn', 'zigzag', 'pullout')

#: The phases a trial reports besides a manoeuvre's own.
WAITING, DONE, ABORTED = 'waiting', 'done', 'aborted'


@dataclass(frozen=True)
class Manoeuvre:
    """One standard manoeuvre (see the module's docstring for each kind's fields)."""

    kind: str = param('turn', 'which manoeuvre', choices=KINDS)
    surge: float = param(0.0, 'surge force of the approach and the manoeuvre', 'N')
    moment: float = param(0.0, 'yaw moment of the turn (> 0 to port)', 'N m')
    approach: float = param(30.0, 'straight approach before the moment is applied', 's',
                            ge=0.0)
    duration: float = param(120.0, 'how long the moment is held (zigzag: at most)', 's',
                            gt=0.0)
    angle: float = param(10.0, 'zigzag: heading change from the base course that switches '
                         'the moment', 'deg', gt=0.0, lt=180.0)
    switches: int = param(5, 'zigzag: switches of the moment before it ends', ge=1, le=100)
    release: float = param(60.0, 'pullout: time with no moment after the turn', 's', gt=0.0)
    forces: tuple = param((), 'speed_steps: the surge forces [N], held in turn')
    hold: float = param(30.0, 'speed_steps: how long each force is held', 's', gt=0.0)

    def __post_init__(self):
        validate(self)
        forces = tuple(float(f) for f in self.forces)
        if not all(math.isfinite(f) for f in forces):
            raise ConfigError(f'forces: expected finite numbers, got {self.forces!r}')
        object.__setattr__(self, 'forces', forces)
        if self.kind == 'speed_steps' and not forces:
            raise ConfigError('forces: speed_steps need at least one surge force')
        if self.kind != 'speed_steps' and self.moment == 0.0:
            raise ConfigError(f'moment: a {self.kind} needs a non-zero yaw moment')

    @property
    def name(self) -> str:
        """Return a short name: 'zigzag 10/10', 'turn port', 'speed steps' ..."""
        side = 'port' if self.moment > 0 else 'starboard'
        if self.kind == 'zigzag':
            return f'zigzag {self.angle:g}/{self.angle:g} {side} first'
        if self.kind == 'speed_steps':
            return 'speed steps'
        return f'{self.kind} {side}'


@dataclass(frozen=True)
class Safety:
    """The rules that end a trial with zero thrust."""

    geofence_radius: float = param(100.0, 'largest distance from the first position', 'm',
                                   gt=0.0)
    speed_max: float = param(5.0, 'largest speed over ground', 'm/s', gt=0.0)
    time_max: float = param(3600.0, 'longest trial, from its first step', 's', gt=0.0)
    odom_timeout: float = param(0.5, 'largest age of the odometry', 's', gt=0.0)

    def __post_init__(self):
        validate(self)


@dataclass(frozen=True)
class Odometry:
    """One odometry sample: its stamp, the pose in odom and the body velocities over ground."""

    stamp: float
    x: float
    y: float
    psi: float
    u: float
    v: float
    r: float


@dataclass
class Phase:
    """One phase of one manoeuvre as it was run: where it started and ended [s]."""

    manoeuvre: int  # its index in the trial's list (-1: the trial's own phases)
    name: str  # the manoeuvre's name
    phase: str  # approach, turn, zig, zag, release, step 1 ...
    start: float
    end: float = math.nan
    tau_u: float = 0.0
    tau_r: float = 0.0


@dataclass(frozen=True)
class Command:
    """What a step answers: the wrench to command and where the trial is."""

    tau_u: float
    tau_r: float
    manoeuvre: int  # index of the running manoeuvre, -1 when none runs
    phase: str
    finished: bool = False  # done or aborted: the wrench is zero from now on
    reason: str = ''  # why it ended ('' while it runs)


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class Trial:
    """A list of manoeuvres run one after the other under one set of safety rules."""

    def __init__(self, manoeuvres, safety: Safety = Safety()):
        self.manoeuvres = tuple(manoeuvres)
        if not self.manoeuvres:
            raise ConfigError('manoeuvres: a trial needs at least one manoeuvre')
        for m in self.manoeuvres:
            if not isinstance(m, Manoeuvre):
                raise ConfigError(f'manoeuvres: expected Manoeuvre records, got {m!r}')
        self.safety = safety
        self.record = []  # [Phase], in the order they ran
        self.switch_times = {}  # manoeuvre index -> [t of each zig-zag switch]
        self.t0 = None  # time of the first step
        self.origin = None  # (x, y) of the first odometry
        self.reason = ''
        self._finished = False
        self._last = None  # the latest odometry
        self._index = -1
        self._phase = WAITING
        self._phase_start = None
        self._base = 0.0  # zig-zag base course
        self._sign = 1.0
        self._switches = 0
        self._psi_prev = None
        self._heading = 0.0  # heading change from the base course, continuous

    @property
    def finished(self) -> bool:
        """Tell whether the trial is over (done or aborted): it answers zero from now on."""
        return self._finished

    @property
    def aborted(self) -> bool:
        """Tell whether a safety rule (or stop()) ended the trial."""
        return self._finished and self._phase == ABORTED

    def stop(self, t: float, reason: str = 'stopped') -> Command:
        """End the trial now (an operator's stop); answer the zero wrench."""
        return self._abort(t, reason)

    def step(self, t: float, odom) -> Command:
        """Return the command at time t [s] given the latest odometry.

        odom: an :class:`Odometry` (its stamp tells its age), or None when there is no new
        one (the last one given is used; before the first, the trial waits with zero thrust
        for at most the odometry timeout).
        """
        if self._finished:
            return self._zero()
        if not math.isfinite(t):
            return self._abort(t if self.t0 is None else self.t0, f'time {t!r} is not finite')
        if self.t0 is None:
            self.t0 = t
        if odom is None:
            odom = self._last
        reason = self._unsafe(t, odom)
        if reason:
            return self._abort(t, reason)
        if odom is None:  # waiting for the first odometry: no thrust
            return Command(0.0, 0.0, -1, WAITING)
        self._last = odom
        if self._index < 0:
            self._start(0, t, odom)
        return self._run(t, odom)

    # --- safety -------------------------------------------------------------------------
    def _unsafe(self, t: float, odom) -> str:
        s = self.safety
        if t - self.t0 > s.time_max:
            return f'time limit: {t - self.t0:.1f} s > {s.time_max:g} s'
        if odom is None:
            if t - self.t0 > s.odom_timeout:
                return f'no odometry for {t - self.t0:.3g} s (> {s.odom_timeout:g} s)'
            return ''
        values = (odom.stamp, odom.x, odom.y, odom.psi, odom.u, odom.v, odom.r)
        if not all(math.isfinite(v) for v in values):
            return 'odometry is not finite'
        age = t - odom.stamp
        if age > s.odom_timeout:
            return f'stale odometry: {age:.3g} s old (> {s.odom_timeout:g} s)'
        if self.origin is None:
            self.origin = (odom.x, odom.y)
        dist = math.hypot(odom.x - self.origin[0], odom.y - self.origin[1])
        if dist > s.geofence_radius:
            return f'geofence: {dist:.1f} m from the start (> {s.geofence_radius:g} m)'
        speed = math.hypot(odom.u, odom.v)
        if speed > s.speed_max:
            return f'speed limit: {speed:.3g} m/s (> {s.speed_max:g} m/s)'
        return ''

    # --- the machine --------------------------------------------------------------------
    def _zero(self) -> Command:
        return Command(0.0, 0.0, -1, self._phase, True, self.reason)

    def _abort(self, t: float, reason: str) -> Command:
        self._close(t)
        self._finished, self._phase, self.reason = True, ABORTED, reason
        self.record.append(Phase(-1, 'trial', ABORTED, t, t))
        return self._zero()

    def _close(self, t: float):
        if self.record and math.isnan(self.record[-1].end):
            self.record[-1].end = t

    def _enter(self, t: float, phase: str, tau_u: float, tau_r: float):
        self._close(t)
        m = self.manoeuvres[self._index]
        self._phase, self._phase_start = phase, t
        self.record.append(Phase(self._index, m.name, phase, t, math.nan, tau_u, tau_r))

    def _start(self, index: int, t: float, odom):
        if index >= len(self.manoeuvres):
            self._close(t)
            self._finished, self._phase, self.reason = True, DONE, 'done'
            self._index = -1
            return
        self._index = index
        m = self.manoeuvres[index]
        if m.kind == 'speed_steps':
            self._enter(t, 'step 1', m.forces[0], 0.0)
        elif m.approach > 0.0:
            self._enter(t, 'approach', m.surge, 0.0)
        else:
            self._begin_turn(t, odom)

    def _begin_turn(self, t: float, odom):
        m = self.manoeuvres[self._index]
        self._turn_start = t
        if m.kind == 'zigzag':
            self._base = odom.psi
            self._psi_prev = odom.psi
            self._heading = 0.0
            self._sign = 1.0
            self._switches = 0
            self.switch_times[self._index] = []
            self._enter(t, 'zig', m.surge, m.moment)
        else:
            self._enter(t, 'turn', m.surge, m.moment)

    def _run(self, t: float, odom) -> Command:
        m = self.manoeuvres[self._index]
        elapsed = t - self._phase_start
        if m.kind == 'speed_steps':
            i = int(self._phase.split()[1]) - 1
            if elapsed >= m.hold:
                if i + 1 < len(m.forces):
                    self._enter(t, f'step {i + 2}', m.forces[i + 1], 0.0)
                else:
                    return self._next(t, odom)
        elif self._phase == 'approach':
            if elapsed >= m.approach:
                self._begin_turn(t, odom)
        elif m.kind == 'zigzag':
            self._heading += _wrap(odom.psi - self._psi_prev)
            self._psi_prev = odom.psi
            limit = math.radians(m.angle)
            side = math.copysign(1.0, m.moment) * self._sign  # the side it turns to
            if side * self._heading >= limit:
                self._switches += 1
                self.switch_times[self._index].append(t)
                if self._switches >= m.switches:
                    return self._next(t, odom)
                self._sign = -self._sign
                self._enter(t, 'zig' if self._sign > 0 else 'zag', m.surge,
                            self._sign * m.moment)
            elif t - self._turn_start >= m.duration:
                return self._next(t, odom)
        elif self._phase == 'turn':
            if elapsed >= m.duration:
                if m.kind == 'pullout':
                    self._enter(t, 'release', m.surge, 0.0)
                else:
                    return self._next(t, odom)
        elif self._phase == 'release' and elapsed >= m.release:
            return self._next(t, odom)
        return self._command()

    def _next(self, t: float, odom) -> Command:
        self._start(self._index + 1, t, odom)
        if self._finished:
            return self._zero()
        return self._command()

    def _command(self) -> Command:
        p = self.record[-1]
        return Command(p.tau_u, p.tau_r, self._index, self._phase)

    def phases(self, index: int) -> list:
        """Return the recorded phases of the manoeuvre at index."""
        return [p for p in self.record if p.manoeuvre == index]
