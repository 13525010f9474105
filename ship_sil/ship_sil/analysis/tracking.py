"""Tracking errors of a run, without ROS: heading errors and settling times.

Used alike by the analysis of a bag (:mod:`ship_sil.analysis.metrics`) and by the offline
closed loop (:mod:`ship_sil.run.closed_loop`), so both measure the same way.
"""

import numpy as np
from ship_core.frames import wrap_angle


def heading_errors(psi: np.ndarray, psi_r: np.ndarray) -> np.ndarray:
    """Return |wrap(psi - psi_r)| [rad] sample by sample (ship_core.frames.wrap_angle)."""
    return np.abs(np.array([wrap_angle(a) for a in (psi - psi_r).tolist()]))


def settling_time(t: np.ndarray, err: np.ndarray, threshold: float) -> float:
    """Return the first time after which err stays below threshold (inf if never)."""
    above = np.nonzero(err >= threshold)[0]
    if len(above) == 0:
        return float(t[0])
    if above[-1] == len(err) - 1:
        return float('inf')
    return float(t[above[-1] + 1])
