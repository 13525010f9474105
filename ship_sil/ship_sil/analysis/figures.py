"""Figures of recorded runs in the layout of the paper's Figs. 3-12 (matplotlib, PNG).

Each time-response figure has the full run on the left and the first ``zoom`` seconds on the
right, as in the paper. With a second run, both are overlaid (solid: first, dashed: second).
"""

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from ship_sil.analysis.metrics import run_names  # noqa: E402
from ship_sil.analysis.mission import route_path_of, survey_coverage  # noqa: E402

SIZE = (12.0, 7.0)  # inches
DPI = 100  # so every figure is 1200 x 700 pixels


def _time_figure(runs, names, rows, title, path: Path, zoom: float, log: bool = False) -> Path:
    """Plot rows [(ylabel, [(label, getter(run) -> array, colour)])], full run and zoom."""
    fig, axes = plt.subplots(len(rows), 2, figsize=SIZE, dpi=DPI, squeeze=False)
    for r, (ylabel, series) in enumerate(rows):
        for c in range(2):
            ax = axes[r][c]
            for i, run in enumerate(runs):
                mask = run.t <= zoom if c == 1 else slice(None)
                for label, get, style in series:
                    name = label if len(runs) == 1 else f'{label}, {names[i]}'
                    y = get(run)[mask]
                    plot = ax.plot
                    if log:  # errors span many decades; keep zeros on the axis
                        plot, y = ax.semilogy, np.maximum(y, 1e-12)
                    plot(run.t[mask], y, style, linestyle='-' if i == 0 else '--', label=name,
                         linewidth=1.2)
            ax.set_ylabel(ylabel)
            ax.grid(True, which='both', alpha=0.3)
            if r == len(rows) - 1:
                ax.set_xlabel('time t [s]')
            if r == 0:
                ax.set_title('full run' if c == 0 else f'first {zoom:g} s')
            ax.legend(loc='best', fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def figures(runs, out: Path, zoom: float = 70.0, prefix: str = '', labels=None) -> list:
    """Write the figures of one run (or an overlay of several); return their paths.

    labels: a name per run for the legends (default: metrics.run_names).
    """
    names = list(labels) if labels else run_names(runs)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []

    mission = route_path_of(runs[0].scenario)  # a route's path: waypoints, a survey's area
    fig, ax = plt.subplots(figsize=SIZE, dpi=DPI)
    for i, run in enumerate(runs):
        ls = '-' if i == 0 else '--'
        which = '' if len(runs) == 1 else ', ' + names[i]
        ax.plot(run.ref[:, 0], run.ref[:, 1], 'k', linestyle=ls, linewidth=1.0,
                label=f'reference (x_r, y_r){which}')
        ax.plot(run.state[:, 0], run.state[:, 1], 'C0' if i == 0 else 'C3', linestyle=ls,
                linewidth=1.4, label=f'ship (x, y){which}')
        ax.plot(run.state[0, 0], run.state[0, 1], 'o', color='C0' if i == 0 else 'C3')
        path = mission if i == 0 else None
        if path is not None and hasattr(path, 'polygon'):  # a survey's area
            xs, ys = zip(*(path.polygon + path.polygon[:1]))
            ax.fill(xs, ys, color='C2', alpha=0.08, label='survey area')
            fraction, gaps, cell = survey_coverage(path.polygon, path.spacing,
                                                   run.true_state[:, :2])
            if len(gaps):  # the area farther than half a spacing from the track
                ax.scatter(gaps[:, 0], gaps[:, 1], s=1.0, marker='s', color='C3', alpha=0.5,
                           linewidths=0, label=f'coverage gaps ({100 * (1 - fraction):.1f} % '
                           f'of the area)')
        if path is not None:  # a route's waypoints, numbered from 1
            xs, ys = zip(*path.route.points)
            ax.plot(xs, ys, 's', color='C2', markersize=5, linestyle=':', linewidth=0.8,
                    label='waypoints (straight legs)')
            for n, (x, y) in enumerate(path.route.points, start=1):
                ax.annotate(str(n), (x, y), textcoords='offset points', xytext=(4, 4),
                            fontsize=8, color='C2')
                circle = plt.Circle((x, y), path.route.tolerance, color='C2', fill=False,
                                    linewidth=0.6, alpha=0.6, label=None if n > 1 else
                                    f'waypoint tolerance ({path.route.tolerance:g} m)')
                ax.add_patch(circle)  # the waypoint tolerance
    ax.set_xlabel('x [m] (odom, east)')
    ax.set_ylabel('y [m] (odom, north)')
    ax.set_title('Ship and reference path in the X-Y plane (paper Fig. 3 / 8)')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best')
    if mission is not None:
        ax.set_aspect('equal', adjustable='datalim')  # a route's geometry, undistorted
    fig.tight_layout()
    paths.append(out / f'{prefix}xy_path.png')
    fig.savefig(paths[-1], dpi=DPI)
    plt.close(fig)

    spec = [
        ('x_u', 'x, u and their references (paper Fig. 4 / 9)', [
            ('x [m]', [('x', lambda r: r.state[:, 0], 'C0'), ('x_r', lambda r: r.ref[:, 0], 'k')]),
            ('u [m/s]', [('u', lambda r: r.state[:, 3], 'C0'),
                         ('u_r', lambda r: r.ref[:, 3], 'k')])]),
        ('y_v', 'y, v and their references (paper Fig. 5 / 10)', [
            ('y [m]', [('y', lambda r: r.state[:, 1], 'C0'), ('y_r', lambda r: r.ref[:, 1], 'k')]),
            ('v [m/s]', [('v', lambda r: r.state[:, 4], 'C0'),
                         ('v_r', lambda r: r.ref[:, 4], 'k')])]),
        ('psi_r', 'heading psi, yaw rate r and their references (paper Fig. 6 / 11)', [
            ('psi [rad]', [('psi', lambda r: np.unwrap(r.state[:, 2]), 'C0'),
                           ('psi_r', lambda r: np.unwrap(r.ref[:, 2]), 'k')]),
            ('r [rad/s]', [('r', lambda r: r.state[:, 5], 'C0'),
                           ('r_r', lambda r: r.ref[:, 5], 'k')])]),
        ('tau', 'commands and the open-loop feedforward (paper Fig. 7 / 12)', [
            ('tau_u [N]', [('tau_u', lambda r: r.cmd[:, 0], 'C0'),
                           ('tau_ur', lambda r: r.ref[:, 6], 'k')]),
            ('tau_r [N m]', [('tau_r', lambda r: r.cmd[:, 1], 'C0'),
                             ('tau_rr', lambda r: r.ref[:, 7], 'k')])]),
    ]
    for name, title, rows in spec:
        paths.append(_time_figure(runs, names, rows, title, out / f'{prefix}{name}.png', zoom))

    err_rows = [
        ('position errors [m]', [('|x_e|', lambda r: np.abs(r.state[:, 0] - r.ref[:, 0]), 'C0'),
                                 ('|y_e|', lambda r: np.abs(r.state[:, 1] - r.ref[:, 1]), 'C1')]),
        ('|psi_e| [rad]', [('|psi_e|', lambda r: r.heading_error, 'C2')]),
        ('V4 and |z| [mixed]', [('V4', lambda r: r.diag[:, 6], 'k'),
                                ('|z_u|', lambda r: np.abs(r.diag[:, 3]), 'C3'),
                                ('|z_v|', lambda r: np.abs(r.diag[:, 4]), 'C4'),
                                ('|z_r|', lambda r: np.abs(r.diag[:, 5]), 'C5')]),
    ]
    paths.append(_time_figure(runs, names, err_rows, 'error states and Lyapunov function V4 '
                              '(log scale)', out / f'{prefix}errors.png', zoom, log=True))
    return paths
