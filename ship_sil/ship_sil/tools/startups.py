"""Start many short runs in a row; count the ones that did not start cleanly.

``scripts/startup_stress.py --runs 100 --controller CMD`` runs ``run_sil.py`` that many times
with a short duration, rotating through every order of starting the four processes and
through start delays (0 to 1 s between processes), so that DDS discovery matches readers in
every order and late. A run counts as clean when it exits 0 (or the given exit code) with
every step's odometry and command in its bag. It prints one line per run and a summary (clean
runs, stalls, other failures, bring-up p50 and max) and writes the numbers as JSON. Nothing is
asserted: a measurement of the start-up handshake (ship_ros_common.startup), not a test.

``--plant CMD`` runs a simulator of another project as the plant (run_sil.py's ``--plant CMD
--plant-clock sim``, docs/plant_interface.md), whose own start-up then is the one measured
against the SIL's nodes.
"""

import argparse
import itertools
import json
from pathlib import Path
import re
import statistics
import subprocess
import sys
import tempfile

from ship_sil.run.launch import MODULES

ROOT = Path(__file__).resolve().parents[3]
DELAYS = (0.0, 0.25, 1.0)  # run_sil.py --start-delay, rotated


def parse_args(argv):
    p = argparse.ArgumentParser(prog='startup_stress.py', description=__doc__.splitlines()[0])
    p.add_argument('--runs', type=int, default=100, help='how many runs (default 100)')
    p.add_argument('--duration', type=float, default=1.0, help='sim seconds per run (1)')
    p.add_argument('--controller', default='paper', help='as run_sil.py --controller')
    p.add_argument('--plant', default='sim', help='sim (default), or the command line of a '
                   'simulator of another project (as run_sil.py --plant CMD --plant-clock sim)')
    p.add_argument('--realtime', action='store_true', help='as run_sil.py --realtime')
    p.add_argument('--expect', type=int, default=0, help='the exit code of a clean run (0)')
    p.add_argument('--json', type=Path, default=ROOT / 'log' / 'startups.json',
                   help='where to write the numbers (log/startups.json)')
    return p.parse_args(argv)


def one_run(i: int, order: str, delay: float, args, out: Path) -> dict:
    """Run run_sil.py once; return what came of it."""
    bag = out / f'run{i:03d}'
    cmd = [sys.executable, str(ROOT / 'scripts' / 'run_sil.py'), '--duration',
           f'{args.duration:g}', '--controller', args.controller, '--start-order', order,
           '--start-delay', f'{delay:g}', '--out', str(bag), '--log-dir', str(out / 'logs')] + \
        ['--realtime'] * args.realtime
    if args.plant != 'sim':
        cmd += ['--plant', args.plant, '--plant-clock', 'sim']
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)
    counts = {m.group(1): int(m.group(2)) for m in re.finditer(
        r'^\s+/ship/(odom|cmd_wrench)\s+(\d+) messages recorded', proc.stdout, re.M)}
    expected = re.search(r'/ship/odom .*\(of (\d+) samples', proc.stdout)
    steps = int(expected.group(1)) if expected else None
    bring_up = re.search(r'bring-up ([0-9.]+) s', proc.stdout)
    clean = proc.returncode == args.expect and steps is not None and \
        counts.get('odom') == steps and counts.get('cmd_wrench', 0) >= steps
    why = next((ln for ln in proc.stderr.splitlines() if ln.startswith('run_sil: ')), '')
    return {'run': i, 'order': order, 'delay': delay, 'exit': proc.returncode,
            'clean': clean, 'stalled': 'stalled' in proc.stderr, 'counts': counts,
            'bring_up_s': float(bring_up.group(1)) if bring_up else None, 'why': why}


def main(argv) -> int:
    """Run the stress loop; return 0 (the numbers are the result)."""
    args = parse_args(argv)
    if args.runs < 1 or not args.duration > 0:
        print('startup_stress: --runs must be at least 1 and --duration positive',
              file=sys.stderr)
        return 2
    orders = [','.join(p) for p in itertools.permutations(MODULES)]
    results = []
    with tempfile.TemporaryDirectory(prefix='ship-startups-') as tmp:
        for i in range(args.runs):
            r = one_run(i, orders[i % len(orders)], DELAYS[(i // len(orders)) % len(DELAYS)],
                        args, Path(tmp))
            results.append(r)
            print(f'run {i:3d}  order {r["order"]:<36} delay {r["delay"]:4.2f} s  exit '
                  f'{r["exit"]}  {"clean" if r["clean"] else "NOT CLEAN " + r["why"]}  '
                  f'bring-up {r["bring_up_s"]} s', flush=True)
    ups = [r['bring_up_s'] for r in results if r['bring_up_s'] is not None]
    summary = {'runs': len(results), 'clean': sum(r['clean'] for r in results),
               'stalled': sum(r['stalled'] for r in results),
               'bring_up_p50_s': statistics.median(ups) if ups else None,
               'bring_up_max_s': max(ups) if ups else None, 'controller': args.controller,
               'plant': args.plant, 'realtime': args.realtime}
    print(f'startups: {summary["clean"]} of {summary["runs"]} clean, {summary["stalled"]} '
          f'stalled; bring-up p50 {summary["bring_up_p50_s"]} s, max '
          f'{summary["bring_up_max_s"]} s')
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({'summary': summary, 'runs': results}, indent=1) + '\n')
    return 0
