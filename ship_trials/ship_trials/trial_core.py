"""The trial node's core: a trial set read from YAML, and the trial run against a clock.

No ROS: :class:`TrialRunner` is what the node calls with plain numbers. It feeds
:class:`ship_core.trials.Trial` (the manoeuvres and their safety rules) and decides what the
node publishes:

* on each odometry sample, the command answering it (stamped like it) and the phases that
  started at it (each phase once, as it starts; the trial's end, ``done`` or ``aborted``,
  is a phase of the trial itself, manoeuvre -1);
* on the wall clock (``mode`` ``wall``), a watchdog on the steady clock: a tick converts the
  steady time since the newest odometry arrived into the odometry's time base and lets the
  trial machine judge the odometry's age (a stale or missing stream aborts with zero thrust);
  in lockstep (``mode`` ``lockstep``) sim time stands still while the plant waits for the
  command, so there is no watchdog;
* on the way out (Ctrl-C, shutdown), a zero command: always on the wall clock; in lockstep
  only when the last command sent was not zero already (the plant has stopped by then, and a
  command for no sample would break the controller contract).

Before the first odometry nothing is commanded and the trial has not started: the trial's
clock (its time limit) starts at the first sample.

A trial set file (YAML)::

    safety: {geofence_radius: 50.0, speed_max: 1.0, time_max: 600.0, odom_timeout: 0.5}
    manoeuvres:
      - {kind: speed_steps, forces: [10.5, 21.0], hold: 15.0}
      - {kind: zigzag, surge: 21.0, moment: 10.0, approach: 10.0, angle: 10.0, switches: 4}

Each manoeuvre's keys are the fields of :class:`ship_core.trials.Manoeuvre`, the safety's
those of :class:`ship_core.trials.Safety` (omitted: their defaults).
"""

from dataclasses import dataclass
import math
from pathlib import Path

from ship_core.config import ConfigError, from_dict, to_dict
from ship_core.trials import ABORTED, Command, DONE, Manoeuvre, Odometry, Safety, Trial

MODES = ('lockstep', 'wall')


@dataclass(frozen=True)
class TrialSet:
    """The manoeuvres sailed one after the other, and the rules that end the trial."""

    manoeuvres: tuple
    safety: Safety

    @property
    def longest(self) -> float:
        """Return the longest the manoeuvres can take [s] (zig-zags: their duration)."""
        return sum(m.approach * (m.kind != 'speed_steps') + m.hold * len(m.forces) +
                   (m.duration if m.kind != 'speed_steps' else 0.0) +
                   (m.release if m.kind == 'pullout' else 0.0) for m in self.manoeuvres)


def trial_set_of(data, where: str = 'trial set') -> TrialSet:
    """Return the TrialSet of plain data ({safety: {...}, manoeuvres: [{...}, ...]}).

    :raises ConfigError: naming the key that is wrong
    """
    if not isinstance(data, dict):
        raise ConfigError(f'{where}: expected a mapping with manoeuvres and safety, got '
                          f'{type(data).__name__}')
    unknown = sorted(set(data) - {'manoeuvres', 'safety'})
    if unknown:
        raise ConfigError(f'{where}: unknown key {unknown[0]!r} (expected manoeuvres, safety)')
    items = data.get('manoeuvres')
    if not isinstance(items, list) or not items:
        raise ConfigError(f'{where}: manoeuvres: expected a list of at least one manoeuvre')
    manoeuvres = []
    for i, item in enumerate(items):
        try:
            manoeuvres.append(from_dict(Manoeuvre, item, f'manoeuvres[{i}].'))
        except ConfigError as exc:
            raise ConfigError(f'{where}: {exc}') from None
    try:
        safety = from_dict(Safety, data.get('safety') or {}, 'safety.')
    except ConfigError as exc:
        raise ConfigError(f'{where}: {exc}') from None
    return TrialSet(tuple(manoeuvres), safety)


def load_trial_set(path) -> TrialSet:
    """Read a trial set file (YAML).

    :raises ConfigError: for a missing or unreadable file or a bad key, naming it
    """
    import yaml
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(f'trial set {str(path)!r}: cannot read it ({exc.strerror})') from None
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, 'problem_mark', None), 'line', None)
        at = f' at line {line + 1}' if line is not None else ''
        raise ConfigError(f'trial set {str(path)!r}: not valid YAML{at}') from None
    return trial_set_of(data, f'trial set {str(path)!r}')


def trial_set_dict(trials: TrialSet) -> dict:
    """Return the plain data of a trial set (what a trial set file holds)."""
    out = []
    for m in trials.manoeuvres:
        d = to_dict(m)
        d['forces'] = list(d['forces'])
        out.append(d)
    return {'safety': to_dict(trials.safety), 'manoeuvres': out}


@dataclass(frozen=True)
class PhaseStart:
    """A phase that started: what the node publishes on its phase topic."""

    stamp: float  # [s] in the odometry's time base: when it started
    manoeuvre: int  # index in the trial set (-1: the trial's own end)
    name: str  # the manoeuvre's name ('trial' for the end)
    phase: str  # approach, zig, zag, turn, release, step 1, ..., done, aborted
    tau_u: float  # [N] commanded in this phase
    tau_r: float  # [N m] commanded in this phase
    reason: str = ''  # why the trial ended (done and aborted only)


class TrialRunner:
    """One trial set run against odometry: the commands, the phases, the watchdog."""

    def __init__(self, trials: TrialSet, mode: str = 'lockstep'):
        if mode not in MODES:
            raise ConfigError(f'mode: must be one of {", ".join(MODES)}, got {mode!r}')
        self.trials = trials
        self.mode = mode
        self.trial = Trial(trials.manoeuvres, trials.safety)
        self._told = 0  # phases of trial.record already reported
        self._ended = False  # the trial's end was reported
        self._last = None  # (steady time of arrival [s], odometry stamp [s]) of the newest
        self.last_sent = None  # (tau_u, tau_r) of the last command the node sent

    @property
    def finished(self) -> bool:
        """Tell whether the trial is over (zero thrust from now on)."""
        return self.trial.finished

    def _phases(self, cmd: Command) -> list:
        out = []
        for p in self.trial.record[self._told:]:
            if p.manoeuvre >= 0:
                out.append(PhaseStart(p.start, p.manoeuvre, p.name, p.phase, p.tau_u,
                                      p.tau_r))
        self._told = len(self.trial.record)
        if cmd.finished and not self._ended:
            self._ended = True
            end = self.trial.record[-1].end if self.trial.record else math.nan
            if self.trial.aborted:
                end = self.trial.record[-1].start
            out.append(PhaseStart(end, -1, 'trial', ABORTED if self.trial.aborted else DONE,
                                  0.0, 0.0, self.trial.reason))
        return out

    def on_odometry(self, steady: float, odom: Odometry) -> tuple:
        """Return (Command, [PhaseStart]) answering one odometry sample.

        steady: the steady clock's time of its arrival [s]; the trial's time is the sample's
        stamp (in lockstep, sim time; on the wall clock, the vessel's time of the sample).
        """
        self._last = (steady, odom.stamp)
        cmd = self.trial.step(odom.stamp, odom)
        return cmd, self._phases(cmd)

    def on_tick(self, steady: float):
        """Return (stamp [s], Command, [PhaseStart]) of the watchdog, or None: nothing to send.

        Wall clock only, after the first odometry and while the trial runs: the trial's time
        now is the newest stamp plus the steady time since it arrived, so its age is judged
        by the trial machine. Something is sent only when that ends the trial.
        """
        if self.mode != 'wall' or self._last is None or self.trial.finished:
            return None
        arrived, stamp = self._last
        now = stamp + max(0.0, steady - arrived)
        cmd = self.trial.step(now, None)
        if not cmd.finished:
            return None
        return now, cmd, self._phases(cmd)

    def sent(self, tau_u: float, tau_r: float) -> None:
        """Note the command the node published."""
        self.last_sent = (tau_u, tau_r)

    def exit_stamp(self, steady: float):
        """Return the stamp [s] of the zero command on the way out, or None: send none.

        Ends the trial (stopped). The stamp: the trial's time now on the wall clock (the
        newest odometry's stamp before any came: 0), the newest stamp in lockstep.
        """
        if not self.trial.finished:
            now = self._now(steady)
            self.trial.stop(now if now is not None else 0.0, 'stopped on the way out')
        if self.mode == 'lockstep' and (self.last_sent is None or self.last_sent == (0.0, 0.0)):
            return None
        now = self._now(steady)
        return now if now is not None else 0.0

    def _now(self, steady: float):
        if self._last is None:
            return None
        arrived, stamp = self._last
        return stamp + (max(0.0, steady - arrived) if self.mode == 'wall' else 0.0)
