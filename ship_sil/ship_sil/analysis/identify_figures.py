"""Figures of an identification: measured against simulated responses (matplotlib, PNG).

One figure per held-out manoeuvre (:class:`ship_sil.analysis.identify_report.Validation`):
heading [deg], surge speed [m/s] and yaw rate [deg/s] over time, the recorded (the heading as
measured, the velocities smoothed by the fit's filter) against the fitted model's
simulation from where the manoeuvre's moment is first applied.
"""

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from ship_sil.analysis.figures import DPI, SIZE  # noqa: E402


def file_name(name: str) -> str:
    """Return a file name of a manoeuvre's name: 'zigzag 20/20 port first' -> zigzag_20-20_..."""
    return ''.join(c if c.isalnum() else '-' if c == '/' else '_' for c in name).strip('_')


def validation_figure(val, name: str, path: Path) -> Path:
    """Draw one held-out manoeuvre's measured and simulated responses into a PNG."""
    rec, k = val.smooth, val.start
    t = rec.t[k:]
    rows = (('heading psi [deg]', np.degrees(rec.psi[k:]), np.degrees(val.sim[:, 2])),
            ('surge speed u [m/s]', rec.u[k:], val.sim[:, 3]),
            ('yaw rate r [deg/s]', np.degrees(rec.r[k:]), np.degrees(val.sim[:, 5])))
    fig, axes = plt.subplots(len(rows), 1, figsize=SIZE, dpi=DPI, sharex=True)
    for ax, (label, measured, simulated) in zip(axes, rows):
        ax.plot(t, measured, 'C0', linewidth=1.2, label='measured')
        ax.plot(t, simulated, 'C3', linestyle='--', linewidth=1.2, label='fitted model')
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=8)
    axes[-1].set_xlabel('time t [s]')
    e = val.errors
    fig.suptitle(f'{name}: heading RMS {e["heading_rms"]:.3g} deg, surge RMS '
                 f'{100 * e["surge_rel"]:.3g} % of the speed' if not e['diverged'] else
                 f'{name}: the simulation of the fitted model diverged')
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path
