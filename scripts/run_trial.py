#!/usr/bin/env python3
"""Run a trial set with the boat-side trial node, in the SIL or against a vessel; record it.

python scripts/run_trial.py [--vessel NAME] [--trial-set FILE] [--out DIR] [--overwrite]
    [--position-noise M] [--heading-noise DEG] [--velocity-noise M/S] [--current M/S,DEG]
    [--seed N] [--plant sim|external|CMD] [--plant-clock wall|sim] [--realtime]
    [--namespace NS]

The trial node (ship_trials/ship_trials/trial_node.py) is the run's controller, started by
run_sil.py's --controller mechanism (docs/controller_interface.md): it answers each odometry
sample with the trial's command and publishes each phase on trial/phase, which the bag
records with the odometry and the commands. In the SIL (--plant sim, the default) the
plant is the library vessel --vessel in lockstep, from rest at the origin, with the
odometry noise and the current given (the scenario's odometry and disturbance fields);
against a vessel (--plant external: a driver already running; --plant CMD: run_sil starts
the driver) the node runs on the wall clock with its watchdog on stale odometry; against a
simulator of another project (--plant CMD --plant-clock sim: it publishes /clock and keeps
the plant contract of docs/plant_interface.md) in lockstep, or on the wall clock with
--realtime. The trial
set is a YAML file (ship_trials.trial_core; e.g. ship_trials/config/trials_paper.yaml),
by default the vessel's standard set (ship_sil/ship_sil/analysis/trial_runs.py) with
generous safety rules. The run ends GRACE (2 s) after the trial's final phase, done or
aborted (run_sil.py --until on trial/phase): in the SIL 2 s of sim time, against a vessel 2 s
of wall time, with zero thrust commanded and recorded meanwhile. The run's duration, the
longest the trial can take (the trial set's time limit at most) plus MARGIN (2 s), is the
backstop: a run that gets there without a final phase ends then, and fails.

Exit codes: 0 the trial ran to its end; 4 a safety rule aborted it (the bag is complete and
says why); 2 a bad option (one line); otherwise run_sil.py's (1 a failed run, 3 a contract
breach, 130 interrupted). Then: python scripts/identify_model.py BAG --out my_boat.yaml.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402
from _options import add_odometry_noise, current, parser  # noqa: E402

PROG = 'run_trial.py'
#: The margin of the run beyond the longest the trial can take [s].
MARGIN = 2.0
#: How long the run goes on after the trial's final phase (zero thrust, recorded) [s].
GRACE = 2.0
#: The run's end condition on trial/phase: the trial node's final phase (run_sil.py --until).
FINAL_PHASES = 'phase=done,aborted'
#: Against a vessel: the least odometry timeout of the default trial set [s].
WALL_ODOM_TIMEOUT = 0.5


def parse(argv):
    """Return the options (exit 2 with one line for a bad one)."""
    p = parser(PROG, __doc__.splitlines()[0])
    p.add_argument('--vessel', default='paper',
                   help='the library vessel sailed in the SIL, whose standard trial set is the '
                        'default (default paper)')
    p.add_argument('--trial-set', type=Path, metavar='FILE',
                   help="a trial set file (YAML: manoeuvres and safety); default: the vessel's "
                        'standard set')
    p.add_argument('--out', type=Path, metavar='DIR',
                   help='the bag directory (default: bags/<UTC time>_trial_<vessel>/)')
    p.add_argument('--overwrite', action='store_true', help='replace an existing --out bag')
    add_odometry_noise(p, 'SIL: ')
    p.add_argument('--current', type=current, default=(0.0, 0.0), metavar='M/S,DEG',
                   help='SIL: a constant current (speed, direction it flows towards from +x)')
    p.add_argument('--seed', type=int, default=0, help='SIL: seed of the noise (default 0)')
    p.add_argument('--plant', default='sim', metavar='sim|external|CMD',
                   help='sim: the SIL (lockstep, default); external or CMD: a vessel through '
                        'its driver, on the wall clock (run_sil.py --plant)')
    p.add_argument('--plant-clock', choices=('wall', 'sim'), default='wall',
                   help="with --plant CMD: wall (a vessel's driver, default) or sim (a "
                        'simulator of another project that publishes /clock and steps in '
                        'lockstep: docs/plant_interface.md)')
    p.add_argument('--realtime', action='store_true',
                   help='with --plant-clock sim: the simulator paces itself on the wall clock '
                        '(run_sil.py --realtime)')
    p.add_argument('--namespace', default='/ship', help='ROS namespace of the run (/ship)')
    args = p.parse_args(argv)
    if args.plant_clock == 'sim' and args.plant in ('sim', 'external'):
        p.error('--plant-clock sim: is for --plant CMD, a simulator of another project')
    if args.realtime and args.plant_clock != 'sim':
        p.error('--realtime: is for --plant CMD --plant-clock sim (a vessel runs on the wall '
                'clock anyway)')
    if not 0 <= args.seed < 2 ** 31:
        p.error(f'--seed: expected 0 to {2 ** 31 - 1}, got {args.seed}')
    noisy = args.position_noise or args.heading_noise or args.velocity_noise or \
        args.current[0]
    if args.plant != 'sim' and noisy:
        p.error('--position-noise, --heading-noise, --velocity-noise and --current are the '
                "SIL's; a vessel has its own: drop them or use --plant sim")
    return args


def trial_set(args, vessel):
    """Return the TrialSet: the file's, or the vessel's standard set with its safety."""
    from ship_sil.analysis import trial_runs as tr
    from ship_trials.trial_core import load_trial_set, TrialSet
    if args.trial_set is not None:
        return load_trial_set(args.trial_set)
    manoeuvres = tuple(tr.standard_set(vessel))
    safety = tr.set_safety(vessel, manoeuvres)
    if args.plant != 'sim':
        from dataclasses import replace
        safety = replace(safety, odom_timeout=max(safety.odom_timeout, WALL_ODOM_TIMEOUT))
    return TrialSet(manoeuvres, safety)


def scenario_data(args, vessel, trials) -> dict:
    """Return the scenario of the run: the vessel from rest at the origin, noise, current."""
    import math
    speed, direction = args.current
    from ship_sil.scenario import PAPER
    rate = PAPER.control_rate  # the scenario's rate: the duration is whole periods of it
    longest = min(trials.longest, trials.safety.time_max) + MARGIN
    data = {'name': f'trial_{vessel.name}', 'vessel': args.vessel,
            'duration': math.ceil(round(longest * rate, 6)) / rate,
            'initial_state': {'x': 0.0, 'y': 0.0, 'psi': 0.0, 'u': 0.0, 'v': 0.0, 'r': 0.0},
            'seed': args.seed}
    if speed > 0:
        data['disturbance'] = {'current': {'speed': speed,
                                           'direction': math.radians(direction)}}
    if args.position_noise or args.heading_noise or args.velocity_noise:
        data['odometry'] = {'position_sigma': args.position_noise,
                            'heading_sigma': math.radians(args.heading_noise),
                            'velocity_sigma': args.velocity_noise,
                            'yaw_rate_sigma': args.velocity_noise / vessel.length}
    return data


def main(argv) -> int:
    """Write the trial set and the scenario, run the SIL with the trial node, report."""
    args = parse(argv)
    import datetime
    import tempfile
    from ship_core.config import ConfigError
    from ship_ros_common.topics import TOPIC_TRIAL_PHASE
    from ship_sil import yaml_io
    from ship_sil.analysis.trial_bags import read_trial_bag
    from ship_sil.bags.mcap_io import BagError
    from ship_sil.run import cli
    from ship_sil.scenario import load_scenario
    from ship_sil.vessels import load_vessel
    from ship_trials.trial_core import trial_set_dict
    try:
        vessel = load_vessel(args.vessel, '--vessel')
        trials = trial_set(args, vessel)
    except ConfigError as exc:
        print(f'{PROG}: {exc}', file=sys.stderr)
        return 2
    tmp = tempfile.TemporaryDirectory(prefix='run-trial-')
    trial_file = Path(tmp.name) / 'trials.yaml'
    trial_file.write_text(yaml_io.dump(trial_set_dict(trials), sort_keys=False))
    scenario_file = Path(tmp.name) / f'trial_{vessel.name}.yaml'
    scenario_file.write_text(yaml_io.dump(scenario_data(args, vessel, trials),
                                          sort_keys=False))
    try:
        scenario = load_scenario(str(scenario_file))
    except ConfigError as exc:
        print(f'{PROG}: {exc}', file=sys.stderr)
        return 2
    if args.out is None:
        stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%SZ')
        args.out = cli.ROOT / 'bags' / f'{stamp}_trial_{vessel.name}'
    stepped = args.plant == 'sim' or (args.plant_clock == 'sim' and not args.realtime)
    mode = 'lockstep' if stepped else 'wall'
    node = (f'{{python}} -m ship_trials.trial_node --ros-args -r __ns:={{namespace}} '
            f'-p trial_set:={trial_file} -p mode:={mode}')
    names = ', '.join(m.name for m in trials.manoeuvres)
    if args.plant == 'sim':
        where = f'the SIL with {vessel.name}'
    elif args.plant_clock == 'sim':
        where = f'a simulator of another project in {"lockstep" if stepped else "real time"}'
    else:
        where = 'a vessel on the wall clock'
    print(f'{PROG}: {len(trials.manoeuvres)} manoeuvres ({names}); at most '
          f'{scenario.duration:g} s, {GRACE:g} s after the trial ends; {where}', flush=True)
    code = cli.main(['--scenario', str(scenario_file), '--controller', node,
                     '--plant', args.plant, '--namespace', args.namespace,
                     *(['--plant-clock', 'sim'] if args.plant_clock == 'sim' else []),
                     *(['--realtime'] if args.realtime else []),
                     '--out', str(args.out), *(['--overwrite'] if args.overwrite else []),
                     '--record-topic', f'{TOPIC_TRIAL_PHASE}|diagnostic_msgs/msg/DiagnosticArray',
                     '--until', f'{TOPIC_TRIAL_PHASE}:{FINAL_PHASES}',
                     '--until-grace', f'{GRACE:g}'])
    tmp.cleanup()
    if code not in (0, 3) or not (args.out / 'metadata.yaml').exists():
        return code
    try:
        tb = read_trial_bag(args.out, max_gap=float('inf'))
    except (BagError, ConfigError) as exc:
        print(f'{PROG}: {exc}', file=sys.stderr)
        return 1
    for p in tb.phases:
        if p.manoeuvre >= 0:
            print(f'  t = {p.t:8.2f} s  {p.name}: {p.phase} (tau_u {p.tau_u:g} N, tau_r '
                  f'{p.tau_r:g} N m)')
    end = tb.end
    if end is None:
        print(f'{PROG}: the run ended before the trial did (no done or aborted phase); bag: '
              f'{args.out}', file=sys.stderr)
        return code or 1
    if end.phase != 'done':
        print(f'{PROG}: the trial was aborted at t = {end.t:.2f} s: {end.reason} (zero thrust '
              f'from then on); bag: {args.out}', file=sys.stderr)
        return code or 4
    print(f'{PROG}: the trial ran to its end at t = {end.t:.2f} s; bag: {args.out}')
    return code


if __name__ == '__main__':
    _env.ensure()
    sys.exit(main(sys.argv[1:]))
