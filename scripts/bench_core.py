#!/usr/bin/env python3
"""Benchmark the numeric core: microseconds per plant, planner and controller step.

Usage: python scripts/bench_core.py [--scenario NAME|FILE] [--repeat N]

Each figure is the best of 7 runs of N consecutive steps along the scenario's own closed
loop (so the states are realistic), divided by N. Target: <= 30 us each on the reference
machine, far below one DDS round trip (~300 us).
"""

import argparse
import json
import os
from pathlib import Path
import platform
import sys
import time

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402
from bench import cpu_model  # noqa: E402


def main() -> int:
    _env.ensure()
    from ship_core.config import ConfigError
    from ship_core.frames import measured_yaw
    from ship_sil.run.closed_loop import build
    from ship_sil.scenario import load_scenario

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenario', default='paper')
    parser.add_argument('--repeat', type=int, default=5000)
    parser.add_argument('--json', help='also write the results to this file')
    args = parser.parse_args()
    try:
        scenario = load_scenario(args.scenario)
    except ConfigError as exc:
        print(f'bench_core: {exc}', file=sys.stderr)
        return 2
    n = args.repeat

    # Record n realistic inputs from the closed loop, then time each core on them alone.
    plant, planner, controller = build(scenario)
    states, refs, cmds = [], [], []
    for _ in range(n):
        x, y, psi, u, v, r = plant.state
        ref = planner.reference()
        c = controller.compute(x, y, measured_yaw(psi), u, v, r, ref)
        states.append((x, y, measured_yaw(psi), u, v, r))
        refs.append(ref)
        cmds.append((c.tau_u, c.tau_r))
        plant.step(c.tau_u, c.tau_r)
        planner.advance()

    def time_plant():
        p = build(scenario)[0]
        t0 = time.perf_counter()
        for tau_u, tau_r in cmds:
            p.step(tau_u, tau_r)
        return time.perf_counter() - t0

    def time_planner():
        pl = build(scenario)[1]
        t0 = time.perf_counter()
        for _ in range(n):
            pl.reference()
            pl.advance()
        return time.perf_counter() - t0

    def time_controller():
        compute = controller.compute
        t0 = time.perf_counter()
        for s, ref in zip(states, refs):
            compute(*s, ref)
        return time.perf_counter() - t0

    results = {
        'scenario': scenario.name,
        'plant_substeps': scenario.plant_substeps,
        'planner_substeps': scenario.planner_substeps,
        'steps_per_run': n,
        'cpu': cpu_model(),
        'cores': os.cpu_count(),
        'python': platform.python_version(),
    }
    for name, fn in (('plant_step_us', time_plant), ('planner_step_us', time_planner),
                     ('controller_step_us', time_controller)):
        results[name] = round(min(fn() for _ in range(7)) / n * 1e6, 2)
    print(f'numeric core, scenario {scenario.name} ({results["cpu"]}, {results["cores"]} cores, '
          f'Python {results["python"]})')
    print(f'  {"step":<12} {"us/step":>8}  target')
    for key, label in (('plant_step_us', 'plant'), ('planner_step_us', 'planner'),
                       ('controller_step_us', 'controller')):
        flag = 'ok' if results[key] <= 30.0 else 'OVER'
        print(f'  {label:<12} {results[key]:8.2f}  <= 30 {flag}')
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
