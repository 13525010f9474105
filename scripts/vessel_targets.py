#!/usr/bin/env python3
"""Sail every vessel of the library on a line, a circle and the harbour route; print a table.

python scripts/vessel_targets.py [--vessels NAME,NAME] [--workers N]

A measurement, not a test: it exits 0 whatever the numbers (2 for a bad option). What is run
and measured: ship_sil/ship_sil/analysis/vessel_targets.py; the table is in docs/vessels.md.
"""

import argparse
from pathlib import Path
import sys
import time

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402


def main(argv) -> int:
    """Run the targets of the chosen vessels and print them."""
    p = argparse.ArgumentParser(prog='vessel_targets.py', description=__doc__.splitlines()[0])
    p.add_argument('--vessels', default='', metavar='NAMES',
                   help='comma-separated vessels of the library (default: all)')
    p.add_argument('--workers', type=int, default=1, help='parallel offline runs (default 1)')
    args = p.parse_args(argv)
    from ship_sil.analysis import targets, vessel_targets
    from ship_core.config import ConfigError
    from ship_sil.vessels import library_names
    try:
        names = library_names(args.vessels)
    except ConfigError as exc:
        print(f'vessel_targets: {exc}', file=sys.stderr)
        return 2
    if args.workers < 1:
        print('vessel_targets: --workers: must be >= 1', file=sys.stderr)
        return 2
    t0 = time.monotonic()
    rows = targets.pool_map(vessel_targets.job, vessel_targets.jobs(names), args.workers)
    print(f'vessel_targets: {targets.provenance()["time_utc"]}, the robust law, '
          f'{time.monotonic() - t0:.0f} s')
    print('\n'.join(vessel_targets.table_lines(rows)))
    return 0


if __name__ == '__main__':
    _env.ensure()
    sys.exit(main(sys.argv[1:]))
