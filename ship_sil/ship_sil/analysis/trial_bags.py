"""Trial bags: a trial node's odometry, commands and phases, on a uniform grid, per manoeuvre.

A bag of ``scripts/run_trial.py`` (or of any run with the trial node, ship_trials) holds the
odometry, the commands answering it (stamped like it) and the trial's phases
(``trial/phase``, one message as each phase starts). What the fit needs
(:class:`ship_sil.analysis.identify.Recording`) is uniform samples of one manoeuvre with the
wrench that acted over each period. A lockstep bag is uniform already. A bag against a
vessel (the wall clock) is not: the driver's stamps are irregular and samples drop out. It
is resampled onto a uniform grid of its median period: the pose (x, y, the unwrapped
heading) and the velocities interpolated linearly between the samples around each grid
time, the command held from its stamp until the next one (what the vessel got: the
latency from the odometry to the command is not known to the bag and is taken as 0). A gap
between two odometry samples longer than ``max_gap`` is refused, in one line naming it:
an interpolation over it would invent the motion.

Each manoeuvre is the span from its first phase to the next manoeuvre's (or the trial's
end); a manoeuvre that a safety rule cut short (the trial aborted in it) is left out.

A bag of a vessel with thrusters also holds what they were told, ``thrusters/setpoint``
(sensor_msgs/JointState, one message per period stamped at its start: ship_plant.plant_node).
Its entries are kept on the grid as the commands are, held from their stamp: each
thruster's input (``velocity``) and each ``<name>/angle`` entry's angle (``position``), NaN
before the first setpoint; :mod:`ship_sil.analysis.actuator_wrench` makes the wrench of
them.
"""

from dataclasses import dataclass, field
import math
from pathlib import Path

import numpy as np
from ship_core.config import ConfigError
from ship_sil import yaml_io
from ship_sil.analysis.identify import Recording
from ship_sil.analysis.metrics import VISUAL_TYPES, yaw_of
from ship_sil.bags.mcap_io import bag_metadata, BagError, stream_messages

PHASE_TOPIC = 'trial/phase'
ODOM_TOPIC = 'odom'
COMMAND_TOPIC = 'cmd_wrench'
SETPOINT_TOPIC = 'thrusters/setpoint'
#: The longest gap between two odometry samples that the resampling bridges [s].
MAX_GAP = 0.5
#: Stamps within this fraction of the period of the grid are taken as on it.
ON_GRID = 1e-6
#: A phase's start and a grid time this fraction of a period apart are the same time.
SAME_TIME = 1e-4


@dataclass(frozen=True)
class BagPhase:
    """One phase of a trial as its node published it (times [s] from the first odometry)."""

    t: float
    manoeuvre: int  # index in the trial set (-1: the trial's end)
    name: str
    phase: str
    tau_u: float
    tau_r: float
    reason: str = ''


@dataclass
class TrialBag:
    """A trial bag on a uniform grid: t [s] from its first odometry sample."""

    bag: Path
    t: np.ndarray
    state: np.ndarray  # (n, 6): x, y, psi (unwrapped), u, v, r over ground
    tau: np.ndarray  # (n, 2): tau_u, tau_r acting from t[i] to t[i + 1] (n, 3: and tau_v)
    phases: list
    period: float
    resampled: bool  # the stamps were not uniform (a wall-clock bag): resampled
    dropped: int  # odometry samples missing from the grid (bridged by the interpolation)
    scenario: dict = field(default_factory=dict)
    mode: str = ''  # the run's time base: lockstep, realtime or external (a vessel)
    setpoints: np.ndarray = None  # (n, k): the thrusters/setpoint entries held (None: none)
    setpoint_names: tuple = ()  # the names of those entries
    plant: str = 'sim'  # the run's plant: sim (the SIL's), external or another's command

    @property
    def end(self):
        """Return the trial's end phase (done or aborted), or None when the bag has none."""
        return next((p for p in self.phases if p.manoeuvre < 0), None)


def _phase_of(msg, t0_ns: int) -> BagPhase:
    status = msg.status[0]
    values = {kv.key: kv.value for kv in status.values}
    ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
    return BagPhase((ns - t0_ns) * 1e-9, int(values['manoeuvre']), values['name'],
                    values['phase'], float(values['tau_u_N']), float(values['tau_r_Nm']),
                    values.get('reason', ''))


def read_trial_bag(bag, max_gap: float = MAX_GAP) -> TrialBag:
    """Read a trial bag and put it on a uniform grid.

    :raises BagError: a bag that is not readable, or lacks odometry, commands or phases
    :raises ConfigError: odometry with a gap longer than max_gap [s]
    """
    bag = Path(bag)
    odom, cmds, phases, setpoints, names = {}, {}, [], {}, None
    for topic, _, msg in stream_messages(bag, skip_types=VISUAL_TYPES):
        if msg is None:
            continue
        if topic.endswith('/' + ODOM_TOPIC):
            p, tw = msg.pose.pose, msg.twist.twist
            ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            odom[ns] = (p.position.x, p.position.y, yaw_of(p.orientation), tw.linear.x,
                        tw.linear.y, tw.angular.z)
        elif topic.endswith('/' + COMMAND_TOPIC):
            ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            cmds[ns] = (msg.wrench.force.x, msg.wrench.torque.z)
        elif topic.endswith('/' + PHASE_TOPIC) and msg.status:
            phases.append(msg)
        elif topic.endswith('/' + SETPOINT_TOPIC):
            names = _setpoint_names(msg, names, bag)
            ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            pos = msg.position if len(msg.position) else np.zeros(len(names))
            setpoints[ns] = [float(p if n.endswith('/angle') else v)
                             for n, v, p in zip(names, msg.velocity, pos)]
    for what, data, topic in (('odometry', odom, ODOM_TOPIC), ('commands', cmds, COMMAND_TOPIC)):
        if len(data) < 3:
            raise BagError(f'{bag}: {len(data)} messages of {what} ({topic}); a trial bag '
                           f'needs its odometry and the commands answering it')
    if not phases:
        raise BagError(f'{bag}: no trial phases ({PHASE_TOPIC}); record the phases of the '
                       f'trial node (scripts/run_trial.py does)')
    stamps = np.array(sorted(odom), dtype=np.int64)
    t0 = int(stamps[0])
    t = (stamps - t0) * 1e-9
    state = np.array([odom[int(k)] for k in stamps])
    state[:, 2] = np.unwrap(state[:, 2])
    ct = np.array(sorted(cmds), dtype=np.int64)
    tau = np.array([cmds[int(k)] for k in ct])
    grid, state_g, tau_g, resampled, dropped = resample(t, state, (ct - t0) * 1e-9, tau,
                                                        max_gap, str(bag))
    period = float(np.median(np.diff(grid)))
    held_setpoints = None
    if setpoints:
        st = np.array(sorted(setpoints), dtype=np.int64)
        held_setpoints = held(grid, period, (st - t0) * 1e-9,
                              np.array([setpoints[int(k)] for k in st]), math.nan)
    custom = bag_metadata(bag)
    scenario = yaml_io.load(custom['scenario']) if 'scenario' in custom else {}
    return TrialBag(bag, grid, state_g, tau_g, [_phase_of(m, t0) for m in phases],
                    period, resampled, dropped, scenario or {}, custom.get('mode', ''),
                    held_setpoints, tuple(names or ()), custom.get('plant', 'sim'))


def _setpoint_names(msg, names, bag) -> list:
    """Return the entries of a thrusters/setpoint message, refusing a change or a short one."""
    now = list(msg.name)
    if names is not None and now != names:
        raise BagError(f'{bag}: the entries of {SETPOINT_TOPIC} change from '
                       f'{", ".join(names)} to {", ".join(now)}')
    if len(msg.velocity) != len(now) or len(msg.position) not in (0, len(now)):
        raise BagError(f'{bag}: a {SETPOINT_TOPIC} message has {len(now)} names but '
                       f'{len(msg.velocity)} velocities and {len(msg.position)} positions')
    return now


def resample(t: np.ndarray, state: np.ndarray, cmd_t: np.ndarray, cmd: np.ndarray,
             max_gap: float = MAX_GAP, where: str = 'odometry') -> tuple:
    """Return (grid, state, command, resampled, dropped) on a uniform grid.

    t: the odometry's times [s], increasing; state: (n, 6) with a continuous heading;
    cmd_t, cmd: the commands' times [s] and (tau_u, tau_r). The grid's period is the median
    step of t, refined over the whole span; samples on that grid are taken as they are. The
    command at a grid time is the newest one stamped no later than it (zero before the
    first). dropped: grid times with no sample of their own within half a period.

    :raises ConfigError: a step of t longer than max_gap [s], naming where it is
    """
    dt = np.diff(t)
    if not np.all(dt > 0):
        raise ConfigError(f'{where}: odometry stamps do not increase')
    big = np.nonzero(dt > max_gap)[0]
    if len(big):
        i = int(big[np.argmax(dt[big])])
        raise ConfigError(f'{where}: the odometry has a gap of {dt[i]:.3g} s at t = '
                          f'{t[i]:.2f} s (longer than {max_gap:g} s); cut the bag there or '
                          f'raise --max-gap')
    # the median step, refined over the whole span: each step counted as the whole number of
    # periods it is nearest to (a dropped sample makes a step of two)
    period = float(np.median(dt))
    period = float((t[-1] - t[0]) / np.sum(np.maximum(1, np.round(dt / period))))
    n = int(math.floor((t[-1] - t[0]) / period + ON_GRID)) + 1
    grid = t[0] + period * np.arange(n)
    on_grid = len(t) == n and np.all(np.abs(t - grid) <= ON_GRID * period)
    if on_grid:
        out = state.copy()
        dropped = 0
    else:
        out = np.column_stack([np.interp(grid, t, state[:, j]) for j in range(state.shape[1])])
        nearest = np.searchsorted(t, grid)
        lo = np.abs(t[np.clip(nearest - 1, 0, len(t) - 1)] - grid)
        hi = np.abs(t[np.clip(nearest, 0, len(t) - 1)] - grid)
        dropped = int(np.sum(np.minimum(lo, hi) > 0.5 * period))
    return grid, out, held(grid, period, cmd_t, cmd), not on_grid, dropped


def held(grid: np.ndarray, period: float, t: np.ndarray, values: np.ndarray,
         before: float = 0.0) -> np.ndarray:
    """Return the newest of values (rows, stamped t [s]) no later than each grid time.

    before: the value at the grid times before the first stamp. A stamp within SAME_TIME
    periods after a grid time counts as on it (float stamps).
    """
    idx = np.searchsorted(t, grid + SAME_TIME * period, side='right') - 1
    return np.where(idx[:, None] >= 0, values[np.clip(idx, 0, None)], before)


def manoeuvres(tb: TrialBag) -> list:
    """Return [(Recording, [BagPhase])] of each manoeuvre that ran to its end.

    A manoeuvre's samples are those from its first phase's start up to the next
    manoeuvre's (or the trial's end); one cut short by the trial's abort is left out.
    """
    starts = {}
    for p in tb.phases:
        if p.manoeuvre >= 0:
            starts.setdefault(p.manoeuvre, p.t)
    end = tb.end
    order = sorted(starts)
    out = []
    for k, i in enumerate(order):
        a = starts[i]
        if k + 1 < len(order):
            b = starts[order[k + 1]]
        elif end is not None and end.phase == 'done':
            b = end.t
        else:
            continue  # aborted in it, or the bag ends before it did
        if end is not None and end.phase != 'done' and end.t <= b:
            continue
        sel = (tb.t >= a - SAME_TIME * tb.period) & (tb.t < b - SAME_TIME * tb.period)
        if sel.sum() < 3:
            continue
        s, tau = tb.state[sel], tb.tau[sel]
        phases = [p for p in tb.phases if p.manoeuvre == i]
        rec = Recording(phases[0].name, tb.t[sel], s[:, 0], s[:, 1], s[:, 2], s[:, 3],
                        s[:, 4], s[:, 5], tau[:, 0], tau[:, 1],
                        tau[:, 2] if tau.shape[1] > 2 else None)
        out.append((rec, phases))
    return out
