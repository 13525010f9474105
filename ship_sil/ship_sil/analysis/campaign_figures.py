"""Summary figures of a campaign (matplotlib, PNG, 1200x700): errors and verdicts per level.

For every field a campaign varies: the percentiles (50th, 90th, largest) of each run's largest
position and heading errors after ``steady_after`` against the field's value, and the share of
runs that hold the bounds. Many distinct values are grouped into six bins of equal counts.
A grid over two numeric fields also gets a map of the largest position error.
"""

import math

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ship_sil.analysis.figures import DPI, SIZE  # noqa: E402


def _bins(values):
    """Return [(label, x, mask)] grouping the values."""
    values = np.asarray(values, dtype=float)
    uniq = np.unique(values)
    if len(uniq) <= 8:
        return [(f'{u:.4g}', u, values == u) for u in uniq]
    edges = np.quantile(values, np.linspace(0, 1, 7))
    out = []
    for i in range(6):
        lo, hi = edges[i], edges[i + 1]
        mask = (values >= lo) & ((values <= hi) if i == 5 else (values < hi))
        out.append((f'{lo:.3g}-{hi:.3g}', float(values[mask].mean()) if mask.any() else lo,
                    mask))
    return out


def _numeric(rows, field):
    try:
        return [float(r[field]) for r in rows]
    except (TypeError, ValueError):
        return None


def field_figure(rows, field, bounds, path):
    """Plot the error percentiles and the share within bounds against one field."""
    ok = [r for r in rows if r['status'] == 'ok']
    x = _numeric(ok, field)
    if not ok or x is None:
        return None
    pos = np.array([float(r['position_max_m']) for r in ok])
    head = np.array([float(r['heading_max_rad']) for r in ok])
    holds = np.array([r['verdict'] == 'holds' for r in ok])
    bins = _bins(x)
    fig, axes = plt.subplots(1, 3, figsize=SIZE, dpi=DPI)
    centers = [b[1] for b in bins]
    for ax, err, bound, unit in ((axes[0], pos, bounds['position_m'], 'm'),
                                 (axes[1], head, bounds['heading_rad'], 'rad')):
        for q, style, label in ((50, 'o-', 'median'), (90, 's--', '90th percentile'),
                                (100, '^:', 'largest')):
            ys = [np.percentile(err[m], q) if m.any() else math.nan for _, _, m in bins]
            ax.semilogy(centers, np.maximum(ys, 1e-9), style, label=label)
        ax.axhline(bound, color='k', linewidth=0.8, label=f'bound {bound:g} {unit}')
        ax.scatter(x, np.maximum(err, 1e-9), s=6, color='0.6', label='runs')
        ax.set_xlabel(field)
        ax.set_ylabel(f'largest {"position" if unit == "m" else "heading"} error after '
                      f'the transient [{unit}]')
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize=7)
    share = [holds[m].mean() * 100 if m.any() else math.nan for _, _, m in bins]
    axes[2].bar(range(len(bins)), share, color='C2')
    axes[2].set_xticks(range(len(bins)), [b[0] for b in bins], rotation=45, fontsize=7)
    axes[2].set_ylim(0, 100)
    axes[2].set_xlabel(field)
    axes[2].set_ylabel(f'runs within {bounds["position_m"]:g} m and '
                       f'{bounds["heading_rad"]:g} rad [%]')
    fig.suptitle(f'{len(ok)} runs against {field}')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def grid_figure(rows, fx, fy, bounds, path):
    """Map the largest position error over a two-field grid, with each run's verdict."""
    ok = [r for r in rows if r['status'] == 'ok']
    xs, ys = _numeric(ok, fx), _numeric(ok, fy)
    if not ok or xs is None or ys is None:
        return None
    ux, uy = sorted(set(xs)), sorted(set(ys))
    z = np.full((len(uy), len(ux)), np.nan)
    marks = {}
    for r, x, y in zip(ok, xs, ys):
        i, j = uy.index(y), ux.index(x)
        z[i, j] = float(r['position_max_m'])
        marks[(i, j)] = r['verdict'][0].upper()
    fig, ax = plt.subplots(figsize=SIZE, dpi=DPI)
    im = ax.imshow(np.log10(np.maximum(z, 1e-6)), origin='lower', cmap='viridis',
                   aspect='auto')
    for (i, j), m in marks.items():
        ax.text(j, i, f'{m}\n{z[i, j]:.3g}', ha='center', va='center', color='w', fontsize=8)
    ax.set_xticks(range(len(ux)), [f'{v:.3g}' for v in ux])
    ax.set_yticks(range(len(uy)), [f'{v:.3g}' for v in uy])
    ax.set_xlabel(fx)
    ax.set_ylabel(fy)
    fig.colorbar(im, label='log10 largest position error after the transient [m]')
    ax.set_title(f'H holds ({bounds["position_m"]:g} m, {bounds["heading_rad"]:g} rad), '
                 f'D degraded, L lost, U unstable (error growing)')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def campaign_figures(campaign, rows) -> list:
    """Write the figures of a campaign into <out>/figures; return their paths."""
    out = campaign.out / 'figures'
    out.mkdir(exist_ok=True)
    fields = sorted({f for r in campaign.runs for f in r['overrides']})
    paths = [field_figure(rows, f, campaign.spec['bounds'], out / f'{f}.png') for f in fields]
    grid = list(campaign.spec['grid'])
    if len(grid) == 2:
        paths.append(grid_figure(rows, grid[0], grid[1], campaign.spec['bounds'],
                                 out / f'grid_{grid[0]}_{grid[1]}.png'))
    return [p for p in paths if p is not None]
