"""Analyse a bag of run_sil.py: metrics.json and the paper's figures; compare two runs.

Usage: python scripts/analyze_bag.py BAG [--out DIR] [--compare BAG2 [--labels A,B]]
                                     [--position-threshold M] [--heading-threshold RAD]
                                     [--transient S] [--zoom S]

Writes DIR/metrics.json (settling times, errors after the transient, final errors, control
effort, message rates and gaps per topic, the scenario stored in the bag; heading errors
against the heading the law tracked: for a law that crabs, the robust law, its own, with those
against the planner's heading as planner_heading_*; on a route the cross- and along-track
errors) and PNG figures in the layout of the paper's Figs. 3-12 (default DIR: BAG/analysis).
With --compare, also the
second run's metrics, overlaid figures (compare_*.png) and compare.json, and prints a table of
metric differences. Two runs of two controllers (run_sil.py --controller, the scenario's
law) are told apart by their controllers (the paper law, the robust law, a command's
program) in the legends and the table, or by ``--labels``. Reads the bag with pure-Python
libraries; needs no ROS.
"""

import argparse
import json
import math
from pathlib import Path
import sys

from ship_sil.analysis.metrics import compare, load_run, metrics, run_names
from ship_sil.bags.mcap_io import BagError


def _clean(x):
    """Return x with inf/NaN replaced by None, so that the JSON is standard."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def main(argv=None) -> int:
    """Analyse the bag of the command line; return the exit code (2: bad input, one line)."""
    p = argparse.ArgumentParser(prog='analyze_bag.py', description=__doc__.splitlines()[0])
    p.add_argument('bag', type=Path)
    p.add_argument('--out', type=Path, help='output directory (default: BAG/analysis)')
    p.add_argument('--compare', type=Path, metavar='BAG2', help='a second run to compare')
    p.add_argument('--labels', metavar='A,B', help='names of the two runs in the comparison '
                   '(default: their controllers, when these differ)')
    p.add_argument('--position-threshold', type=float, default=0.1, metavar='M')
    p.add_argument('--heading-threshold', type=float, default=0.05, metavar='RAD')
    p.add_argument('--transient', type=float, metavar='S',
                   help='start of the after-transient window (default: the settling time)')
    p.add_argument('--zoom', type=float, default=70.0, metavar='S',
                   help='length of the zoomed panels (default 70 s, as in the paper)')
    args = p.parse_args(argv)
    for name in ('position_threshold', 'heading_threshold', 'zoom'):
        if not getattr(args, name) > 0:
            print(f'analyze_bag: --{name.replace("_", "-")} must be positive', file=sys.stderr)
            return 2
    labels = None
    if args.labels is not None:
        labels = [x.strip() for x in args.labels.split(',')]
        if not args.compare or len(labels) != 2 or not all(labels):
            print('analyze_bag: --labels: give two names, A,B, with --compare', file=sys.stderr)
            return 2
    args.labels = labels
    out = args.out or args.bag / 'analysis'
    try:
        runs = [load_run(args.bag)] + ([load_run(args.compare)] if args.compare else [])
    except BagError as exc:
        print(f'analyze_bag: {exc}', file=sys.stderr)
        return 2
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f'analyze_bag: cannot create {out}: {exc.strerror}', file=sys.stderr)
        return 2
    try:
        paths = report(args, runs, out)
    except OSError as exc:  # e.g. the disk filled up while writing
        print(f'analyze_bag: cannot write into {out}: {exc.strerror or exc}', file=sys.stderr)
        return 1
    print(f'analyze_bag: wrote {out / "metrics.json"} and {len(paths)} figures in {out}')
    return 0


def print_legs(mission: dict) -> None:
    """Print the route's waypoints as the ship reached them, and its legs with their errors."""
    last = mission['last_waypoint_reached_t_s']
    print(f'route: {mission["waypoints_reached"]} of {mission["waypoints_total"]} waypoints '
          f'reached by the ship (within {mission["waypoint_tolerance_m"]:g} m), '
          f'{mission["legs_completed"]} of {mission["legs_total"]} legs completed, the last '
          f'waypoint {"at t = %.1f s" % last if last is not None else "not reached"} '
          f'(the reference: {mission["legs_completed_by_reference"]} legs); '
          f'{mission["route_length_m"]:.1f} m in {mission["route_duration_s"]:.1f} s')
    print(f'{"waypoint":>8} {"reached":>8} {"at t s":>8} {"closest m":>10} {"at t s":>8}')
    for p in mission['waypoint_passes']:
        if p['closest_m'] is None:
            continue
        at = f'{p["reached_t_s"]:8.1f}' if p['reached'] else f'{"-":>8}'
        print(f'{p["waypoint"]:>8} {"yes" if p["reached"] else "no":>8} {at} '
              f'{p["closest_m"]:10.3g} {p["closest_t_s"]:8.1f}')
    if 'coverage' in mission:
        c = mission['coverage']
        print(f'survey coverage: {100 * c["fraction"]:.2f} % of the area within '
              f'{c["swath_half_width_m"]:g} m of the ship\'s track ({c["gap_cells"]} gap cells '
              f'of {c["cell_m"]:.3g} m)')
    print(f'{"leg":>4} {"waypoints":>10} {"length m":>9} {"done":>5} {"cross rms m":>12} '
          f'{"cross max m":>12} {"along rms m":>12} {"along max m":>12}')
    for row in mission['legs']:
        errors = ''.join(f'{row[k]:12.4g} ' for k in ('cross_track_rms_m', 'cross_track_max_m',
                                                      'along_track_rms_m', 'along_track_max_m')
                         ) if 'cross_track_rms_m' in row else f'{"(no samples)":>12}'
        print(f'{row["leg"]:>4} {row["from_waypoint"]:>4} -> {row["to_waypoint"]:<3}'
              f'{row["length_m"]:9.1f} {"yes" if row["completed"] else "no":>5} {errors}')


def report(args, runs, out: Path) -> list:
    """Write metrics.json (and the comparison) and the figures; print the summary."""
    from ship_sil.analysis.figures import figures  # matplotlib: only when drawing
    ms = [metrics(r, args.position_threshold, args.heading_threshold, args.transient)
          for r in runs]
    (out / 'metrics.json').write_text(json.dumps(_clean(ms[0]), indent=2) + '\n')
    paths = figures(runs[:1], out, args.zoom)
    m = ms[0]
    print(f'analyze_bag: {args.bag}: position error < {args.position_threshold:g} m from '
          f't = {m["position_settling_s"]:.2f} s, heading error < {args.heading_threshold:g} '
          f'rad from t = {m["heading_settling_s"]:.2f} s; final {m["final"]["position_m"]:.3g} '
          f'm, {m["final"]["heading_rad"]:.3g} rad')
    if m['heading_reference'] == 'law':  # a crabbing law: judged against its own heading
        print(f"analyze_bag: the heading error is against the law's own heading reference "
              f"(controller/estimate crab_yaw); against the planner's heading: < "
              f'{args.heading_threshold:g} rad from t = {m["planner_heading_settling_s"]:.2f} s, '
              f'largest after the transient '
              f'{m["after_transient"]["planner_heading_max_rad"]:.3g} rad, final '
              f'{m["final"]["planner_heading_rad"]:.3g} rad')
    if 'mission' in m:
        print_legs(m['mission'])
    if args.compare:
        (out / 'metrics_compare.json').write_text(json.dumps(_clean(ms[1]), indent=2) + '\n')
        rows = compare(ms[0], ms[1])
        (out / 'compare.json').write_text(json.dumps(_clean(
            [{'metric': k, 'a': a, 'b': b, 'b_minus_a': d} for k, a, b, d in rows]),
            indent=2) + '\n')
        labels = args.labels
        if labels is None and runs[0].controller != runs[1].controller:
            labels = run_names(runs)  # runs of two controllers: named by them
        paths += figures(runs, out, args.zoom, prefix='compare_', labels=labels)
        a, b = labels or ('a', 'b')
        print(f'\n{"metric":<44}{a[:13]:>14}{b[:13]:>14}{"b - a":>14}')
        for k, a, b, d in rows:
            print(f'{k:<44}{a:14.6g}{b:14.6g}{d:14.6g}')
    return paths
