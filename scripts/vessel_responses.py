#!/usr/bin/env python3
"""Draw each library vessel's open-loop speed steps and turning circles; print the numbers.

python scripts/vessel_responses.py [--vessels NAME,NAME] [--out DIR]

A measurement, not a test: it exits 0 whatever the numbers (2 for a bad option). What is
sailed: ship_sil/ship_sil/analysis/vessel_responses.py; the figures (default docs/vessels/
<name>_responses.png) are in docs/vessels.md.
"""

import argparse
from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402


def main(argv) -> int:
    """Draw the chosen vessels' responses and print their steady values."""
    p = argparse.ArgumentParser(prog='vessel_responses.py', description=__doc__.splitlines()[0])
    p.add_argument('--vessels', default='', metavar='NAMES',
                   help='comma-separated vessels of the library (default: all)')
    p.add_argument('--out', type=Path, default=_env.ROOT / 'docs' / 'vessels',
                   help='folder of the figures (default docs/vessels)')
    args = p.parse_args(argv)
    from ship_sil.analysis import vessel_responses as vr
    from ship_core.config import ConfigError
    from ship_sil.vessels import library_names, load_vessel
    try:
        names = library_names(args.vessels)
    except ConfigError as exc:
        print(f'vessel_responses: {exc}', file=sys.stderr)
        return 2
    for name in names:
        v = load_vessel(name)
        steps = vr.speed_steps(v)
        n = len(steps['t']) // len(vr.STEP_FACTORS)
        reached = [steps['state'][min((i + 1) * n, len(steps['t']) - 1), 3]
                   for i in range(len(vr.STEP_FACTORS))]
        print(f'{name}: speed steps of {", ".join(f"{f:.4g}" for f in steps["forces"])} N '
              f'(held {steps["hold"]:.3g} s each) reach '
              f'{", ".join(f"{u:.4g}" for u in reached)} m/s')
        for m in vr.turn_moments(v):
            st = vr.steady_turn(vr.turning(v, m))
            print(f'{name}: {m:.4g} N m at {v.typical_speed:g} m/s: steady yaw rate '
                  f'{st["yaw_rate"]:.4g} rad/s, speed {st["speed"]:.4g} m/s, radius '
                  f'{st["radius"]:.4g} m ({st["radius"] / v.length:.3g} lengths)')
        print(f'{name}: {vr.figure(v, args.out / f"{name}_responses.png")}')
    return 0


if __name__ == '__main__':
    _env.ensure()
    sys.exit(main(sys.argv[1:]))
