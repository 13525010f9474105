#!/usr/bin/env python3
"""Benchmark the SIL: lockstep speed against the middleware floor, loss, real-time latency.

Usage: python scripts/bench.py [--quick] [--json FILE] [--profile]
       python scripts/bench.py --plants [--plant CMD] [--pairs N] [--duration S]

Measures, in one run on this machine:

1. the middleware floor: a bare two-process rclpy ping-pong round trip (ship_sil.tools.pingpong,
   same DDS, QoS and executor as the nodes);
2. the ``paper`` scenario (450 s) in lockstep at 50 Hz and at 100 Hz, one process per node
   and then ``--in-process`` (every node in one process): bring-up, stepping and shut-down
   wall times, real-time factor, per-step cost and its ratio to the floor, and messages
   published and recorded per topic;
3. 30 s of ``--realtime`` at 50 Hz: odometry-to-command latency (p50, p99) in the
   controller and the jitter of the plant's step period;
4. with ``--profile``: where each node's time goes (cProfile of the spin loops), and
   that of the one loop of ``--in-process``;
5. with ``--allocator-hop``: what a node between the controller and the plant (the boat-side
   allocator run in the SIL's loop) would add to every lockstep step: the ping-pong round
   trip against the same loop through a third process, in alternating pairs.
6. with ``--plants``: only the lockstep loop with the built-in plant and with a plant of
   another project (``--plant CMD``, run as ``--plant CMD --plant-clock sim``; default the
   example ``examples/twin_hull_plant``), in alternating pairs of the same ``paper`` run:
   steps per second of each (median over the pairs) and their ratio.

Prints a table and writes the numbers as JSON (default: log/bench.json). Nothing is asserted:
this is a measurement, not a test. ``--quick`` shortens every part (for a smoke check).
"""

import argparse
import json
import os
from pathlib import Path
import platform
import re
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402


#: (label, scenario, extra run_sil arguments) of the lockstep runs ('100hz': paper at 100 Hz).
LOCKSTEP_RUNS = (('lockstep_50hz', 'paper', []), ('lockstep_100hz', '100hz', []),
                 ('inprocess_50hz', 'paper', ['--in-process']),
                 ('inprocess_100hz', '100hz', ['--in-process']))


def cpu_model() -> str:
    """Return the CPU model name of this machine."""
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or 'unknown'


def floor(count: int, relay: bool = False) -> dict:
    """Measure the ping-pong round trip (through a relay); return its statistics in us."""
    from ship_sil.run.isolation import isolated_env
    env = isolated_env()
    tool = [sys.executable, '-m', 'ship_sil.tools.pingpong']
    helpers = [subprocess.Popen([*tool, role, '--timeout', '300'], env=env)
               for role in (('echo', 'relay') if relay else ('echo',))]
    try:
        out = subprocess.run([*tool, 'ping', '--count', str(count),
                              *(['--relay'] if relay else [])], env=env, capture_output=True,
                             text=True, timeout=300, check=True).stdout
    finally:
        for h in helpers:
            h.terminate()
            h.wait(30)
    rtt = sorted(json.loads(out)['rtt_s'])
    return {'n': len(rtt), 'median_us': statistics.median(rtt) * 1e6,
            'p99_us': rtt[int(0.99 * (len(rtt) - 1))] * 1e6,
            'mean_us': statistics.fmean(rtt) * 1e6}


def run_sil(args: list) -> dict:
    """Run scripts/run_sil.py and parse its summary."""
    proc = subprocess.run([sys.executable, str(_env.ROOT / 'scripts' / 'run_sil.py'), *args],
                          capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        raise SystemExit(f'bench: run_sil.py {" ".join(args)} failed:\n{proc.stderr[-2000:]}')
    out = proc.stdout
    m = re.search(r'stepping took ([0-9.]+) s \(([0-9.]+)x real time, ([0-9.]+) ms per step\);'
                  r' ([0-9.]+) s in all(?: \(bring-up ([0-9.]+) s, shut-down and bag '
                  r'([0-9.]+) s\))?', out)
    res = {'stepping_s': float(m.group(1)), 'rtf': float(m.group(2)),
           'per_step_us': float(m.group(3)) * 1e3, 'total_s': float(m.group(4))}
    if m.group(5):
        res.update(bring_up_s=float(m.group(5)), shut_down_s=float(m.group(6)))
    res['topics'] = {t: {'recorded': int(r), 'published': int(p), 'expected': int(e)}
                     for t, r, p, e in re.findall(
                         r'^\s+(\S+)\s+(\d+) messages recorded, (\d+) published '
                         r'\(of (\d+) samples', out, re.M)}
    res['timing'] = {w: {'p50_us': float(a), 'p99_us': float(b), 'max_us': float(c)}
                     for w, a, b, c in re.findall(
                         r'timing (\S+): p50 (\d+) us, p99 (\d+) us, max (\d+) us', out)}
    res['warnings'] = re.findall(r'^\s+(\w+: \{.*\})$', out, re.M)
    return res


def profile_summary(prof_dir: Path, top: int = 6) -> dict:
    """Return, per node, the share of its spin loop in the numeric core and the top calls."""
    import pstats
    core = ('ship_plant/plant.py', 'ship_plant/model.py', 'ship_planner/planner.py',
            'ship_planner/paths.py', 'ship_controller/backstepping.py')
    out = {}
    for f in sorted(prof_dir.glob('*.prof')):
        st = pstats.Stats(str(f))
        total = st.total_tt
        core_tt = sum(v[2] for k, v in st.stats.items() if any(c in k[0] for c in core))
        rows = sorted(st.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:top]
        out[f.stem] = {
            'total_s': total, 'numeric_core_share': core_tt / total if total else 0.0,
            'top_own_time': [(f'{Path(k[0]).name}:{k[2]}', round(v[2] / total, 3))
                             for k, v in rows]}
    return out


def main() -> int:
    _env.ensure()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--quick', action='store_true', help='short runs (a smoke check)')
    p.add_argument('--json', type=Path, default=_env.ROOT / 'log' / 'bench.json')
    p.add_argument('--profile', action='store_true', help='also profile a lockstep run')
    p.add_argument('--allocator-hop', action='store_true',
                   help='only measure the cost of one more process in the loop (3 pairs)')
    p.add_argument('--plants', action='store_true',
                   help='only step the lockstep loop with the built-in plant and with --plant '
                        'CMD, in alternating pairs; print steps/s of each and their ratio')
    p.add_argument('--plant', default=EXAMPLE_PLANT, metavar='CMD',
                   help='with --plants: the plant of another project (default: the example '
                        'twin_hull_plant)')
    p.add_argument('--pairs', type=int, default=3, help='with --plants: pairs of runs (3)')
    p.add_argument('--duration', type=float, default=60.0,
                   help='with --plants: sim seconds per run (60)')
    args = p.parse_args()
    if args.allocator_hop:
        return allocator_hop(1000 if args.quick else 5000)
    if args.plants:
        if args.pairs < 1 or not args.duration > 0:
            print('bench: --pairs must be at least 1 and --duration positive', file=sys.stderr)
            return 2
        return plants(args.plant, args.pairs, 10.0 if args.quick else args.duration, args.json)
    duration = ['--duration', '30'] if args.quick else []
    results = {'machine': {'cpu': cpu_model(), 'cores': os.cpu_count(),
                           'python': platform.python_version()}}
    with tempfile.TemporaryDirectory(prefix='ship-bench-') as tmp:
        tmp = Path(tmp)
        print('bench: middleware floor (ping-pong) ...', flush=True)
        results['floor'] = floor(1000 if args.quick else 5000)
        scen100 = tmp / 'paper_100hz.yaml'
        scen100.write_text('base: paper\nname: paper_100hz\ncontrol_rate: 100\n')
        for label, scen, extra in LOCKSTEP_RUNS:
            print(f'bench: {label} ...', flush=True)
            results[label] = run_sil(['--scenario', str(scen100) if scen == '100hz' else scen,
                                      *extra, *duration, '--out', str(tmp / label)])
            results[label]['ratio_to_floor'] = (results[label]['per_step_us']
                                                / results['floor']['median_us'])
        print('bench: realtime_50hz ...', flush=True)
        results['realtime_50hz'] = run_sil(['--realtime', '--duration', '10' if args.quick
                                            else '30', '--report-timing', '--out',
                                            str(tmp / 'rt')])
        if args.profile:
            print('bench: profiled lockstep run ...', flush=True)
            run_sil(['--duration', '60', '--profile', str(tmp / 'prof'), '--no-record'])
            results['profile'] = profile_summary(tmp / 'prof')
            run_sil(['--duration', '60', '--profile', str(tmp / 'prof1'), '--no-record',
                     '--in-process'])
            results['profile'].update({f'in-process ({k})': v for k, v in
                                       profile_summary(tmp / 'prof1').items()})
    report(results)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(results, indent=2) + '\n')
    print(f'bench: results written to {args.json}')
    return 0


#: The example plant of another project as --plant CMD (docs/plant_interface.md).
EXAMPLE_PLANT = ('{python} -m twin_hull_plant.node --ros-args -r __ns:={namespace} '
                 '--params-file '
                 f'{_env.ROOT / "examples/twin_hull_plant/config/twin_hull_plant.yaml"} '
                 '-p scenario:={scenario} -p mode:={mode} '
                 '-p odom_subscribers:={odom_subscribers} '
                 '-p clock_subscribers:={clock_subscribers}')


def plants(command: str, pairs: int, duration: float, json_path: Path) -> int:
    """Print the lockstep steps/s with the built-in plant and with command, alternating."""
    rows = []
    with tempfile.TemporaryDirectory(prefix='ship-bench-plants-') as tmp:
        for i in range(pairs):
            row = {}
            for label, extra in (('built-in', []),
                                 ('foreign', ['--plant', command, '--plant-clock', 'sim'])):
                r = run_sil(['--duration', f'{duration:g}', *extra, '--out',
                             str(Path(tmp) / f'{label}{i}')])
                row[label] = r['stepping_s'] and round(duration * 50 / r['stepping_s'], 1)
            rows.append(row)
            print(f'pair {i + 1}: built-in plant {row["built-in"]:.0f} steps/s, plant of '
                  f'another project {row["foreign"]:.0f} steps/s '
                  f'({row["foreign"] / row["built-in"]:.2f} x)', flush=True)
    built_in = statistics.median(r['built-in'] for r in rows)
    foreign = statistics.median(r['foreign'] for r in rows)
    print(f'lockstep, paper at 50 Hz, {duration:g} s per run, {pairs} pairs: built-in plant '
          f'{built_in:.0f} steps/s, plant of another project {foreign:.0f} steps/s (median); '
          f'ratio {foreign / built_in:.2f}')
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(json.dumps({'plants': {'command': command, 'duration_s': duration,
                                                'pairs': rows, 'built_in_steps_s': built_in,
                                                'foreign_steps_s': foreign,
                                                'ratio': foreign / built_in}}, indent=2) + '\n')
    return 0


def allocator_hop(count: int, pairs: int = 3) -> int:
    """Print the round trip with and without a third process on the loop, alternating."""
    rows = []
    for i in range(pairs):
        two, three = floor(count), floor(count, relay=True)
        rows.append((two['median_us'], three['median_us']))
        print(f'pair {i + 1}: controller-plant loop {two["median_us"]:.0f} us, through a relay '
              f'{three["median_us"]:.0f} us: +{three["median_us"] - two["median_us"]:.0f} us '
              f'({three["median_us"] / two["median_us"]:.2f} x)', flush=True)
    extra = statistics.median(b - a for a, b in rows)
    print(f'one more process on the loop adds a median {extra:.0f} us per round trip '
          f'(median of {pairs} pairs of {count} round trips each)')
    return 0


def report(r: dict) -> None:
    """Print the results as a table."""
    m, f = r['machine'], r['floor']
    print(f'\nmachine: {m["cpu"]}, {m["cores"]} cores, Python {m["python"]}')
    print(f'middleware floor (ping-pong round trip): median {f["median_us"]:.0f} us, '
          f'p99 {f["p99_us"]:.0f} us over {f["n"]}')
    print(f'\n{"run":<16}{"bring-up":>10}{"stepping":>10}{"shut-down":>11}{"RTF":>8}'
          f'{"us/step":>9}{"x floor":>9}  loss')
    for label in [run[0] for run in LOCKSTEP_RUNS] + ['realtime_50hz']:
        x = r[label]
        lost = sum(t['published'] - t['recorded'] for t in x['topics'].values())
        ratio = f'{x["ratio_to_floor"]:9.2f}' if 'ratio_to_floor' in x else f'{"":>9}'
        print(f'{label:<16}{x.get("bring_up_s", 0):9.2f}s{x["stepping_s"]:9.2f}s'
              f'{x.get("shut_down_s", 0):10.2f}s{x["rtf"]:8.1f}{x["per_step_us"]:9.0f}'
              f'{ratio}  {lost} of {sum(t["published"] for t in x["topics"].values())}')
    for what, t in r['realtime_50hz']['timing'].items():
        print(f'realtime {what}: p50 {t["p50_us"]:.0f} us, p99 {t["p99_us"]:.0f} us, '
              f'max {t["max_us"]:.0f} us')
    for w in r['realtime_50hz']['warnings']:
        print(f'realtime counters: {w}')
    for node, pr in r.get('profile', {}).items():
        top = ', '.join(f'{name} {share:.0%}' for name, share in pr['top_own_time'][:4])
        print(f'profile {node}: numeric core {pr["numeric_core_share"]:.1%} of the spin loop; '
              f'top: {top}')


if __name__ == '__main__':
    sys.exit(main())
