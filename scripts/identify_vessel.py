#!/usr/bin/env python3
"""Identify a library vessel's hull from open-loop trials; validate it; write a vessel file.

python scripts/identify_vessel.py [--vessel NAME] [--structure paper|coupled|nonlinear]
    [--position-noise M] [--heading-noise DEG] [--velocity-noise M/S] [--current M/S,DEG]
    [--velocities odometry|pose] [--window S] [--span S] [--iv N] [--no-cross-flow]
    [--output-error] [--segment S] [--seed N] [--out FILE]

The standard trial set (ship_sil/ship_sil/analysis/trial_runs.py: speed steps, zig-zags
10/10 and 20/20 to both sides, turning circles to both sides, a pull-out) is sailed open
loop through the plant core against the vessel, each manoeuvre run by the trial machine
(ship_core/ship_core/trials.py); the model is fitted on the speed steps, both 10/10
zig-zags, the 20/20 zig-zag to port and the pull-out
(ship_sil/ship_sil/analysis/identify.py), from the odometry's velocities (--velocities
pose: the pose differentiated), and validated by simulation on the held-out 20/20 zig-zag
to starboard and both turning circles; with --output-error the regression is
refined by an output-error fit (ship_sil/ship_sil/analysis/output_error.py). It prints the
true and fitted coefficients, the coefficients the trial set does not determine, the
validation errors, and writes the fitted model as a vessel file (the vessel's own limits,
thrusters and gains; the hull fitted). A measurement: it exits 0 whatever the numbers, 1
when the fitted coefficients are not a valid hull, 2 for a
bad option (one line).
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402
from _options import add_fit_filter, add_odometry_noise, current, parser, positive  # noqa: E402

PROG = 'identify_vessel.py'


def parse(argv):
    """Return the options (exit 2 with one line for a bad one)."""
    p = parser(PROG, __doc__.splitlines()[0])
    p.add_argument('--vessel', default='paper', help='a vessel of the library (default paper)')
    p.add_argument('--structure', choices=('paper', 'coupled', 'nonlinear'),
                   help='the coefficients fitted (default: paper for a vessel of the '
                        "paper's form, coupled and the cross-flow drag coefficient cd for a "
                        'vessel with a cross-flow geometry, else nonlinear)')
    add_odometry_noise(p)
    p.add_argument('--current', type=current, default=(0.0, 0.0), metavar='M/S,DEG',
                   help='a constant current the fit is not told (speed, direction it flows '
                        'towards from +x)')
    add_fit_filter(p)
    p.add_argument('--iv', type=int, default=None, metavar='N',
                   help='instrumental-variable iterations (default 0, 3 with noise)')
    p.add_argument('--no-cross-flow', action='store_true',
                   help='do not fit the cross-flow drag of a hull that has one (the '
                        'quadratic terms take its place)')
    p.add_argument('--output-error', action='store_true',
                   help='refine the regression by output error: the coefficients whose '
                        'simulation, in segments, follows the recorded poses of the fit '
                        'set (slower: minutes)')
    p.add_argument('--segment', type=positive, default=30.0, metavar='S',
                   help="the length of the output-error fit's simulated segments [s] "
                        '(default 30)')
    p.add_argument('--seed', type=int, default=0, help='seed of the noise (default 0)')
    p.add_argument('--out', type=Path, default=None, metavar='FILE',
                   help='the vessel file written (default <vessel>_identified.yaml)')
    args = p.parse_args(argv)
    noisy = args.position_noise or args.heading_noise or args.velocity_noise
    if args.iv is None:
        args.iv = 3 if noisy else 0
    if args.iv < 0 or args.iv > 20:
        p.error(f'--iv: expected 0 to 20 iterations, got {args.iv}')
    if args.out is not None and args.out.suffix not in ('.yaml', '.yml'):
        p.error(f'--out: expected a .yaml file, got {str(args.out)!r}')
    return args


def main(argv) -> int:
    """Sail the trials, fit, validate, print and write the vessel file."""
    args = parse(argv)
    import math
    from ship_core.config import ConfigError
    from ship_sil.analysis import identify_report as report
    from ship_sil.analysis.identify import FitError
    from ship_sil.vessels import library, load_vessel
    if args.vessel not in library():
        print(f'{PROG}: --vessel: {args.vessel!r} is not a vessel of the library (one of '
              f'{", ".join(library())})', file=sys.stderr)
        return 2
    vessel = load_vessel(args.vessel)
    out = args.out or Path(f'{args.vessel}_identified.yaml')
    try:
        result = report.identify(
            vessel, structure=args.structure, position_noise=args.position_noise,
            heading_noise=math.radians(args.heading_noise),
            velocity_noise=args.velocity_noise,
            current=(args.current[0], math.radians(args.current[1])), window=args.window,
            span=args.span or None, iv=args.iv, seed=args.seed, velocities=args.velocities,
            cross_flow=not args.no_cross_flow, output_error=args.output_error,
            segment=args.segment)
    except FitError as exc:  # a measurement that failed: not a bad option
        print(f'{PROG}: {exc}', file=sys.stderr)
        return 1
    except ConfigError as exc:
        print(f'{PROG}: {exc}', file=sys.stderr)
        return 2
    print(report.table(result))
    try:
        path = report.write_vessel(result, out)
    except OSError as exc:
        print(f'{PROG}: --out: cannot write {out} ({exc.strerror})', file=sys.stderr)
        return 2
    print(f'{PROG}: wrote {path}')
    return 0


if __name__ == '__main__':
    _env.ensure()
    sys.exit(main(sys.argv[1:]))
