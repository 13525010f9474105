"""Metrics of a run computed from its bag alone (no ROS needed).

When the bag holds the plant's ground truth (``odom/ground_truth``, recorded when the odometry
is noisy or drops samples), errors are those of the true state; otherwise of the odometry.

The heading error is judged against the heading the law tracked: a law that crabs (the robust
law, whose bag has ``controller/estimate``, ship_interfaces/ControllerEstimate) holds a
heading off the planner's on purpose, to make good its track through a current, so its
heading error is |wrap(psi - crab_yaw)|, the ship against the law's own heading reference at
that command (:attr:`Run.heading_reference`); the error against the planner's heading is
kept as well (``planner_heading_*``). Any other run (the paper's law, a controller of another
project) is judged against the planner's heading, as before.

:func:`load_run` turns a bag into aligned arrays (one row per commanded odometry sample,
with the reference the controller paired it with); :func:`metrics` computes what
``analyze_bag.py`` writes to metrics.json. Errors are computed from the recorded odometry
and reference, not taken from the controller's diagnostics, so a bag from any controller
(or a real vessel) is analysed the same way.
"""

from array import array
from dataclasses import dataclass
import math
from pathlib import Path

import numpy as np
from ship_core.frames import yaw_from_quaternion
from ship_sil import yaml_io
from ship_sil.analysis.mission import mission_metrics, route_path_of, track_errors
from ship_sil.analysis.tracking import heading_errors, settling_time
from ship_sil.bags.mcap_io import bag_metadata, BagError, stream_messages

#: Topic suffixes a bag must have to be analysed, and those used when present.
REQUIRED = ('odom', 'reference', 'cmd_wrench')
OPTIONAL = ('controller/diagnostics', '/clock', 'odom/ground_truth', 'controller/estimate')


def find_topic(topics, suffix: str, required: bool = True):
    """Return the one topic of a bag whose name ends with suffix (None if optional)."""
    hits = [t for t in topics if t == suffix or t.endswith('/' + suffix.lstrip('/'))]
    if len(hits) == 1:
        return hits[0]
    if not hits and not required:
        return None
    raise BagError(f'the bag has {len(hits)} topics named *{suffix} where one is needed '
                   f'(topics: {", ".join(sorted(topics)) or "none"})')


@dataclass
class Run:
    """A recorded run as arrays, one row per control step (stamps common to all topics)."""

    bag: Path
    scenario: dict
    t: np.ndarray  # [s] from reference sample 0
    state: np.ndarray  # x, y, psi, u, v, r
    ref: np.ndarray  # x_r, y_r, psi_r, u_r, v_r, r_r, tau_ur, tau_rr
    cmd: np.ndarray  # tau_u, tau_r
    diag: np.ndarray  # x_e, y_e, psi_e, z_u, z_v, z_r, v4, saturated (NaN if not recorded)
    stamps: dict  # topic -> sorted log times [s]
    truth: np.ndarray = None  # the true state where the bag has odom/ground_truth, else None
    controller: str = ''  # which controller ran (controller_label), '' when not known
    #: The heading [rad] the law itself tracked at each row, for a law that crabs (the robust
    #: law: controller/estimate's crab_yaw at the row's stamp; NaN where it has none, e.g.
    #: before the law's first command); None when the run has none (the paper's law).
    heading_reference: np.ndarray = None

    @property
    def true_state(self) -> np.ndarray:
        """Return the true state where recorded (noisy odometry), else the odometry."""
        return self.truth if self.truth is not None else self.state

    @property
    def position_error(self) -> np.ndarray:
        """Return the true |(x - x_r, y - y_r)| [m] (from the odometry without ground truth)."""
        s = self.true_state
        return np.hypot(s[:, 0] - self.ref[:, 0], s[:, 1] - self.ref[:, 1])

    @property
    def crabs(self) -> bool:
        """Return whether the law tracked a heading of its own (heading_reference)."""
        return self.heading_reference is not None

    @property
    def tracked_heading(self) -> np.ndarray:
        """Return the heading reference the ship is judged against [rad], row by row.

        The law's own (heading_reference) where it has one, else the planner's psi_r.
        """
        if self.heading_reference is None:
            return self.ref[:, 2]
        return np.where(np.isnan(self.heading_reference), self.ref[:, 2],
                        self.heading_reference)

    @property
    def heading_error(self) -> np.ndarray:
        """Return the true |wrap(psi - tracked_heading)| [rad]: the error that is judged.

        Against the planner's psi_r for a law that tracks it (the paper's), against the law's
        own heading reference for a law that crabs (from the odometry without ground truth).
        """
        return heading_errors(self.true_state[:, 2], self.tracked_heading)

    @property
    def planner_heading_error(self) -> np.ndarray:
        """Return the true |wrap(psi - psi_r)| [rad] against the planner's heading."""
        return heading_errors(self.true_state[:, 2], self.ref[:, 2])


#: Message types of the bag whose contents the analysis does not read (the live view's: only
#: their stamps, for the topic statistics).
VISUAL_TYPES = ('nav_msgs/msg/Path', 'visualization_msgs/msg/MarkerArray')


def yaw_of(q) -> float:
    """Return the yaw of a geometry_msgs/Quaternion (ship_core.frames)."""
    return yaw_from_quaternion(q.x, q.y, q.z, q.w)


def _numbers(msg):
    """Return the numbers of a message that the analysis uses, or None for its stamp only."""
    if hasattr(msg, 'crab_yaw'):  # ControllerEstimate: the law's own heading reference
        return (msg.crab_yaw,)
    if hasattr(msg, 'twist') and hasattr(msg, 'pose'):  # nav_msgs/Odometry: (x, y, yaw, u, v, r)
        p, t = msg.pose.pose, msg.twist.twist
        return (p.position.x, p.position.y, yaw_of(p.orientation), t.linear.x, t.linear.y,
                t.angular.z)
    if hasattr(msg, 'wrench'):  # geometry_msgs/WrenchStamped: (tau_u, tau_r)
        return msg.wrench.force.x, msg.wrench.torque.z
    if hasattr(msg, 'x_e'):  # ControllerDiagnostics
        return (msg.x_e, msg.y_e, msg.psi_e, msg.z_u, msg.z_v, msg.z_r, msg.v4,
                float(msg.saturated))
    if hasattr(msg, 'tau_u'):  # ReferenceState: (x, y, yaw, u, v, r, tau_u, tau_r, step)
        return msg.x, msg.y, msg.yaw, msg.u, msg.v, msg.r, msg.tau_u, msg.tau_r, msg.step
    return None


class _Columns:
    """One topic as it is read: stamps and rows of numbers in compact arrays."""

    def __init__(self):
        self.stamps = array('q')
        self.values = array('d')
        self.width = 0

    def add(self, ts: int, numbers) -> None:
        self.stamps.append(ts)
        if numbers is not None:
            self.width = len(numbers)
            self.values.extend(numbers)

    def arrays(self) -> tuple:
        """Return (stamps ns, rows) as numpy arrays."""
        stamps = np.frombuffer(self.stamps, dtype=np.int64) if self.stamps else \
            np.empty(0, dtype=np.int64)
        if not self.width:  # a topic of stamps only
            return stamps, np.empty((len(stamps), 0))
        return stamps, np.frombuffer(self.values, dtype=float).reshape(-1, self.width)


def _at(stamps: np.ndarray, rows: np.ndarray, keys: np.ndarray):
    """Return the rows stamped keys, or None when one of keys has none."""
    idx = np.searchsorted(stamps, keys)
    idx = np.minimum(idx, len(stamps) - 1) if len(stamps) else idx
    if not len(stamps) or not np.array_equal(stamps[idx], keys):
        return None
    return rows[idx]


def load_run(bag: Path) -> Run:
    """Read a bag into a Run, streamed: a few numbers per message, so long bags fit.

    :raises BagError: when bag is not a bag or lacks odometry, reference or commands
    """
    bag = Path(bag)
    cols = {}
    for topic, ts, msg in stream_messages(bag, announce=True, skip_types=VISUAL_TYPES):
        c = cols.get(topic) or cols.setdefault(topic, _Columns())
        if ts is not None:  # (a topic's announcement has none)
            c.add(ts, _numbers(msg) if msg is not None else None)
    names = {s: find_topic(cols, s) for s in REQUIRED}
    names.update({s: find_topic(cols, s, required=False) for s in OPTIONAL})
    data = {s: _sorted(*cols[t].arrays()) for s, t in names.items() if t}
    (odom_t, odom), (ref_t, ref), (cmd_t, cmd) = (data[s] for s in REQUIRED)
    # Each commanded odometry sample with the newest reference not later than it: the rule of
    # the controller (the same stamp in lockstep; an external vessel stamps its own times).
    answered = np.intersect1d(odom_t, cmd_t)
    idx = np.searchsorted(ref_t, answered, side='right') - 1
    keys, ref_of = answered[idx >= 0], idx[idx >= 0]
    if not len(keys):
        raise BagError(f'{bag}: no control step has odometry, reference and command together')
    state, cmds = _at(odom_t, odom, keys), _at(cmd_t, cmd, keys)
    refs = ref[ref_of, :8]
    diags = np.full((len(keys), 8), math.nan)
    if 'controller/diagnostics' in data:
        diag_t, diag = data['controller/diagnostics']
        found = np.isin(keys, diag_t)
        if found.any():
            diags[found] = _at(diag_t, diag, keys[found])
    truth = _at(*data['odom/ground_truth'], keys) if 'odom/ground_truth' in data else None
    heading_ref = None
    if 'controller/estimate' in data and data['controller/estimate'][1].shape[1]:
        # A law that crabs: its heading reference at each command (crab_yaw).
        heading_ref = np.full(len(keys), math.nan)
        est_t, est = data['controller/estimate']
        found = np.isin(keys, est_t)
        if found.any():
            heading_ref[found] = _at(est_t, est, keys[found])[:, 0]
    custom = bag_metadata(bag)
    scenario = yaml_io.load(custom['scenario']) if 'scenario' in custom else {}
    # t = 0 is reference sample 0: sim time 0 in a SIL run, the vessel's start in an external one
    period = float(np.median(np.diff(ref_t))) if len(ref_t) > 1 else 0.0
    origin = int(ref_t[0]) - int(round(ref[0, 8] * period))
    stamps = {t: (np.sort(cols[t].arrays()[0]) - origin) * 1e-9 for t in cols}
    return Run(bag, scenario, (keys - origin) * 1e-9, state, refs, cmds, diags, stamps, truth,
               controller_label(custom.get('controller', 'paper'), scenario), heading_ref)


def run_names(runs) -> list:
    """Name each of runs for legends and tables: by controller when each has another one.

    Otherwise by scenario, the later runs with their bag's name as well.
    """
    if len(runs) > 1 and all(r.controller for r in runs) and \
            len({r.controller for r in runs}) == len(runs):
        return [r.controller for r in runs]
    return [r.scenario.get('name', r.bag.name) if i == 0 else
            f'{r.scenario.get("name", r.bag.name)} ({r.bag.name})' for i, r in enumerate(runs)]


def controller_label(controller: str, scenario: dict) -> str:
    """Name the controller of a run: 'paper law', 'robust law', or its command's program.

    controller: run_sil.py's --controller ('paper': the project's node, whose law the
    scenario names); a command is named by its module (``-m los_autopilot.node``) or program.
    """
    if controller == 'paper':
        return f'{(scenario.get("controller") or {}).get("law", "paper")} law'
    import shlex
    try:
        words = shlex.split(controller)
    except ValueError:  # not a command line run_sil.py could have run: name it as it is
        words = controller.split()
    if '-m' in words[:-1]:
        return words[words.index('-m') + 1]
    program = next((w for w in words if not w.startswith('{')), words[0] if words else '')
    return Path(program).name


def _sorted(stamps: np.ndarray, rows: np.ndarray) -> tuple:
    """Return (stamps, rows) in stamp order, the last of equal stamps kept."""
    order = np.argsort(stamps, kind='stable')
    stamps, rows = stamps[order], rows[order]
    last = np.append(stamps[1:] != stamps[:-1], True) if len(stamps) else np.zeros(0, bool)
    return stamps[last], rows[last]


def topic_stats(times: np.ndarray) -> dict:
    """Return count, mean rate, largest gap and number of gaps (> 1.5 median period)."""
    times = np.sort(times)
    if len(times) < 2:
        return {'count': int(len(times)), 'rate_hz': 0.0, 'max_gap_s': 0.0, 'gaps': 0}
    dt = np.diff(times)
    period = float(np.median(dt))
    span = float(times[-1] - times[0])
    return {'count': int(len(times)),
            'rate_hz': (len(times) - 1) / span if span > 0 else 0.0,
            'max_gap_s': float(dt.max()),
            'gaps': int(np.count_nonzero(dt > 1.5 * period)) if period > 0 else 0}


def metrics(run: Run, position_threshold: float = 0.1, heading_threshold: float = 0.05,
            transient: float = None) -> dict:
    """Return the metrics of a run (what metrics.json holds).

    transient: start of the "after the transient" window [s]; default the later of the two
    settling times, or 70 s (the paper's zoom) when an error never settles.

    The heading metrics are those of :attr:`Run.heading_error` (``heading_reference`` says
    against what: ``planner`` or, for a law that crabs, ``law``); a crabbing run also has
    ``planner_heading_settling_s``, ``after_transient.planner_heading_rms_rad`` and
    ``planner_heading_max_rad`` and ``final.planner_heading_rad``, against the planner's
    heading. A route (path kind waypoints or survey) also has its cross- and along-track
    errors after the transient (``after_transient.cross_track_rms_m``, ``cross_track_max_m``,
    ``along_track_rms_m``, ``along_track_max_m``; largest in magnitude) and per leg
    (``mission``, :mod:`ship_sil.analysis.mission`).
    """
    pos, head = run.position_error, run.heading_error
    ts_pos = settling_time(run.t, pos, position_threshold)
    ts_head = settling_time(run.t, head, heading_threshold)
    if transient is None:
        transient = max(ts_pos, ts_head)
        if not math.isfinite(transient):
            transient = 70.0
    late = run.t >= transient
    if not late.any():
        late = np.zeros_like(late)
        late[-1] = True

    def rms(a):
        return float(np.sqrt(np.mean(np.square(a))))

    period = float(np.median(np.diff(run.t))) if len(run.t) > 1 else 0.0
    saturated = run.diag[:, 7]
    if np.isnan(saturated).all():  # no diagnostics: the commands at the scenario's limits
        saturated = commands_at_limits(run)
    out = {
        'bag': str(run.bag),
        'thresholds': {'position_m': position_threshold, 'heading_rad': heading_threshold},
        'position_settling_s': ts_pos,
        'heading_settling_s': ts_head,
        'transient_s': float(transient),
        'after_transient': {
            'position_rms_m': rms(pos[late]), 'position_max_m': float(pos[late].max()),
            'heading_rms_rad': rms(head[late]), 'heading_max_rad': float(head[late].max()),
        },
        'final': {'position_m': float(pos[-1]), 'heading_rad': float(head[-1])},
        'control_effort': {
            'tau_u_rms_n': rms(run.cmd[:, 0]), 'tau_u_peak_n': float(np.abs(run.cmd[:, 0]).max()),
            'tau_r_rms_nm': rms(run.cmd[:, 1]),
            'tau_r_peak_nm': float(np.abs(run.cmd[:, 1]).max()),
            'time_in_saturation_s': float(np.nansum(saturated) * period)
            if not np.isnan(saturated).all() else None,
        },
        'steps': int(len(run.t)),
        'topics': {topic: topic_stats(times) for topic, times in sorted(run.stamps.items())},
        'scenario': run.scenario,
        'heading_reference': 'law' if run.crabs else 'planner',
    }
    if run.crabs:  # judged against the law's heading; the planner's kept alongside
        planner = run.planner_heading_error
        out['planner_heading_settling_s'] = settling_time(run.t, planner, heading_threshold)
        out['after_transient'].update(planner_heading_rms_rad=rms(planner[late]),
                                      planner_heading_max_rad=float(planner[late].max()))
        out['final']['planner_heading_rad'] = float(planner[-1])
    path = route_path_of(run.scenario)
    if path is not None and len(run.t):  # a route: errors per leg (ship_sil.analysis.mission)
        route = path.route
        errors = track_errors(run, route)
        out['mission'] = mission_metrics(run, route, errors, path)
        _, along, cross = errors
        out['after_transient'].update(
            cross_track_rms_m=rms(cross[late]), cross_track_max_m=float(np.abs(cross[late]).max()),
            along_track_rms_m=rms(along[late]), along_track_max_m=float(np.abs(along[late]).max()))
    return out


def commands_at_limits(run: Run) -> np.ndarray:
    """Return 1.0 where a command is at or beyond the scenario's actuator limits, else 0.0.

    What the simulated plant clips; all zero when the scenario has no limits (the default).
    A NaN command counts as not saturated.
    """
    limits = run.scenario.get('limits') or {}
    u_max = float(limits.get('tau_u_max', math.inf))
    r_max = float(limits.get('tau_r_max', math.inf))
    with np.errstate(invalid='ignore'):
        return ((np.abs(run.cmd[:, 0]) >= u_max) | (np.abs(run.cmd[:, 1]) >= r_max)).astype(float)


def tracking_summary(bag: Path, position_threshold: float = 0.1,
                     heading_threshold: float = 0.05) -> dict:
    """Return settling times and final errors of a recorded run (run_sil.py's summary)."""
    m = metrics(load_run(bag), position_threshold, heading_threshold)
    return {'position_settling_s': m['position_settling_s'],
            'heading_settling_s': m['heading_settling_s'],
            'final_position_error_m': m['final']['position_m'],
            'final_heading_error_rad': m['final']['heading_rad'],
            **({'mission': m['mission']} if 'mission' in m else {})}


def compare(a: dict, b: dict) -> list:
    """Return rows (metric, value a, value b, b - a) for the numeric metrics of two runs."""
    rows = []

    def walk(x, y, prefix):
        for key in x:
            if key in ('topics', 'scenario', 'bag', 'thresholds') or key not in y:
                continue
            if isinstance(x[key], dict):
                walk(x[key], y[key], f'{prefix}{key}.')
            elif isinstance(x[key], (int, float)) and isinstance(y[key], (int, float)):
                rows.append((prefix + key, x[key], y[key], y[key] - x[key]))
    walk(a, b, '')
    return rows
