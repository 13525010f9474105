"""Bring up a SIL run: one process per node, as ``ros2 launch`` would, and a recorder.

:func:`node_parameters` turns a scenario into each node's ROS parameters (the only place
where scenario fields are mapped to nodes); :class:`SilRun` starts the processes in an
isolated ROS domain, follows the recorder's progress, and shuts everything down in order:
the loop's nodes finish by themselves after the last step (each waits until its last samples
are acknowledged), then the recorder is stopped and finalises the bag. With ``in_process``
the same nodes, with the same parameters, run in one process instead (ship_sil.run.inprocess).
"""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import threading
import time

from ship_ros_common.parameters import parameter_overrides
from ship_ros_common.topics import (TOPIC_CLOCK, TOPIC_COMMAND, TOPIC_CURRENT,
                                    TOPIC_DIAGNOSTICS, TOPIC_ESTIMATE, TOPIC_NMEA_STATUS,
                                    TOPIC_ODOM, TOPIC_PLANNER_STATUS, TOPIC_PLANT_STATUS,
                                    TOPIC_REFERENCE, TOPIC_REFERENCE_PATH,
                                    TOPIC_THRUSTER_SETPOINTS, TOPIC_THRUSTER_STATES,
                                    TOPIC_TRUTH, TOPIC_WIND)
from ship_sil.scenario import Scenario
import yaml

MODULES = {
    'recorder': 'ship_sil.bags.recorder',
    'planner': 'ship_planner.planner_node',
    'controller': 'ship_controller.controller_node',
    'plant': 'ship_plant.plant_node',
}
#: The one process of an in-process run (every node of MODULES in it).
IN_PROCESS = 'sil'
RECORDED = (
    (TOPIC_ODOM, 'nav_msgs/msg/Odometry'),
    (TOPIC_COMMAND, 'geometry_msgs/msg/WrenchStamped'),
    (TOPIC_REFERENCE, 'ship_interfaces/msg/ReferenceState'),
    (TOPIC_DIAGNOSTICS, 'ship_interfaces/msg/ControllerDiagnostics'),
    (TOPIC_CLOCK, 'rosgraph_msgs/msg/Clock'),
    (TOPIC_PLANT_STATUS, 'diagnostic_msgs/msg/DiagnosticArray'),
    (TOPIC_REFERENCE_PATH, 'nav_msgs/msg/Path'),
)
#: Recorded when that disturbance is on: the plant's water and air velocities.
RECORDED_ENVIRONMENT = ((TOPIC_CURRENT, 'geometry_msgs/msg/TwistStamped'),
                        (TOPIC_WIND, 'geometry_msgs/msg/TwistStamped'))
#: Recorded when the plant has thrusters: their setpoints and states, one message per step.
RECORDED_THRUSTERS = ((TOPIC_THRUSTER_SETPOINTS, 'sensor_msgs/msg/JointState'),
                      (TOPIC_THRUSTER_STATES, 'sensor_msgs/msg/JointState'))
#: Recorded, when published, from a lockstep plant of another project
#: (docs/plant_interface.md): its actuators' states.
RECORDED_FOREIGN_PLANT = ((TOPIC_THRUSTER_STATES, 'sensor_msgs/msg/JointState'),)
#: Transient-local topics (published once per run).
LATCHED = {TOPIC_REFERENCE_PATH}
#: Recorded in external mode too: the NMEA driver's counters (an empty channel with other
#: drivers).
RECORDED_EXTERNAL = ((TOPIC_NMEA_STATUS, 'diagnostic_msgs/msg/DiagnosticArray'),)
#: Recorded on a route (path kinds waypoints, survey): the planner's mission progress.
RECORDED_ROUTE = ((TOPIC_PLANNER_STATUS, 'diagnostic_msgs/msg/DiagnosticArray'),)
#: Recorded with the robust law (controller.law: robust) only: its estimator's state.
RECORDED_ROBUST = ((TOPIC_ESTIMATE, 'ship_interfaces/msg/ControllerEstimate'),)
#: Nodes whose ROS clock follows /clock (use_sim_time), per mode. Only the realtime controller
#: reads its node clock (its watchdog); the lockstep loop runs on stamps alone, and the planner
#: and the recorder read /clock through subscriptions of their own. rclpy's time source adds a
#: /clock subscription, and a Python callback per step, to every node with use_sim_time, so
#: the others do without it: /clock goes to 2 readers per step instead of 5, and the lockstep
#: controller, on the critical path, gets no /clock at all.
SIM_TIME_NODES = {'lockstep': (), 'realtime': ('controller',), 'external': ()}
#: /clock subscriptions each node makes itself (the plant's clock_subscribers gate counts them
#: together with the time sources of SIM_TIME_NODES).
CLOCK_SUBSCRIPTIONS = {'planner': 1, 'controller': 0, 'recorder': 1}
#: How long the other nodes may go on waiting after a lockstep plant of another project
#: exited with code 0 before the run fails (they finish within a second of its end) [s].
EARLY_EXIT_GRACE = 5.0
#: How long the processes of a run may take to stop after SIGINT before they are killed [s].
STOP_TIMEOUT = 15.0
#: Time bases of a run: the simulated plant in lockstep or paced to the wall clock, or an
#: external vessel (a driver publishing odometry) on the wall clock.
MODES = ('lockstep', 'realtime', 'external')


def node_parameters(s: Scenario, record: bool, mode: str = 'lockstep', bag: Path = None,
                    custom_data: dict = None, report_timing: bool = False,
                    foreign_controller: bool = False, live: dict = None,
                    visuals: bool = True, extra_topics=(),
                    foreign_plant: bool = False, until: tuple = None) -> dict:
    """Return {node: {parameter: value}} for a run of scenario s in mode (one of MODES).

    In external mode there is no simulated plant and no /clock: the other nodes run on the
    wall clock (use_sim_time false) against whatever driver publishes odometry.
    foreign_controller: the controller is a command of another project (run_sil.py
    --controller CMD): its parameters are its own; its diagnostics are recorded if it
    publishes them, and nothing waits for them. live: the recorder's Foxglove server
    ({'live_address': 'HOST:PORT', 'live_rate': Hz}), None for none. visuals: the recorder
    makes, publishes and records travelled_path and markers. extra_topics: (name, type) of
    further topics to record (run_sil.py --record-topic; the recorder waits for their
    publishers before sample 0). foreign_plant: the plant is a
    lockstep plant of another project (run_sil.py --plant CMD --plant-clock sim,
    docs/plant_interface.md): the recorder judges its stamps and records its optional
    topics; the scenario's disturbances, odometry model and thrusters are its business.
    until: (condition, grace [s]) of run_sil.py --until, judged by the recorder
    (ship_sil.run.end_condition), None for none.
    """
    if mode not in MODES:
        raise ValueError(f'mode must be one of {MODES}, got {mode!r}')
    rec = 1 if record else 0
    route = hasattr(s.path, 'route')  # the planner reports the mission's progress
    # The project's controller with the robust law publishes its estimate.
    robust = s.controller.law == 'robust' and not foreign_controller
    sim_time = mode != 'external'  # a simulated plant owns /clock
    readers = plant_readers(record, mode, foreign_controller)

    def uses_sim_time(node):
        return node in SIM_TIME_NODES[mode] and not (foreign_controller and
                                                     node == 'controller')

    common = {'control_rate': s.control_rate, 'duration': s.duration}
    params = {
        'plant': {
            **common, 'substeps': s.plant_substeps, 'mode': mode,
            'report_timing': report_timing,
            'odom_subscribers': readers['odom'], 'seed': s.seed,
            'ready_nodes': ','.join(['planner'] + ['recorder'] * rec),
            'truth_subscribers': rec if s.odometry.active else 0,
            'status_subscribers': rec,
            'environment_subscribers': rec,
            'thruster_subscribers': rec if s.thrusters.count else 0,
            'clock_subscribers': readers['clock'],
            **parameter_overrides('model.', s.plant_hull),  # the true hull (mismatch)
            **parameter_overrides('initial_state.', s.initial_state),
            **parameter_overrides('disturbance.', s.disturbance),
            **parameter_overrides('limits.', s.limits),
            **parameter_overrides('odometry.', s.odometry),
            **parameter_overrides('thrusters.', s.thrusters),
            **parameter_overrides('allocation.', s.allocation),
        },
        'planner': {
            **common, 'substeps': s.planner_substeps, 'mode': mode,
            'use_sim_time': uses_sim_time('planner'),
            'reference_subscribers': 1 + rec, 'status_subscribers': rec if route else 0,
            **({'ready_nodes': 'recorder' * rec} if sim_time else {}),
            **parameter_overrides('model.', s.model),
            'path.kind': s.path.kind, **parameter_overrides('path.', s.path),
            **parameter_overrides('reference_initial.', s.reference_initial),
        },
        'controller': {
            **common, 'mode': mode, 'use_sim_time': uses_sim_time('controller'),
            'report_timing': report_timing,
            'command_subscribers': 1 + rec, 'diagnostics_subscribers': rec,
            'estimate_subscribers': rec if robust else 0,
            **parameter_overrides('model.', s.model),
            **parameter_overrides('gains.', s.gains),
            **parameter_overrides('limits.', s.limits),
            **parameter_overrides('controller.', s.controller),
            **parameter_overrides('thrusters.', s.thrusters),
            **parameter_overrides('allocation.', s.allocation),
        },
    }
    if not sim_time:
        del params['plant']
    if record:
        topics = list(RECORDED) if sim_time else \
            [t for t in RECORDED if t[0] not in (TOPIC_CLOCK, TOPIC_PLANT_STATUS)] + \
            list(RECORDED_EXTERNAL)
        optional = {TOPIC_DIAGNOSTICS} if foreign_controller else set()
        if foreign_plant:  # its own model: what it may publish besides odom and /clock
            topics += RECORDED_FOREIGN_PLANT
            optional |= {t for t, _ in RECORDED_FOREIGN_PLANT} | {TOPIC_PLANT_STATUS}
        if sim_time and s.odometry.active and not foreign_plant:
            topics.append((TOPIC_TRUTH, 'nav_msgs/msg/Odometry'))
        if robust:
            topics += RECORDED_ROBUST
        if route:
            topics += RECORDED_ROUTE
        if sim_time and not foreign_plant:
            on = (s.disturbance.current.active, s.disturbance.wind.active)
            topics += [t for t, active in zip(RECORDED_ENVIRONMENT, on) if active]
            if s.thrusters.count:
                topics += RECORDED_THRUSTERS
        topics += [tuple(t) for t in extra_topics if tuple(t) not in topics]
        params['recorder'] = {
            'use_sim_time': uses_sim_time('recorder'),
            'topics': [f'{name}|{tp}' + '|optional' * (name in optional) +
                       '|latched' * (name in LATCHED) for name, tp in topics],
            **(live or {}), 'visuals': visuals,
            'output': str(bag), 'announce_ready': sim_time,
            'custom_data': json.dumps(custom_data or {}),
        }
        if foreign_plant:  # judge its stamps (ship_sil.run.plant_check)
            params['recorder'].update(check_plant=True, **common)
        if until is not None:  # judge the end condition (ship_sil.run.end_condition)
            params['recorder'].update(until=until[0], until_grace=float(until[1]))
    return params


def plant_readers(record: bool, mode: str, foreign_controller: bool = False) -> dict:
    """Return how many subscriptions of odom and /clock the run's nodes make.

    {'odom': n, 'clock': n}: what a plant waits for before sample 0 (the built-in plant's
    odom_subscribers and clock_subscribers; a plant of another project gets them as
    {odom_subscribers} and {clock_subscribers}). A foreign controller counts one odom
    reader; its /clock reader, if it has one, is not counted (the plant's probe covers it).
    """
    def uses_sim_time(node):
        return node in SIM_TIME_NODES[mode] and not (foreign_controller and
                                                     node == 'controller')

    clock = sum(n + uses_sim_time(node) for node, n in CLOCK_SUBSCRIPTIONS.items()
                if record or node != 'recorder')
    return {'odom': 1 + bool(record), 'clock': clock}


def _nested(flat: dict) -> dict:
    out = {}
    for key, value in flat.items():
        d = out
        *parents, leaf = key.split('.')
        for p in parents:
            d = d.setdefault(p, {})
        d[leaf] = value
    return out


def write_params_file(path: Path, flat: dict) -> None:
    """Write a ROS 2 parameters file that applies flat to any node name."""
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': _nested(flat)}},
                                   sort_keys=False))


def write_nodes_params_file(path: Path, params: dict) -> None:
    """Write one parameters file for several nodes: {node name: flat} (in-process mode)."""
    path.write_text(yaml.safe_dump({f'/**/{name}': {'ros__parameters': _nested(flat)}
                                    for name, flat in params.items()}, sort_keys=False))


class RunFailed(Exception):
    """A node failed; the message says which and how."""


class SilRun:
    """The processes of one run."""

    def __init__(self, params: dict, env: dict, namespace: str, log_dir: Path,
                 log_level: str = 'info', start_order: str = 'recorder,planner,controller,plant',
                 start_delay: float = 0.0, commands: dict = None, in_process: bool = False,
                 foreign_plant: bool = False):
        """Prepare a run; commands ({'plant' or 'controller': argv}) replace those nodes.

        A command given for the plant is a vessel driver, one for the controller a controller
        of another project (docs/controller_interface.md): each runs until it is stopped, as
        the recorder does, and exiting before fails the run. With foreign_plant the plant's
        command is a lockstep plant of another project (docs/plant_interface.md): a node of
        the loop, which finishes by itself after the last step; exiting with code 0 while the
        others still wait for it fails the run after EARLY_EXIT_GRACE seconds.
        in_process: run every node in one process (ship_sil.run.inprocess, lockstep only), which
        is then the run's one loop process, named ``sil``, and speaks the recorder's protocol.
        """
        self.params = dict(params)
        self.commands = dict(commands or {})
        self.in_process = in_process
        for name in self.commands:
            self.params[name] = {}
        #: Processes that run until they are stopped; one that exits by itself fails the run.
        self.services = set() if in_process else {'recorder'} | set(self.commands)
        self.foreign_plant = foreign_plant and 'plant' in self.commands
        if self.foreign_plant:
            self.services.discard('plant')
        self.plant_exited = None  # monotonic time a foreign plant was seen to exit with 0
        self.env = env
        self.namespace = namespace
        self.log_dir = Path(log_dir)
        self.log_level = log_level
        self.procs = {}
        self.logs = {}
        self.progress = {}
        self.last_report = None  # monotonic time of the recorder's newest line
        self.final = None
        #: Set when the recorder says the run's end condition is due (run_sil.py --until).
        self.end_due = threading.Event()
        order = [n.strip() for n in start_order.split(',') if n.strip()]
        if sorted(order) != sorted(MODULES):
            raise ValueError(f'start order must name each of {", ".join(MODULES)} once')
        self.order = [n for n in order if n in self.params]
        self.start_delay = start_delay
        self._tmp = tempfile.TemporaryDirectory(prefix='ship-sil-params-')

    def _start(self, name: str, stdout=None) -> subprocess.Popen:
        pfile = Path(self._tmp.name) / f'{name}.yaml'
        if name == IN_PROCESS:
            write_nodes_params_file(pfile, self.params)
        else:
            write_params_file(pfile, self.params[name])
        self.logs[name] = open(self.log_dir / f'{name}.log', 'w')
        module = 'ship_sil.run.inprocess' if name == IN_PROCESS else MODULES[name]
        cmd = [sys.executable, '-m', module, '--ros-args', '-r',
               f'__ns:={self.namespace}', '--params-file', str(pfile),
               '--log-level', self.log_level]
        if name in self.commands:
            cmd = self.commands[name]
        proc = subprocess.Popen(cmd, env=self.env, stdout=stdout or self.logs[name],
                                stderr=self.logs[name], text=True)
        self.procs[name] = proc
        return proc

    def _read_recorder(self, proc, name: str) -> None:
        for line in proc.stdout:
            try:
                data = json.loads(line)
            except ValueError:
                self.logs[name].write(line)
                continue
            self.last_report = time.monotonic()
            if 'final' in data:
                self.final = data
            else:
                self.progress = data
            if data.get('stop'):
                self.end_due.set()

    def start(self, timeout: float = 30.0) -> None:
        """Start the nodes in the configured order; wait for the recorder to be ready.

        The order does not matter for what is recorded: every publisher waits until it has
        matched every subscriber of the run before its first sample.
        """
        self.log_dir.mkdir(parents=True, exist_ok=True)
        order = [IN_PROCESS] if self.in_process else self.order
        for i, name in enumerate(order):
            if i and self.start_delay:
                time.sleep(self.start_delay)
            if name not in ('recorder', IN_PROCESS):
                self._start(name)
                continue
            rec = self._start(name, stdout=subprocess.PIPE)
            threading.Thread(target=self._read_recorder, args=(rec, name), daemon=True).start()
            deadline = time.monotonic() + timeout
            while 'ready' not in self.progress:
                if rec.poll() is not None:
                    raise RunFailed(f'{name} exited with code {rec.returncode} at start-up '
                                    f'({self.tail(name)})')
                if time.monotonic() > deadline:
                    raise RunFailed(f'recorder did not start within {timeout:g} s')
                time.sleep(0.01)

    def loop_nodes(self) -> list:
        """Return the names of the nodes that finish by themselves (not the services)."""
        return [n for n in self.procs if n not in self.services]

    def poll(self):
        """Return None while running, True when the loop finished, or raise RunFailed.

        A loop node that exits with an error, or a service (the recorder, a driver started as
        the plant) that exits at all before it is told to, fails the run.
        """
        done = all(self.procs[n].poll() == 0 for n in self.loop_nodes())
        if self.foreign_plant and not done and self.procs['plant'].poll() == 0:
            now = time.monotonic()
            self.plant_exited = self.plant_exited or now
            if now - self.plant_exited > EARLY_EXIT_GRACE:
                waiting = [n for n in self.loop_nodes() if self.procs[n].poll() is None]
                raise RunFailed(f'{self.label("plant")} (pid {self.procs["plant"].pid}) exited '
                                f'with code 0 before the end of the run ({", ".join(waiting)} '
                                f'still waiting for it {EARLY_EXIT_GRACE:g} s later; '
                                f'{self.tail("plant")})')
        for name, proc in self.procs.items():
            rc = proc.poll()
            if rc not in (None, 0) or (name in self.services and rc is not None and not done):
                stopped = [n for n in self.procs if n != name and self.process_state(n)]
                also = f'; {", ".join(stopped)} had been stopped (SIGSTOP)' if stopped else ''
                raise RunFailed(f'{self.label(name)} (pid {proc.pid}) exited with '
                                f'{describe_exit(rc)} '
                                f'({self.tail(name)}){also}')
        return True if done else None

    def label(self, name: str) -> str:
        """Return how lines name a node: its name, 'plant (command: ...)' for a foreign plant.

        A simulator of another project is named with its command, since its node's name is
        its own; the other nodes keep the names their lines always had.
        """
        argv = self.commands.get(name)
        if not argv or not (name == 'plant' and self.foreign_plant):
            return name
        words = [Path(argv[0]).name] + list(argv[1:])
        short = ' '.join(words[:3]) + (' ...' if len(words) > 3 else '')
        return f'{name} (command: {short})'

    def tail(self, name: str, lines: int = 3) -> str:
        """Return the last lines of a node's log, for error messages."""
        self.logs[name].flush()
        text = (self.log_dir / f'{name}.log').read_text(errors='replace').strip().splitlines()
        return ' | '.join(text[-lines:]) or 'no output'

    def reports(self) -> dict:
        """Return what the nodes reported at the end of the run, from their logs.

        {'warnings': [counter reports of late, rejected or stale data], 'published':
        {topic: count}, 'received': {topic: count} (the plant's commands), 'notes': [a vessel
        driver's counts per measurement and per source], 'dropped': odometry samples the
        plant's sensor model dropped, 'timing': {what:
        {n, p50_us, p99_us, max_us}}, 'faults': {count: n} (the plant's 'faults' line:
        ship_plant.plant_node FAULT_MEANING, what it refused of the commands)}
        """
        from ship_plant.plant_node import DROPPED_LINE
        out = {'warnings': [], 'notes': [], 'published': {}, 'received': {}, 'faults': {},
               'timing': {}, 'dropped': 0}
        for name in self.logs:
            path = self.log_dir / f'{name}.log'
            for line in path.read_text(errors='replace').splitlines():
                if name == 'plant' and self.foreign_plant:
                    continue  # another project's log: nothing in it is the SIL's count
                if 'finished with' in line:
                    text = line.split('finished with', 1)[1].strip()
                    out['warnings'].append(f'{name}: {text}')
                elif ']: per measurement: ' in line or ']: per source: ' in line:
                    # a vessel driver's counts per measurement and per source
                    what = 'per measurement' if ']: per measurement: ' in line else 'per source'
                    out['notes'].append(f'{name}: {what}: '
                                        f'{line.split(f"]: {what}: ", 1)[1].strip()}')
                elif any(f']: {w} ' in line for w in ('published', 'received', 'faults')):
                    what = next(w for w in ('published', 'received', 'faults')
                                if f']: {w} ' in line)
                    for item in line.split(f']: {what} ', 1)[1].split():
                        topic, _, n = item.partition('=')
                        if n.isdigit():  # '<what> <topic>=<count> ...' lines only
                            out[what][topic] = int(n)
                elif ']: ' + DROPPED_LINE in line:
                    n = line.split(DROPPED_LINE, 1)[1].strip()
                    out['dropped'] = int(n) if n.isdigit() else 0
                elif ']: timing ' in line:
                    what, _, data = line.split(']: timing ', 1)[1].partition(' ')
                    out['timing'][what] = json.loads(data)
        return out

    def stop(self, timeout: float = STOP_TIMEOUT, order=()) -> list:
        """Stop every process still running and finalise the bag; return the ones killed.

        Each gets SIGINT, and SIGCONT so that a stopped (SIGSTOP) process takes it too: a
        stopped recorder then still finalises its bag. What has not exited after timeout
        seconds is killed. order: waves of node names, each signalled once the one before
        has exited (the nodes it does not name go first, all at once): a run that ends
        before its duration (run_sil.py --until, :func:`end_order`) so stops its loop in
        order, and its recorder last, which then has everything the others sent.
        """
        named = [n for wave in order for n in wave]
        waves = [[n for n in self.procs if n not in named]] + \
            [[n for n in wave if n in self.procs] for wave in order]
        killed = []
        for wave in waves:
            deadline = time.monotonic() + timeout
            for name in wave:
                proc = self.procs[name]
                if proc.poll() is None:
                    proc.send_signal(signal.SIGINT)
                    proc.send_signal(signal.SIGCONT)
            for name in wave:
                proc = self.procs[name]
                try:
                    proc.wait(max(0.1, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
                    killed.append(name)
        time.sleep(0.05)  # let the reader thread take the recorder's last line
        for f in self.logs.values():
            f.close()
        self._tmp.cleanup()
        return killed

    def process_state(self, name: str) -> str:
        """Return ' (its process is stopped)' for a stopped process, else ''."""
        proc = self.procs.get(name)
        try:
            state = Path(f'/proc/{proc.pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
        except (AttributeError, OSError, IndexError):
            return ''
        return ' (its process is stopped)' if state in ('T', 't') else ''

    def stalled_node(self) -> str:
        """Name the node a stalled lockstep run waits for, from the newest stamps recorded.

        The plant waits for the command of its newest odometry, the controller for the
        reference of the same stamp: whichever output is behind names the node that stopped.
        """
        last = self.progress.get('last', {})
        ns = self.namespace.rstrip('/')
        odom, cmd, ref = (last.get(f'{ns}/{t}') for t in (TOPIC_ODOM, TOPIC_COMMAND,
                                                          TOPIC_REFERENCE))
        name = IN_PROCESS if self.in_process else None

        def at(t):
            return 'none yet' if t is None else f't = {t:.2f} s'

        if odom is None:
            stopped = [n for n in self.procs if self.process_state(n)]
            return 'the start-up did not finish (no odometry yet)' + (
                f'; {", ".join(stopped)} had been stopped (SIGSTOP)' if stopped else '')
        why = {'planner': f'no reference for the odometry of {at(odom)} (newest reference: '
                          f'{at(ref)})',
               'controller': f'no command for the odometry of {at(odom)} (newest command: '
                             f'{at(cmd)})',
               'plant': f'no odometry after the command of {at(cmd)}'}
        if ref is None or ref < odom:
            node = 'planner'
        elif cmd is None or cmd < odom:
            node = 'controller'
        else:
            node = 'plant'
        # A process stopped while it was sending (its sample reached the recorder, not its
        # reader in the loop) makes the stamps point at the next one: the stopped one is it.
        stopped = [n for n in why if name is None and n in self.procs and self.process_state(n)]
        if stopped and node not in stopped:
            node = stopped[0]
        return f'the {self.label(node)} stopped answering{self.process_state(name or node)}: ' \
            f'{why[node]}'


def end_order(mode: str) -> tuple:
    """Return the waves in which a run that its end condition ended is stopped (SilRun.stop).

    A simulated plant first, so that it steps no further, and the planner with it; then the
    controller, which has answered the plant's last sample by then. Against a vessel the
    controller first (a trial node sends zero thrust on its way out), with the planner, then
    the vessel's driver, which still forwards that zero. The recorder last, in every mode.
    """
    if mode == 'external':
        return (('controller', 'planner'), ('plant',), ('recorder',))
    return (('plant', 'planner'), ('controller',), ('recorder',))


def wait_for_publisher(topic: str, timeout: float) -> bool:
    """Return True once something publishes topic in this process's ROS domain (False: timeout).

    run_sil.py asks this before an external-vessel run, so that a missing driver is one clear
    line and no bag, not a failed run.
    """
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('run_sil_vessel_probe', context=ctx,
                             start_parameter_services=False, enable_rosout=False)
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if node.count_publishers(topic) > 0:
                return True
            time.sleep(0.05)
        return False
    finally:
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def describe_exit(rc: int) -> str:
    """Return 'code 1' or 'signal SIGKILL' for a Popen return code."""
    if rc < 0:
        try:
            return f'signal {signal.Signals(-rc).name}'
        except ValueError:
            return f'signal {-rc}'
    return f'code {rc}'


def software_revision(root: Path) -> str:
    """Return `git describe --always --dirty` of the source tree, or 'unknown'."""
    try:
        out = subprocess.run(['git', 'describe', '--always', '--dirty', '--abbrev=12'],
                             cwd=root, capture_output=True, text=True, timeout=10)
        return out.stdout.strip() or 'unknown'
    except (OSError, subprocess.SubprocessError):
        return 'unknown'


def environment(base: dict = None, isolate: bool = True) -> dict:
    """Return the environment of a run's processes (isolated domain, unbuffered output).

    isolate=False keeps the caller's ROS domain and discovery range (an external vessel); the
    project's Fast DDS profile (ship_sil.run.isolation.FASTDDS_PROFILE) applies either way, unless
    the caller has set FASTRTPS_DEFAULT_PROFILES_FILE.
    """
    from ship_sil.run.isolation import FASTDDS_PROFILE, isolated_env
    env = isolated_env(base) if isolate else dict(os.environ if base is None else base)
    env.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(FASTDDS_PROFILE))
    env['PYTHONUNBUFFERED'] = '1'
    env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    return env
