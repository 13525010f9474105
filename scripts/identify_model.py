#!/usr/bin/env python3
"""Identify a hull from trial bags; validate it on held-out manoeuvres; write a vessel file.

python scripts/identify_model.py BAG [BAG ...] --out FILE [--structure paper|coupled|nonlinear]
    [--vessel NAME|FILE] [--hold-out NAME ...] [--window S] [--span S] [--iv N]
    [--no-current] [--max-gap S] [--figures DIR]
    [--wrench commands|setpoints]

Reads the bags of scripts/run_trial.py (or of any run with the trial node): the odometry,
the commands and the trial's phases, which split each bag into its manoeuvres. A
wall-clock bag (against a vessel) is resampled onto a uniform grid first (pose
interpolated, command held; a gap in the odometry longer than --max-gap is refused:
ship_sil/ship_sil/analysis/trial_bags.py). The held-out manoeuvres are those trial_runs
holds out of the standard set (the 20/20 zig-zag to starboard, the turning circles, the
pull-outs) unless --hold-out names others; the rest are fitted
(ship_sil/ship_sil/analysis/identify.py, with a constant current as a nuisance parameter).
It prints the coefficients with 95 % confidence intervals (+- 1.96 standard errors; the
SIL's true values and the errors when the bag's scenario has them), the fit per degree of
freedom and the validation of each held-out manoeuvre (heading, surge, yaw rate, position),
and writes the fitted hull as a vessel file: the limits, thrusters and gains of --vessel
(default: the vessel the bags' scenario names), with the provenance. --figures DIR: one PNG
per held-out manoeuvre of measured against simulated heading, surge speed and yaw rate.
--wrench setpoints: the wrench fitted on is the one the thrusters made of their recorded
setpoints (thrusters/setpoint) through the vessel file's actuator model
(ship_sil/ship_sil/analysis/actuator_wrench.py), not the commanded one (the default).

Exit codes: 0 whatever the numbers; 1 the fitted coefficients are no valid hull; 2 a bad
option or bag (one line).
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402
from _options import add_fit_filter, non_negative, parser, positive  # noqa: E402

PROG = 'identify_model.py'


def parse(argv):
    """Return the options (exit 2 with one line for a bad one)."""
    p = parser(PROG, __doc__.splitlines()[0])
    p.add_argument('bags', nargs='+', type=Path, metavar='BAG', help='trial bag directories')
    p.add_argument('--out', type=Path, required=True, metavar='FILE',
                   help='the vessel file written (.yaml)')
    p.add_argument('--structure', choices=('paper', 'coupled', 'nonlinear'),
                   help="the coefficients fitted (default: paper for a vessel of the paper's "
                        'form, coupled and the cross-flow drag coefficient for a vessel with a '
                        'cross-flow geometry, else nonlinear)')
    p.add_argument('--vessel', metavar='NAME|FILE',
                   help='the vessel whose limits, thrusters and gains the written file keeps '
                        "(default: the one the bags' scenario names)")
    p.add_argument('--hold-out', action='append', default=None, metavar='NAME',
                   help='a manoeuvre held out for the validation (its name as the phases give '
                        "it, e.g. 'zigzag 20/20 starboard first'); may be repeated")
    add_fit_filter(p)
    p.add_argument('--iv', type=int, default=3, metavar='N',
                   help='instrumental-variable iterations (default 3)')
    p.add_argument('--no-current', action='store_true',
                   help='fit no current (default: a constant current, a nuisance parameter)')
    p.add_argument('--output-error', action='store_true',
                   help='refine the regression by output error (the coefficients whose '
                        'simulation follows the recorded poses; slower)')
    p.add_argument('--delay', type=non_negative, default=0.0, metavar='S',
                   help='fit an input delay of up to S seconds (the actuators making the '
                        'recorded command late), in whole periods (default 0: none)')
    p.add_argument('--max-gap', type=positive, default=0.5, metavar='S',
                   help='the longest gap in the odometry that the resampling bridges (default '
                        '0.5 s)')
    p.add_argument('--wrench', choices=('commands', 'setpoints'), default='commands',
                   help='the wrench fitted on: the commanded one (default; what acted on a '
                        "vessel without actuator dynamics) or the one the vessel file's "
                        'thrusters make of their recorded setpoints (thrusters/setpoint)')
    p.add_argument('--figures', type=Path, metavar='DIR',
                   help='write measured against simulated responses of the held-out '
                        'manoeuvres as PNGs into DIR')
    args = p.parse_args(argv)
    if not 0 <= args.iv <= 20:
        p.error(f'--iv: expected 0 to 20 iterations, got {args.iv}')
    if args.out.suffix not in ('.yaml', '.yml'):
        p.error(f'--out: expected a .yaml file, got {str(args.out)!r}')
    for bag in args.bags:
        if not (bag / 'metadata.yaml').is_file():
            p.error(f'{bag}: not a bag directory (no metadata.yaml); give the directory '
                    f'run_trial.py wrote')
    return args


def held_out(name: str, chosen) -> bool:
    """Tell whether a manoeuvre is held out: chosen by name, else as trial_runs does."""
    from ship_sil.analysis import trial_runs as tr
    if chosen is not None:
        return name in chosen
    if name in tr.FIT_SET:
        return False
    return name in tr.STANDARD or name.startswith(('turn', 'pullout'))


def load(args) -> tuple:
    """Return ([(bag name, Recording, phases)], TrialBags) of the bags' finished manoeuvres."""
    from ship_sil.analysis.trial_bags import read_trial_bag
    bags = [read_trial_bag(path, args.max_gap) for path in args.bags]
    return split(bags), bags


def split(bags) -> list:
    """Return [(Recording, phases)] of the trial bags' finished manoeuvres."""
    from ship_sil.analysis.trial_bags import manoeuvres
    out = []
    for i, tb in enumerate(bags):
        for rec, phases in manoeuvres(tb):
            if len(bags) > 1:
                rec.name = f'{rec.name} (bag {i + 1})'
            out.append((rec, phases))
    return out


def base_vessel(args, bags) -> str:
    """Return the vessel (name or file) whose file the fitted one starts from."""
    if args.vessel:
        return args.vessel
    names = {tb.scenario.get('vessel') for tb in bags} - {None, ''}
    if len(names) != 1:
        raise ValueError('--vessel: the bags name ' + (
            f'several vessels ({", ".join(sorted(names))})' if names else 'no vessel') +
            '; give the vessel whose limits and thrusters the file keeps (--vessel NAME|FILE)')
    return names.pop()


def truth_of(bags, names) -> dict:
    """Return the true coefficients of SIL runs (the scenario's hull), else {}.

    Against a vessel (mode external) or a simulator of another project (its plant a command)
    the scenario's hull is not the plant's: none is known.
    """
    if any(tb.mode == 'external' or tb.plant != 'sim' for tb in bags):
        return {}
    hulls = [tb.scenario.get('hull') for tb in bags]
    if not hulls or any(not isinstance(h, dict) for h in hulls) or \
            any(h != hulls[0] for h in hulls):
        return {}
    hull = hulls[0]
    out = {k: float(hull.get(k, 0.0)) for k in names if k != 'cd'}
    if 'cd' in names:
        out['cd'] = float((hull.get('cross_flow') or {}).get('cd', 0.0))
    return out


def main(argv) -> int:
    """Read the bags, fit, validate, print, write the vessel file and the figures."""
    args = parse(argv)
    import math
    from ship_core.config import ConfigError
    from ship_sil.analysis import identify as idf
    from ship_sil.analysis import identify_report as report
    from ship_sil.bags.mcap_io import BagError
    from ship_sil.vessels import load_vessel
    try:
        runs, bags = load(args)
        base = base_vessel(args, bags)
        vessel = load_vessel(base, '--vessel')
        from ship_sil.analysis import actuator_wrench as aw
        wrench = aw.WRENCHES[args.wrench]
        if args.wrench == 'setpoints':
            bags = [aw.setpoint_wrench(tb, vessel) for tb in bags]
            runs = split(bags)
            wrench += f' of {vessel.name}'
    except (BagError, ConfigError, ValueError) as exc:
        print(f'{PROG}: {exc}', file=sys.stderr)
        return 2
    found = [r.name.split(' (bag')[0] for r, _ in runs]
    missing = [n for n in args.hold_out or () if n not in found]
    if missing:
        print(f'{PROG}: --hold-out: no manoeuvre {missing[0]!r} in the bags (they have: '
              f'{", ".join(dict.fromkeys(found))})', file=sys.stderr)
        return 2
    fit_runs = [(r, p) for r, p in runs if not held_out(r.name.split(' (bag')[0],
                                                        args.hold_out)]
    val_runs = [(r, p) for r, p in runs if (r, p) not in fit_runs]
    if not fit_runs:
        print(f'{PROG}: no manoeuvre left to fit on ({len(runs)} finished, all held out); '
              f'hold out fewer (--hold-out)', file=sys.stderr)
        return 2
    structure = args.structure or report.default_structure(vessel)
    cross = vessel.hull.cross_flow if vessel.hull.cross_flow.active else None
    names = idf.STRUCTURES[structure] + (('cd',) if cross is not None else ())
    from ship_sil.analysis import output_error as oe
    options = {'window': args.window, 'span': args.span or None, 'iv': args.iv,
               'current': not args.no_current, 'cross_flow': cross,
               'velocities': args.velocities}
    step = vessel.length / vessel.typical_speed / 40.0
    recs = [r for r, _ in fit_runs]
    delay = 0
    try:
        if args.delay > 0:
            top = int(round(args.delay / recs[0].period))
            delay, fitted, _ = oe.fit_delay(recs, range(0, top + 1), vessel.length, names,
                                            step=step, refined=15 * args.output_error,
                                            **options)
            recs = [idf.delayed(r, delay) for r in recs]
            val_runs = [(idf.delayed(r, delay), p) for r, p in val_runs]
        else:
            fitted = idf.fit(recs, names, **options)
        regression = fitted
        if args.output_error:
            fitted = oe.applied(fitted, oe.refine(
                fitted, recs, vessel.length, window=args.window, step=step,
                cross_flow=cross, current=not args.no_current))
    except idf.FitError as exc:
        print(f'{PROG}: {exc}', file=sys.stderr)
        return 1
    except ConfigError as exc:
        print(f'{PROG}: {exc}', file=sys.stderr)
        return 2
    validation = {}
    for rec, phases in val_runs:
        turns = [p for p in phases if p.phase != 'approach']
        after = turns[0].t if turns else rec.t[0]
        validation[rec.name] = report.validate(fitted, rec, after, args.window)
    resampled = sum(tb.resampled for tb in bags)
    print(f'{PROG}: {structure} structure fitted on {", ".join(r.name for r, _ in fit_runs)} '
          f'({fitted.samples} equations per line; velocities from the {args.velocities}, '
          f'filter {args.window:g} s, '
          + (f'integrated over {args.span:g} s' if args.span else 'at the samples') +
          f', {fitted.iv_done} of {args.iv} IV iterations); {len(bags)} bags, '
          f'{resampled} resampled onto a uniform grid '
          f'({sum(tb.dropped for tb in bags)} samples bridged)'
          + ('; refined by output error' if args.output_error else '')
          + f'; the wrench from {wrench}'
          + (f'; input delay {delay} periods ({delay * recs[0].period:.3g} s)'
             if args.delay > 0 else ''))
    for line in report.interval_lines(fitted, truth_of(bags, names)):
        print(line)
    vx, vy = fitted.current
    hx, hy = (report.Z95 * se for se in fitted.current_stderr)
    print(f'{"current":>12} ({vx:.4f}, {vy:.4f}) m/s +- ({hx:.2g}, {hy:.2g}) (95 %)')
    print('fit per degree of freedom: ' + ', '.join(
        f'{dof} R^2 {r2:.5f}, residual RMS {rms:.3g} {unit}'
        for dof, r2, rms, unit in zip(('surge', 'sway', 'yaw'), fitted.r2, fitted.residual_rms,
                                      ('N', 'N', 'N m')) if math.isfinite(r2)))
    bad = fitted.not_identifiable()
    print('not identifiable from these manoeuvres: ' +
          ('; '.join(f'{k} ({why})' for k, why in bad) if bad else 'none'))
    if bad and val_runs:
        for line in report.advice_lines(idf.advise(
                regression, recs, [r for r, _ in val_runs], window=args.window,
                span=args.span or None, current=not args.no_current, cross_flow=cross,
                velocities=args.velocities)):
            print(line)
    if fitted.clipped:
        print(f'clipped to 0 (fitted negative): {", ".join(fitted.clipped)}')
    errors = {n: v.errors for n, v in validation.items()}
    if errors:
        for line in report.validation_lines(errors):
            print(line)
    else:
        print('validation: no held-out manoeuvre in the bags (see --hold-out)')
    val = '; '.join(f'{n}: heading RMS {e["heading_rms"]:.3g} deg, surge RMS '
                    f'{100 * e["surge_rel"]:.3g} %' for n, e in errors.items()) or 'none'
    notes = (f'Identified from trial bags, not measured: the {structure} structure'
             f'{" with the cross-flow drag coefficient" if cross is not None else ""} fitted by '
             f'regression of the equations of motion (velocities from the '
             f'{args.velocities}, filter {args.window:g} s, '
             + (f'integrated over {args.span:g} s' if args.span else 'at the samples') +
             f', {fitted.iv_done} instrumental-variable iterations'
             + (', refined by output error' if args.output_error else '')
             + (f', an input delay of {delay * recs[0].period:.3g} s fitted'
                if args.delay > 0 else '') +
             ') on the manoeuvres '
             f'{", ".join(r.name for r, _ in fit_runs)} of the bags '
             f'{", ".join(str(b) for b in args.bags)} (the wrench from {wrench}), with a '
             f'fitted current ({vx:.4g}, '
             f'{vy:.4g}) m/s. Fit R^2 surge {fitted.r2[0]:.4f}, yaw {fitted.r2[2]:.4f}. Not '
             f'identifiable: {", ".join(k for k, _ in bad) or "none"}. Validated by simulation '
             f'on held-out manoeuvres: {val}. The limits, thrusters, nominal point and gains '
             f"are {vessel.name}'s; the coefficients not fitted are 0.")
    data = report.fitted_vessel_data(
        base, fitted.model, args.out.stem, f'{vessel.name} identified from trial bags '
        f'({vessel.description})', f'identified by scripts/identify_model.py from '
        f'{len(bags)} trial bags', notes)
    try:
        path = report.write_vessel_file(data, args.out, f'{vessel.name} identified from trial '
                                        f'bags (scripts/identify_model.py)')
    except OSError as exc:
        print(f'{PROG}: --out: cannot write {args.out} ({exc.strerror})', file=sys.stderr)
        return 2
    print(f'{PROG}: wrote {path}')
    if args.figures is not None:
        from ship_sil.analysis.identify_figures import file_name, validation_figure
        for name, v in validation.items():
            if v.errors['diverged']:
                continue
            try:
                png = validation_figure(v, name, args.figures / f'{file_name(name)}.png')
            except OSError as exc:
                print(f'{PROG}: --figures: cannot write into {args.figures} ({exc.strerror})',
                      file=sys.stderr)
                return 2
            print(f'{PROG}: wrote {png}')
    return 0


if __name__ == '__main__':
    _env.ensure()
    sys.exit(main(sys.argv[1:]))
