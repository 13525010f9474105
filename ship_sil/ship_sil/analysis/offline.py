"""A run of the offline closed loop as the Run its SIL bag would give (no ROS, no bag).

:func:`run_of_trajectory` builds from a :class:`ship_sil.run.closed_loop.Trajectory` exactly
the :class:`ship_sil.analysis.metrics.Run` that :func:`ship_sil.analysis.metrics.load_run`
reads from the bag of the same run, so that :func:`ship_sil.analysis.metrics.metrics` (one
function for both) gives the same numbers:

* one row per answered odometry sample (a dropped sample has no odometry and no command in
  the bag; a refused one has both, with zero thrust), stamped k * period in integer
  nanoseconds as the nodes stamp it;
* the odometry and, when the odometry sensor is active, the true state (``odom/ground_truth``)
  with their yaw through a quaternion, as a reader of Odometry sees it;
* the reference's (x, y, psi, u, v, r, tau_u, tau_r), the command the controller sent, and its
  diagnostics (x_e, y_e, psi_e, z_u, z_v, z_r, v4, saturated; NaN errors for a refused sample);
* for a law with a heading reference of its own (the robust law: the Trajectory's
  heading_reference), that reference at each row, as ``controller/estimate``'s crab_yaw
  (held from the law's last command for a refused sample, NaN before its first): the Run's
  heading_reference; None for the paper's law, whose bag has no such topic.
"""

from pathlib import Path

import numpy as np
from ship_core.frames import measured_yaw
from ship_sil.analysis.metrics import Run
from ship_sil.bags.mcap_io import BagError

#: The columns of a Trajectory's ref (ship_core.reference.Reference) that a bag's Run keeps.
REF_COLUMNS = [1, 2, 3, 4, 5, 6, 10, 11]  # x, y, psi, u, v, r, tau_u, tau_r


def _through_quaternion(states: np.ndarray) -> np.ndarray:
    out = np.array(states, dtype=float)
    out[:, 2] = [measured_yaw(p) for p in out[:, 2]]
    return out


def run_of_trajectory(traj, scenario, source='offline', namespace: str = '/ship') -> Run:
    """Return the Run that the bag of this run would give (see the module's docstring).

    traj: simulate(scenario)'s Trajectory; source: what Run.bag names (no bag exists).
    :raises BagError: when no sample was answered (load_run's error for such a bag)
    """
    answered = traj.answered if traj.answered is not None else \
        ~np.isnan(traj.measured[:, 0])
    period_ns = int(round(1e9 / scenario.control_rate))
    k = np.flatnonzero(answered).astype(np.int64)
    if not len(k):
        raise BagError(f'{source}: no control step has odometry, reference and command '
                       f'together')
    keys = k * period_ns
    commanded = traj.commanded if traj.commanded is not None else traj.cmd
    diag = np.empty((len(k), 8))
    diag[:, :7] = traj.diag[answered, :7]
    diag[:, 7] = traj.saturated[answered].astype(float)
    truth = _through_quaternion(traj.state[answered]) if scenario.odometry.active else None
    every = np.arange(len(traj.t), dtype=np.int64) * period_ns * 1e-9
    stamps = {f'{namespace}/odom': keys * 1e-9, f'{namespace}/cmd_wrench': keys * 1e-9,
              f'{namespace}/controller/diagnostics': keys * 1e-9,
              f'{namespace}/reference': every, '/clock': every}
    if truth is not None:
        stamps[f'{namespace}/odom/ground_truth'] = every
    heading_ref = getattr(traj, 'heading_reference', None)
    if heading_ref is not None:  # the robust law: one controller/estimate per command
        heading_ref = np.array(heading_ref[answered], dtype=float)
        stamps[f'{namespace}/controller/estimate'] = keys * 1e-9
    return Run(Path(source), scenario.to_dict(), keys * 1e-9,
               _through_quaternion(traj.measured[answered]), traj.ref[answered][:, REF_COLUMNS],
               np.array(commanded[answered], dtype=float), diag, stamps, truth,
               heading_reference=heading_ref)
