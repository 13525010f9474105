"""Command line of scripts/run_sil.py: run a scenario through the SIL and record it.

A run ends at the end of its duration, or with --until when a recorded status message says
so (ship_sil.run.end_condition): the nodes are then stopped (the loop's first, the recorder
last, which finalises the bag) and the run counts as one that went to its end.

Exit codes: 0 success, 1 a node failed, the run stalled, lost data or no external vessel
answered, 2 bad arguments or scenario, 3 the run is complete but the controller broke its
contract (the simulated plant rejected or ignored some of its commands:
docs/controller_interface.md), 4 a lockstep plant of another project broke its contract
(a stamp twice, skipped or off the grid, odometry without /clock: docs/plant_interface.md;
the run was stopped there), 130 interrupted (Ctrl-C), 143 terminated (SIGTERM).
"""

import argparse
import datetime
import math
import os
from pathlib import Path
import shutil
import signal
import sys
import tempfile
import time

from ship_core.config import ConfigError
from ship_sil import yaml_io
from ship_sil.live.server import add_arguments as add_live_arguments, AddressError
from ship_sil.live.server import check_arguments as check_live_arguments

ROOT = Path(__file__).resolve().parents[3]
LOG_LEVELS = ('debug', 'info', 'warn', 'error', 'fatal')
#: A run whose recorder has not reported for this long fails [s of wall time]; it reports
#: twice a second.
RECORDER_SILENCE = 10.0
#: A lockstep or realtime run whose sim time has not moved for this long fails [s].
STALL_WINDOW = 20.0
#: How long the nodes' start-up gates wait by default (their startup_timeout) [s].
STARTUP_TIMEOUT = 20.0
#: Before the first sample the stall window is the start-up timeout plus this [s].
STARTUP_MARGIN = 10.0
#: With a foreign controller, what is wrong is said after this long at start-up [s].
CONTROLLER_PATIENCE = 3.0
#: How long a run goes on by default after its --until message [s of sim time].
UNTIL_GRACE = 2.0
#: The DiagnosticArray topics the run records of itself (relative), which --until may name.
STATUS_TOPICS = ('plant/status', 'planner/status', 'nmea/status')


class UsageError(Exception):
    """Bad command-line input; the message names it and the fix."""


def parse_args(argv):
    """Parse run_sil.py's arguments."""
    from ship_sil.run.commands import placeholder_help
    from ship_sil.scenario import BUILTIN
    p = argparse.ArgumentParser(
        prog='run_sil.py',
        description='Run the underactuated-ship SIL (plant, planner, controller nodes over '
                    'ROS 2) for a scenario and record every topic to an MCAP bag.')
    p.add_argument('--scenario', default='paper', metavar='NAME|FILE',
                   help=f'built-in scenario ({", ".join(BUILTIN)}) or a YAML file (default: '
                        'paper)')
    p.add_argument('--duration', type=float, metavar='SECONDS',
                   help='simulated duration, overriding the scenario')
    p.add_argument('--out', type=Path, metavar='DIR',
                   help='bag directory to create (default: bags/<UTC time>_<scenario>/)')
    p.add_argument('--overwrite', action='store_true', help='replace an existing --out')
    p.add_argument('--realtime', action='store_true',
                   help='pace sim time to the wall clock (no lockstep)')
    p.add_argument('--plant', default='sim', metavar='sim|external|CMD',
                   help='sim: the simulated plant (default). external: no plant; run on the wall '
                        'clock against a vessel driver already publishing odometry in this ROS '
                        'domain. CMD: start this driver command line as the plant (wall clock); '
                        'it may use the placeholders listed under --controller. See '
                        'docs/vessel_interface.md')
    p.add_argument('--plant-clock', default='wall', choices=('wall', 'sim'),
                   help='with --plant CMD: wall (default): the command is a vessel driver on '
                        'the wall clock (docs/vessel_interface.md); sim: it is a simulator of '
                        'another project that owns /clock and steps in lockstep with the '
                        'commands (paced by itself with --realtime): docs/plant_interface.md')
    p.add_argument('--controller', default='paper', metavar='paper|CMD',
                   help="paper: the project's controller node, with the scenario's law "
                        '(default). CMD: start this command line as the controller, a node of '
                        'another project that keeps the contract of '
                        'docs/controller_interface.md; it may use the placeholders: '
                        + placeholder_help().replace('%', '%%'))
    p.add_argument('--controller-timeout', type=float, default=STARTUP_TIMEOUT, metavar='S',
                   help='how long the nodes wait at start-up for the controller to match '
                        'them (default %(default)g s; longer for a controller that loads a '
                        'model first); with --controller CMD, run_sil says meanwhile what it '
                        'waits for')
    p.add_argument('--vessel-timeout', type=float, default=30.0, metavar='S',
                   help='external vessel: how long to wait for its odometry (default 30 s)')
    p.add_argument('--in-process', action='store_true',
                   help='lockstep only: run every node in one process and one executor '
                        '(faster; same bag payloads; see docs/benchmarks.md)')
    p.add_argument('--no-record', action='store_true', help='do not record a bag')
    p.add_argument('--record-topic', action='append', default=[], metavar='NAME|TYPE',
                   help='record this topic too, e.g. trial/phase|diagnostic_msgs/msg/'
                        'DiagnosticArray (a topic of the controller: sample 0 waits until '
                        'the recorder has matched its publisher); may be repeated')
    p.add_argument('--until', metavar='TOPIC:KEY=VALUE[,VALUE...]',
                   help='end the run early, --until-grace after the first message on TOPIC '
                        '(a recorded diagnostic_msgs/msg/DiagnosticArray topic) with a status '
                        'whose KEY is one of the VALUEs, e.g. trial/phase:phase=done,aborted; '
                        'the duration stays the longest the run can take')
    p.add_argument('--until-grace', type=float, default=UNTIL_GRACE, metavar='S',
                   help='with --until: how long the run goes on after that message (sim time; '
                        'wall time against a vessel), so that what follows it is recorded '
                        '(default %(default)g s)')
    add_live_arguments(p, 'the run')
    p.add_argument('--no-visuals', action='store_true',
                   help='do not make, publish and record travelled_path and markers (the '
                        'recorder makes them from the odometry; docs/live_view.md)')
    p.add_argument('--namespace', default='/ship', help='ROS namespace of the run (/ship)')
    p.add_argument('--log-level', default='info', choices=LOG_LEVELS,
                   help='ROS log level of the nodes')
    p.add_argument('--log-dir', type=Path, metavar='DIR',
                   help='directory of the node logs (default: log/runs/<bag name>/)')
    p.add_argument('--executor', choices=('events', 'single'), default='events',
                   help='rclpy executor of the nodes: events (EventsExecutor, fastest) or '
                        'single (SingleThreadedExecutor)')
    p.add_argument('--report-timing', action='store_true',
                   help='measure odometry-to-command latency and (realtime) period jitter')
    p.add_argument('--profile', type=Path, metavar='DIR',
                   help='write a cProfile of the spin loop of each node to DIR/<node>.prof')
    p.add_argument('--start-order', default='recorder,planner,controller,plant',
                   metavar='N1,N2,...', help='order in which the nodes are started (testing '
                   'aid: start-up must not depend on it)')
    p.add_argument('--start-delay', type=float, default=0.0, metavar='S',
                   help='wait S seconds between node starts (testing aid)')
    p.add_argument('--smoke', action='store_true',
                   help='only check that two processes talk over DDS, then exit')
    return p.parse_args(argv)


def resolve(args):
    """Return (scenario, bag directory or None) for the arguments, or raise UsageError."""
    from ship_sil.bags.mcap_io import check_bag_path
    from ship_sil.scenario import load_scenario
    scenario = load_scenario(args.scenario)
    if args.duration is not None:
        if not (math.isfinite(args.duration) and args.duration > 0):
            raise UsageError(f'--duration: must be a positive number of seconds, '
                             f'got {args.duration:g}')
        scenario = scenario.with_(duration=args.duration)
    if not args.namespace.startswith('/') or ' ' in args.namespace:
        raise UsageError(f'--namespace: must be an absolute ROS namespace like /ship, '
                         f'got {args.namespace!r}')
    if args.plant_clock == 'sim' and args.plant in ('sim', 'external'):
        raise UsageError(f'--plant-clock sim: names how a --plant CMD keeps time, and --plant '
                         f"is {args.plant}; give the simulator's command line as --plant CMD, "
                         f'or drop --plant-clock')
    if mode_of(args) == 'external' and args.realtime:
        raise UsageError('--realtime: an external vessel always runs on the wall clock; drop '
                         '--realtime, use --plant sim, or --plant-clock sim for a simulator '
                         'of another project')
    if args.in_process and (args.realtime or args.plant != 'sim' or args.controller != 'paper'):
        raise UsageError("--in-process: runs the project's nodes in lockstep only; drop "
                         '--realtime, --plant and --controller, or drop --in-process')
    if not (math.isfinite(args.controller_timeout) and args.controller_timeout > 0):
        raise UsageError(f'--controller-timeout: must be a positive number of seconds, got '
                         f'{args.controller_timeout:g}')
    if not (math.isfinite(args.vessel_timeout) and args.vessel_timeout > 0):
        raise UsageError(f'--vessel-timeout: must be a positive number of seconds, got '
                         f'{args.vessel_timeout:g}')
    for entry in args.record_topic:
        name, _, type_name = entry.partition('|')
        if not name.strip() or type_name.count('/') != 2 or '|' in type_name or \
                any(c.isspace() for c in entry):
            raise UsageError(f'--record-topic: expected NAME|package/msg/Type, e.g. '
                             f'trial/phase|diagnostic_msgs/msg/DiagnosticArray, got {entry!r}')
    if args.until is not None:
        check_until(args)
    if args.record_topic and args.no_record:
        raise UsageError('--record-topic: adds a topic to the bag; drop --no-record')
    if args.foxglove is not None and args.no_record:
        raise UsageError('--foxglove: streams what the recorder records; drop --no-record')
    try:
        check_live_arguments(args)
    except AddressError as exc:
        raise UsageError(str(exc)) from None
    if args.no_record:
        return scenario, None
    if args.out is None:
        stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%SZ')
        bag = ROOT / 'bags' / f'{stamp}_{scenario.name}'
    else:
        if any(ord(c) < 32 for c in str(args.out)):
            raise UsageError(f'--out: {str(args.out)!r} holds a control character (a newline?); '
                             f'name the bag directory in plain characters')
        if not str(args.out).strip() or args.out == Path('.'):
            raise UsageError(f'--out: {str(args.out)!r} is not a bag directory; name a new '
                             f'directory, e.g. --out bags/trial1')
        bag = args.out.resolve()
    problem = check_bag_path(bag)
    if problem:
        raise UsageError(f'--out: {problem}')
    try:
        exists = bag.exists() or bag.is_symlink()
    except OSError as exc:
        raise UsageError(f'--out: cannot use {bag}: {exc.strerror}') from None
    if exists:
        if not args.overwrite:
            raise UsageError(f'--out: {bag} exists; choose another directory or add '
                             f'--overwrite')
        why = not_a_bag(bag)
        if why:
            raise UsageError(f'--out: {bag} {why}; --overwrite replaces only a bag of '
                             f'run_sil.py or an empty directory: choose another directory')
    return scenario, bag


def check_until(args) -> None:
    """Raise UsageError for an --until that cannot end the run (a bad one, not recorded)."""
    from ship_sil.run.end_condition import EXAMPLE, parse_until
    try:
        until = parse_until(args.until)
    except ValueError as exc:
        raise UsageError(f'--until: {exc}') from None
    if not (math.isfinite(args.until_grace) and args.until_grace >= 0):
        raise UsageError(f'--until-grace: must be a number of seconds >= 0, got '
                         f'{args.until_grace:g}')
    if args.no_record:
        raise UsageError('--until: is judged on what the recorder records; drop --no-record')
    if args.in_process:
        raise UsageError('--until: ends a run of one process per node; drop --in-process')
    ns = args.namespace.rstrip('/')

    def absolute(name):
        return name if name.startswith('/') else f'{ns}/{name}'

    diagnostic = [e.split('|')[0] for e in args.record_topic
                  if e.split('|')[1] == 'diagnostic_msgs/msg/DiagnosticArray']
    if absolute(until.topic) not in {absolute(t) for t in (*diagnostic, *STATUS_TOPICS)}:
        raise UsageError(f'--until: {until.topic} is not a recorded diagnostic_msgs/msg/'
                         f'DiagnosticArray topic; name one of {", ".join(STATUS_TOPICS)} or '
                         f'add it with --record-topic (e.g. --record-topic trial/phase|'
                         f'diagnostic_msgs/msg/DiagnosticArray --until {EXAMPLE})')


#: What a bag directory of run_sil.py may hold besides its .mcap files.
BAG_ENTRIES = ('metadata.yaml', 'analysis', 'recovery.json')


def not_a_bag(path: Path) -> str:
    """Return why path may not be replaced by --overwrite ('' when it may).

    Only an empty directory, or a bag of this project (its .mcap files, metadata.yaml and
    what the analysis and recovery add), is replaced; anything else is somebody's data.
    """
    if path.is_symlink() or not path.is_dir():
        return 'is not a directory'
    if path == ROOT or path in ROOT.parents or Path.cwd() == path or path in Path.cwd().parents:
        return 'holds the project or the current directory'
    entries = list(path.iterdir())
    others = [e.name for e in entries if e.name not in BAG_ENTRIES and e.suffix != '.mcap']
    if others:
        return f'is not a bag (it holds {", ".join(sorted(others)[:3])}' + \
            (' ...)' if len(others) > 3 else ')')
    if entries and not any(e.suffix == '.mcap' for e in entries):
        return 'is not a bag (no .mcap file)'
    for e in entries:
        if e.suffix == '.mcap' and not _is_mcap(e):
            return f'is not a bag ({e.name} is not an MCAP file)'
    return ''


def _is_mcap(path: Path) -> bool:
    """Tell whether path is an MCAP file (its magic bytes), or empty (a recorder's start)."""
    try:
        with open(path, 'rb') as f:
            head = f.read(8)
    except OSError:
        return False
    return path.is_file() and head in (b'', b'\x89MCAP0\r\n')


def mode_of(args) -> str:
    """Return the run's time base: lockstep, realtime or external (see ship_sil.run.launch)."""
    if args.plant != 'sim' and getattr(args, 'plant_clock', 'wall') != 'sim':
        return 'external'
    return 'realtime' if args.realtime else 'lockstep'


def foreign_plant(args) -> bool:
    """Tell whether the plant is a simulator of another project (--plant CMD --plant-clock sim)."""
    return args.plant not in ('sim', 'external') and args.plant_clock == 'sim'


def commands(args, scenario, scenario_file: Path, mode: str) -> dict:
    """Return {'plant' and/or 'controller': argv} of --plant CMD and --controller CMD."""
    from ship_sil.run.commands import CommandError, fill, placeholder_values
    from ship_sil.run.launch import plant_readers
    readers = plant_readers(not args.no_record, mode, args.controller != 'paper')
    values = placeholder_values(args.namespace, scenario, scenario_file, mode, readers)
    out = {}
    try:
        if args.plant not in ('sim', 'external'):
            out['plant'] = fill('--plant', args.plant, values, 'sim, external')
        if args.controller != 'paper':
            out['controller'] = fill('--controller', args.controller, values, 'paper')
    except CommandError as exc:
        raise UsageError(str(exc)) from None
    return out


def create_bag_dir(bag: Path, overwrite: bool) -> None:
    """Create the (empty) bag directory now, so that an unwritable path fails before the run."""
    try:
        if bag.exists() and overwrite:
            shutil.rmtree(bag)
        bag.mkdir(parents=True)
        probe = bag / '.write-test'
        probe.write_bytes(b'')
        probe.unlink()
    except OSError as exc:
        raise UsageError(f'--out: cannot create {bag}: {exc.strerror or exc}') from None


class Terminated(Exception):
    """SIGTERM was received."""


def _progress_line(progress: dict, duration: float, wall: float) -> str:
    t = progress.get('t', 0.0)
    frac = min(1.0, t / duration) if duration else 0.0
    bar = '#' * int(30 * frac) + '.' * (30 - int(30 * frac))
    rtf = t / wall if wall > 0 else 0.0
    err = progress.get('pos_err')
    err_s = f'  pos err {err:8.4f} m' if err is not None else ''
    return f'[{bar}] {t:7.1f}/{duration:g} s  {rtf:6.1f}x real time{err_s}'


def run(args) -> int:
    """Run one scenario; return the exit code."""
    from ship_sil.run.launch import end_order, environment, node_parameters, RunFailed, SilRun
    from ship_sil.run.launch import software_revision, STOP_TIMEOUT

    def on_term(signum, frame):
        raise Terminated

    signal.signal(signal.SIGTERM, on_term)
    # Ctrl-C must stop a run even when it was started with SIGINT ignored (a background job
    # of a script, a campaign worker); the nodes then inherit the default disposition.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    mode = mode_of(args)
    tmp = tempfile.TemporaryDirectory(prefix='ship-sil-run-')
    scenario_file = Path(tmp.name) / 'scenario.yaml'
    try:
        scenario, bag = resolve(args)
        scenario_file.write_text(yaml_io.dump(scenario.to_dict(), sort_keys=False))
        command = commands(args, scenario, scenario_file, mode)
        if mode == 'external' and 'plant' not in command:
            if not wait_for_vessel(args.namespace, args.vessel_timeout):
                return 1
        if bag is not None:
            create_bag_dir(bag, args.overwrite)
            from ship_sil.bags.mcap_io import check_free_space, expected_bag_bytes
            warning = check_free_space(bag.parent, expected_bag_bytes(scenario))
            if warning:
                print(f'run_sil: warning: {warning}', file=sys.stderr, flush=True)
    except (ConfigError, UsageError) as exc:
        print(f'run_sil: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    custom = {
        'scenario': scenario_file.read_text(),
        'revision': software_revision(ROOT),
        'command_line': ' '.join(['scripts/run_sil.py', *getattr(args, 'argv', sys.argv[1:])]),
        'mode': mode,
        'plant': args.plant,
        'plant_clock': args.plant_clock,
        'controller': args.controller,
    }
    live = None
    if args.foxglove is not None:
        from ship_sil.live.server import format_address, parse_address
        live = {'live_address': format_address(*parse_address(args.foxglove)),
                'live_rate': args.foxglove_rate}
    params = node_parameters(scenario, bag is not None, mode, bag, custom,
                             args.report_timing, foreign_controller='controller' in command,
                             live=live, visuals=not args.no_visuals,
                             extra_topics=[tuple(e.split('|')) for e in args.record_topic],
                             foreign_plant=foreign_plant(args),
                             until=None if args.until is None else (args.until,
                                                                    args.until_grace))
    # A simulated run gets a ROS domain of its own; an external vessel is found in the
    # caller's domain, and a driver started as the plant in the run's own.
    env = environment(isolate=args.plant != 'external')
    profile_dir = ''
    if args.profile:
        args.profile.mkdir(parents=True, exist_ok=True)
        profile_dir = str(args.profile.resolve())
    for node_params in params.values():  # how each node is spun (ship_ros_common.runner)
        node_params.update(executor=args.executor, profile_dir=profile_dir,
                           startup_timeout=args.controller_timeout)
    run_name = bag.name if bag else f'norecord_{os.getpid()}'
    log_dir = args.log_dir.resolve() if args.log_dir else claim_log_dir(run_name)
    if not args.log_dir and log_dir.name != run_name:
        print(f'run_sil: log/runs/{run_name}/ is in use by another run; the node logs of this '
              f'one are in {log_dir}', flush=True)
    sil = SilRun(params, env, args.namespace, log_dir, args.log_level,
                 start_order=args.start_order, start_delay=args.start_delay,
                 commands=command, in_process=args.in_process,
                 foreign_plant=foreign_plant(args))
    tty = sys.stdout.isatty()
    plant = {'sim': 'simulated plant', 'external': 'external vessel'}.get(
        args.plant, f'{"simulator" if foreign_plant(args) else "plant"} command '
                    f'{" ".join(command.get("plant", []))}')
    if 'controller' in command:
        plant += f', controller command {" ".join(command["controller"])}'
    print(f'run_sil: scenario {scenario.name}, {scenario.duration:g} s at '
          f'{scenario.control_rate:g} Hz, {mode}{", in one process" * args.in_process}, '
          f'{plant}, {args.executor} executor, ROS domain '
          f'{env.get("ROS_DOMAIN_ID") or "0 (default)"}'
          f', namespace {args.namespace}; bag: {bag or "none (--no-record)"}', flush=True)
    if live:
        print(f'run_sil: Foxglove live view on ws://{live["live_address"]} '
              f'({args.foxglove_rate:g} messages/s per topic; docs/live_view.md)', flush=True)
    t0 = time.monotonic()
    code, wall = 0, 0.0
    watch, said = None, None
    ended = None  # what the end condition said, when it ended the run (--until)
    try:
        if 'controller' in command or foreign_plant(args):  # say what is wrong with them
            from ship_sil.run.graph_watch import GraphWatch
            watch = GraphWatch(env, args.namespace)
        sil.start()
        t_start = time.monotonic()
        last_print, last_t, last_change = 0.0, -1.0, time.monotonic()
        while sil.poll() is None:
            if sil.end_due.wait(0.05):  # --until: the recorder says the run ends now
                ended = sil.progress['end']
                break
            now = time.monotonic()
            t = sil.progress.get('t', 0.0)
            if t != last_t:
                last_t, last_change = t, now
            if 'controller' in command and not sil.progress.get('last') and \
                    now - t0 > CONTROLLER_PATIENCE:
                problems = watch.problems()
                if problems and problems != said:
                    said = problems
                    print(f'run_sil: waiting for the controller: {"; ".join(problems)}',
                          file=sys.stderr, flush=True)
            if sil.progress.get('plant_fault'):
                raise PlantBroke(sil.progress['plant_fault'])
            if bag is not None:
                check_liveness(sil, mode, t, now - last_change, now,
                               args.controller_timeout + STARTUP_MARGIN)
            if tty:
                sys.stdout.write('\r' + _progress_line(sil.progress, scenario.duration,
                                                       now - t_start))
                sys.stdout.flush()
            elif now - last_print > 5.0:
                last_print = now
                print(_progress_line(sil.progress, scenario.duration, now - t_start), flush=True)
        wall = time.monotonic() - t_start
    except RunFailed as exc:
        started = bool(sil.progress.get('last'))
        problems = watch.failure_problems(str(exc), started) \
            if watch is not None and 'controller' in command else []
        plant = watch.plant_problems() if watch is not None and foreign_plant(args) else []
        if plant:
            why = f'the {sil.label("plant")}: {"; ".join(plant)} ({exc})'
        elif problems:
            why = f'the controller: {"; ".join(problems)} ({exc})'
        else:
            why = f'{exc}'
        print(f'\nrun_sil: {why}; stopping the other nodes', file=sys.stderr, flush=True)
        code = 1
    except PlantBroke as exc:
        print(f'\nrun_sil: {plant_broke_line(sil, str(exc))}; stopping the other nodes',
              file=sys.stderr, flush=True)
        code = 4
    except KeyboardInterrupt:
        code = 130
    except Terminated:
        code = 143
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # let the shut-down finish
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if watch is not None:  # the graph as the run had it: not its nodes stopping
            watch.freeze()
        killed = sil.stop(order=end_order(mode) if ended is not None else ())
        if watch is not None:
            watch.stop()
        tmp.cleanup()
    if killed:
        print(f'run_sil: {", ".join(killed)} did not stop within {STOP_TIMEOUT:g} s of SIGINT; '
              f'killed', file=sys.stderr)
    if tty:
        sys.stdout.write('\n')
    if ended is not None:
        print(f'run_sil: ended by --until: {ended["said"]} at t = {ended["t"]:.2f} s, the run '
              f'stopped {args.until_grace:g} s later', flush=True)
    if bag is not None:
        finish_bag(bag, sil, code)
    if not code and (sil.final or {}).get('plant_fault'):  # found in the recorder's last lines
        print(f'run_sil: {plant_broke_line(sil, sil.final["plant_fault"])}', file=sys.stderr)
        code = 4
    if code:
        if code in (130, 143):
            print(f'run_sil: {"interrupted" if code == 130 else "terminated"}; every node '
                  f'stopped{"; bag: " + str(bag) if bag else ""}', file=sys.stderr)
        return code
    t_end = time.monotonic()
    final = sil.final or {}
    phases = {'total': t_end - t0, 'stepping': wall}
    if final.get('first_step') is not None:
        phases = {'bring_up': final['first_step'] - t0,
                  'stepping': final['last_message'] - final['first_step'],
                  'shut_down': t_end - final['last_message'], 'total': t_end - t0}
    reports = sil.reports()
    if ended is not None:  # what the run simulated, and the samples the plant published
        reached = sil.progress.get('t', 0.0) + scenario.period if mode != 'external' else \
            wall
        steps = min(scenario.steps, max(1, round(reached * scenario.control_rate)))
        scenario = scenario.with_(duration=steps / scenario.control_rate)
    summary(scenario, bag, final.get('final'), phases, reports, mode, foreign_plant(args),
            [e.split('|')[0] for e in args.record_topic], ended=ended is not None)
    missing = incomplete(scenario, final.get('final'), reports, mode, bag is not None,
                         foreign_plant(args), ended=ended is not None)
    if missing:
        print(f'run_sil: the run lost data: {missing}', file=sys.stderr)
        return 1
    broken = contract_faults(reports, extra_commands(final.get('final'), reports, mode),
                             watch.contract_problems()
                             if watch is not None and 'controller' in command else [])
    if broken:
        print(f'run_sil: the controller broke the contract (docs/controller_interface.md): '
              f'{broken}', file=sys.stderr)
        return 3
    return 0


class PlantBroke(Exception):
    """A lockstep plant of another project broke its contract (the recorder's judge said)."""


def plant_broke_line(sil, fault: str) -> str:
    """Return the one line of a plant that broke the contract: who it is, what it did."""
    return (f'the {sil.label("plant")} broke the plant contract (docs/plant_interface.md): '
            f'it {fault}')


def extra_commands(counts, reports, mode: str) -> int:
    """Return how many recorded commands the simulated plant never took (0 without a bag).

    The plant counts each command it receives from sample 0 until its last sample; what the
    recorder has beyond that was sent before sample 0 or after the last sample was answered
    (a controller that answers again, or on a timer of its own, after the end).
    """
    from ship_ros_common.topics import TOPIC_COMMAND
    if mode == 'external' or not counts:
        return 0
    topic = next((t for t in counts if t.endswith('/' + TOPIC_COMMAND)), None)
    received = reports.get('received', {}).get(topic)
    if topic is None or received is None:
        return 0
    return max(0, counts[topic] - received)


def contract_faults(reports, extra: int = 0, endpoints=()) -> str:
    """Return the commands the simulated plant rejected or ignored ('' for none): exit 3.

    A command that is not finite or beyond MAX_EFFORT (rejected: zero thrust applied) or is
    stamped for another step or sent before sample 0 (stale: ignored) breaks the controller
    contract, and so do commands recorded that the plant never took (extra:
    :func:`extra_commands`), and so does a foreign controller's endpoint that the graph showed
    wrong (endpoints: ship_sil.run.controller_check.diagnose). Late commands and timeouts of
    a realtime run are reported, not counted here: a loaded machine makes them too.
    """
    from ship_plant.plant_node import FAULT_MEANING
    faults = reports.get('faults', {})
    said = [f'{faults[k]} commands {k}: {FAULT_MEANING[k]}'
            for k in ('rejected', 'stale') if faults.get(k)]
    if extra:
        said.append(f'{extra} commands recorded that the plant never took (stale: sent before '
                    f'sample 0 or after the last sample was answered; answer each sample once)')
    return '; '.join([*said, *endpoints])


def check_liveness(sil, mode: str, t: float, unchanged: float, now: float,
                   startup_window: float = STARTUP_TIMEOUT + STARTUP_MARGIN) -> None:
    """Raise RunFailed when the recorder went silent or the run stopped moving.

    The recorder reports twice a second whatever happens, so a silence of RECORDER_SILENCE
    means the recorder itself is stuck; sim time that does not move for STALL_WINDOW (lockstep
    and realtime; an external vessel's time is the wall clock) means a node of the loop is.
    """
    from ship_sil.run.launch import IN_PROCESS, RunFailed
    if sil.last_report is not None and now - sil.last_report > RECORDER_SILENCE:
        name = IN_PROCESS if sil.in_process else 'recorder'
        raise RunFailed(f'the {name} stopped reporting{sil.process_state(name)}: nothing for '
                        f'{now - sil.last_report:.0f} s (last at t = {t:.2f} s)')
    # Before sample 0 the plant's own start-up timeout (startup_window less a margin) names
    # what it waits for.
    window = STALL_WINDOW if sil.progress.get('last') else startup_window
    if unchanged > window and mode != 'external':
        raise RunFailed(f'the run stalled at t = {t:.2f} s (no progress for {window:g} s): '
                        f'{sil.stalled_node()}')


def incomplete(scenario, recorded, reports, mode: str, record: bool,
               foreign: bool = False, ended: bool = False) -> str:
    """Return what a finished run lost ('' for nothing): its exit code depends on it.

    Every published message must be in the bag (recorded = published per topic), and a
    simulated run must have reached its end (/clock published once per step), unless its
    end condition ended it (ended: run_sil.py --until). The commands of
    a controller of another project are counted by the plant from sample 0 on: before it, a
    controller may publish while the recorder's reader has not matched its writer yet.
    """
    from ship_ros_common.topics import TOPIC_CLOCK
    published = reports['published']
    lost = []
    if foreign:  # a plant of another project: what was recorded is what it published
        clocks = (recorded or {}).get(TOPIC_CLOCK)
        if record and (clocks or 0) < scenario.steps and not ended:
            lost.append(f'the plant published {clocks or 0} of the {scenario.steps} samples '
                        f'of /clock')
        return '; '.join(lost)
    if record:
        received = reports.get('received', {})
        for topic, n in sorted((recorded or {}).items()):
            p = published.get(topic)
            if p is not None and n < p:
                lost.append(f'{topic}: {n} of {p} published messages recorded')
            elif p is None and n < received.get(topic, 0):  # a controller of another project
                lost.append(f'{topic}: {n} recorded of the {received[topic]} messages the plant '
                            f'received from sample 0 on')
    if mode != 'external':
        clocks = published.get(TOPIC_CLOCK)
        if clocks is not None and clocks < scenario.steps and not ended:
            lost.append(f'the plant stopped after {clocks} of {scenario.steps} steps')
    return '; '.join(lost)


def wait_for_vessel(namespace: str, timeout: float) -> bool:
    """--plant external: wait until a driver publishes odometry; say so in one line if none."""
    from ship_sil.run.launch import wait_for_publisher
    from ship_ros_common.topics import TOPIC_ODOM
    topic = f'{namespace.rstrip("/")}/{TOPIC_ODOM}'
    domain = os.environ.get('ROS_DOMAIN_ID') or '0 (default)'
    print(f'run_sil: waiting up to {timeout:g} s for a vessel driver publishing {topic} in ROS '
          f'domain {domain}', flush=True)
    if wait_for_publisher(topic, timeout):
        return True
    print(f'run_sil: no vessel driver: nothing published {topic} in ROS domain {domain} within '
          f'{timeout:g} s; start the driver first (docs/vessel_interface.md), or use --plant CMD '
          f'to have run_sil start it', file=sys.stderr)
    return False


def finish_bag(bag: Path, sil, code: int) -> None:
    """Leave a valid bag, or none: recover a bag whose recorder died, drop an empty one."""
    from ship_sil.bags.mcap_io import BagError, DiskFullError, seal
    if (bag / 'metadata.yaml').exists():
        if code:
            print(f'run_sil: the bag holds everything recorded until the stop: {bag}',
                  file=sys.stderr)
        return
    if not any(bag.glob('*.mcap')):
        shutil.rmtree(bag, ignore_errors=True)  # nothing was recorded: no bag at all
        return
    try:
        report = seal(bag)  # in place: no copy, so it works on a full disk too
        print(f'run_sil: the recorder died; recovered {sum(report["recovered"].values())} '
              f'messages in place into a valid bag: {bag}', file=sys.stderr)
    except DiskFullError as exc:
        print(f'run_sil: the recorder died; {exc}; the bag is left as it is: {bag}',
              file=sys.stderr)
    except BagError as exc:  # not one message could be read: there is nothing to keep
        print(f'run_sil: the recorder died and its bag could not be recovered ({exc}); '
              f'removed {bag}', file=sys.stderr)
        shutil.rmtree(bag, ignore_errors=True)


_log_lock = None  # the open lock file of this run's log directory, held while it lives


def claim_log_dir(run_name: str) -> Path:
    """Return the default log directory of a run: log/runs/<run name>/, or one of its own.

    Two runs of the same bag name (in different folders) at once would write their node
    logs into one directory and read each other's counts. A run holds an exclusive flock on
    log/runs/<run name>.lock while it lives (released by the kernel when it exits); a run
    that finds it held takes log/runs/<run name>-<pid>/ instead.
    """
    import fcntl
    global _log_lock
    runs = ROOT / 'log' / 'runs'
    runs.mkdir(parents=True, exist_ok=True)
    f = open(runs / f'{run_name}.lock', 'a')
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.close()
        return runs / f'{run_name}-{os.getpid()}'
    _log_lock = f
    return runs / run_name


def foreign_publisher(topic: str, mode: str, foreign_plant: bool = False,
                      controller_topics=()) -> str:
    """Return who, of the nodes of other projects, publishes a topic the SIL did not count.

    The controller publishes cmd_wrench, controller/* and the topics of --record-topic
    (controller_topics, relative names); against a vessel (mode external: --plant CMD or
    external) every other topic is the vessel driver's, and with a simulator of another
    project (foreign_plant) the plant's.
    """
    if controller_topic(topic, controller_topics) or (mode != 'external' and not foreign_plant):
        return 'the controller'
    return 'the plant' if foreign_plant else 'the vessel driver'


def controller_topic(topic: str, controller_topics=()) -> bool:
    """Tell whether a topic is the controller's: cmd_wrench, controller/*, --record-topic's."""
    from ship_ros_common.topics import TOPIC_COMMAND
    return topic.endswith('/' + TOPIC_COMMAND) or '/controller/' in topic or \
        any(topic.endswith('/' + t.lstrip('/')) for t in controller_topics)


def summary(scenario, bag, counts, phases, reports, mode='lockstep',
            foreign_plant: bool = False, controller_topics=(), ended: bool = False) -> None:
    """Print the run's outcome from its bag and the nodes' reports.

    controller_topics: the topics of --record-topic (the controller's). ended: the end
    condition stopped the run (--until; its nodes were stopped before they counted).
    """
    steps = scenario.steps
    stepping = phases['stepping']
    split = ''
    if 'bring_up' in phases:
        split = (f' (bring-up {phases["bring_up"]:.2f} s, shut-down and bag '
                 f'{phases["shut_down"]:.2f} s)')
    if mode == 'external':
        print(f'run_sil: done: {scenario.duration:g} s of reference tracked on the wall clock; '
              f'{phases["total"]:.2f} s in all')
    else:
        rate = (f' ({scenario.duration / stepping:.1f}x real time, '
                f'{stepping / steps * 1e3:.3f} ms per step)') if stepping > 0 else ''
        print(f'run_sil: done: {scenario.duration:g} s simulated; stepping took {stepping:.2f} '
              f's{rate}; {phases["total"]:.2f} s in all{split}')
    for w in reports['warnings'] + reports.get('notes', []):
        print(f'  {w}')
    for what, t in reports['timing'].items():
        print(f'  timing {what}: p50 {t["p50_us"]:.0f} us, p99 {t["p99_us"]:.0f} us, '
              f'max {t["max_us"]:.0f} us over {t["n"]} samples')
    if bag is None:
        return
    from ship_sil.analysis.metrics import tracking_summary
    print(f'  bag: {bag}')
    published = reports['published']
    received = reports.get('received', {})
    from ship_ros_common.topics import (TOPIC_CLOCK, TOPIC_COMMAND, TOPIC_DIAGNOSTICS,
                                        TOPIC_ESTIMATE, TOPIC_MARKERS, TOPIC_ODOM,
                                        TOPIC_REFERENCE, TOPIC_THRUSTER_SETPOINTS,
                                        TOPIC_THRUSTER_STATES, TOPIC_TRAVELLED_PATH,
                                        TOPIC_TRUTH)
    own = tuple('/' + t for t in (TOPIC_MARKERS, TOPIC_TRAVELLED_PATH))
    per_step = tuple('/' + t for t in (TOPIC_ODOM, TOPIC_COMMAND, TOPIC_REFERENCE,
                                       TOPIC_DIAGNOSTICS, TOPIC_ESTIMATE, TOPIC_TRUTH,
                                       TOPIC_THRUSTER_SETPOINTS, TOPIC_THRUSTER_STATES))
    dropped = reports.get('dropped', 0)
    for topic, n in sorted((counts or {}).items()):
        expected = f' (of {steps} samples)' if mode != 'external' and (
            topic.endswith(per_step) or topic == TOPIC_CLOCK) else ''
        if expected and dropped and topic.endswith('/' + TOPIC_ODOM):
            expected = f' (of {steps} samples: {dropped} dropped by the odometry model)'
        if topic.endswith(own):
            said, expected = 'made by the recorder (visual topic)', ''
        elif topic in published:
            said = f'{published[topic]} published'
        elif topic in received:  # from a controller of another project
            said = f'{received[topic]} received by the plant from sample 0 on'
        elif ended and not controller_topic(topic, controller_topics):
            said, expected = 'not counted: --until stopped its node', ''
        else:  # a node of another project's topic: nobody counted what it sent
            who = foreign_publisher(topic, mode, foreign_plant, controller_topics)
            said = f'published by {who}, not counted by the SIL' if n else \
                "not published by this run's nodes"
            if who != 'the plant' or not n:
                expected = ''
        print(f'  {topic:<32} {n:7d} messages recorded, {said}{expected}')
    s = tracking_summary(bag)
    print(f'  position error < 0.1 m from t = {s["position_settling_s"]:.2f} s, heading '
          f'error < 0.05 rad from t = {s["heading_settling_s"]:.2f} s')
    print(f'  final errors: position {s["final_position_error_m"]:.3g} m, heading '
          f'{s["final_heading_error_rad"]:.3g} rad')
    if 'mission' in s:
        from ship_sil.analysis.mission import legs_line
        print(f'  {legs_line(s["mission"])}')


def main(argv) -> int:
    """Parse the arguments and run."""
    args = parse_args(argv)
    args.argv = [str(a) for a in argv]  # what the bag records as the run's command line
    if args.smoke:
        from ship_sil.tools.smoke import run_smoke
        return run_smoke()
    try:
        return run(args)
    except Terminated:  # SIGTERM before the nodes were started: nothing to stop
        print('run_sil: terminated before the run started', file=sys.stderr)
        return 143
