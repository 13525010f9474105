#!/usr/bin/env python3
"""Identify every vessel of the library from noisy SIL trials; print the targets' verdicts.

python scripts/identify_targets.py [--vessels NAME,NAME] [--workers N]

Per vessel: the standard trial set sailed against the true vessel with odometry noise and an
unknown current, the hull fitted by regression and refined by output error, the held-out
20/20 zig-zag predicted, and the harbour route flown on the true vessel with the planner and
controller configured from the fitted hull and from the vessel file's own
(ship_sil/ship_sil/analysis/identify_targets.py; the table is in docs/identification.md). A
measurement: it exits 0 whatever the verdicts, 2 for a bad option (one line). Minutes per
vessel.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402
from _options import parser  # noqa: E402

PROG = 'identify_targets.py'


def main(argv) -> int:
    """Run the targets of the chosen vessels and print them."""
    p = parser(PROG, __doc__.splitlines()[0])
    p.add_argument('--vessels', default='', metavar='NAMES',
                   help='comma-separated vessels of the library (default: all)')
    p.add_argument('--workers', type=int, default=1, help='processes (default 1)')
    args = p.parse_args(argv)
    from ship_sil.analysis import identify_targets as it
    from ship_sil.analysis.targets import pool_map, provenance
    from ship_core.config import ConfigError
    from ship_sil.vessels import library_names
    try:
        names = library_names(args.vessels)
    except ConfigError as exc:
        print(f'{PROG}: {exc}', file=sys.stderr)
        return 2
    if args.workers < 1:
        print(f'{PROG}: --workers: must be >= 1', file=sys.stderr)
        return 2
    rows = pool_map(it.job, names, args.workers)
    print(f'{PROG}: {provenance()["time_utc"]}, noise {it.NOISE[0]:g} m, {it.NOISE[1]:g} deg, '
          f'{it.NOISE[2]:g} m/s, current {it.CURRENT[0]:g} m/s towards {it.CURRENT[1]:g} deg')
    print('\n'.join(it.table_lines(rows)))
    return 0


if __name__ == '__main__':
    _env.ensure()
    sys.exit(main(sys.argv[1:]))
