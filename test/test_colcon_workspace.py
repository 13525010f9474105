"""The packages are real ament packages, proved from the install space alone.

colcon builds every package; ``--packages-up-to`` the three boat-side packages builds them
without the simulator and the SIL tooling; every console script loads with only the install
space on the path (cwd outside the repository, no source folder); the deployable nodes,
started by hand from the install space with their ``config/`` parameters files, drive the
vessel emulator; and the scripts use a sourced workspace as it is.
"""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import textwrap

import _env
from conftest import ROOT
import pytest

pytestmark = pytest.mark.ros

PYVER = f'python{sys.version_info[0]}.{sys.version_info[1]}'
ALL = ('ship_interfaces', 'ship_core', 'ship_ros_common', 'ship_plant', 'ship_planner',
       'ship_controller', 'ship_vessel_driver', 'ship_allocator', 'ship_trials', 'ship_sil')
BOAT = ('ship_controller', 'ship_planner', 'ship_vessel_driver', 'ship_allocator',
        'ship_trials')
BOAT_CLOSURE = ('ship_interfaces', 'ship_core', 'ship_ros_common', *BOAT)
#: Every console script of every package: (package, executable).
SCRIPTS = (('ship_plant', 'plant_node'), ('ship_planner', 'planner_node'),
           ('ship_controller', 'controller_node'), ('ship_vessel_driver', 'nmea_driver'),
           ('ship_allocator', 'allocator_node'), ('ship_trials', 'trial_node'),
           ('ship_sil', 'recorder'), ('ship_sil', 'vessel_emulator'), ('ship_sil', 'pingpong'),
           ('ship_sil', 'smoke_talker'), ('ship_sil', 'smoke_listener'))


def build(base: Path, *extra) -> Path:
    proc = subprocess.run([sys.executable, 'scripts/colcon_build.py', '--base', str(base),
                           *extra], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return base / 'install'


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    return build(tmp_path_factory.mktemp('ws'))


@pytest.fixture(scope='module')
def boat_workspace(tmp_path_factory):
    return build(tmp_path_factory.mktemp('boat'), '--packages-up-to', *BOAT)


def site_of(install: Path) -> Path:
    return install / 'lib' / PYVER / 'site-packages'


def install_env(install: Path, base: dict = None) -> dict:
    """Return what `source install/setup.sh` gives on top of the wheels, and nothing else.

    No source folder of the repository and no overlay of .venv is on the path.
    """
    env = {k: v for k, v in (base or os.environ).items()
           if k not in (_env.ENV_FLAG, '_ROS_WHEELS_BOOTSTRAP_COMPLETE', 'PYTHONPATH')}
    env['AMENT_PREFIX_PATH'] = f'{install}{os.pathsep}{_env.VENV}'
    env['PYTHONPATH'] = str(site_of(install))
    env['LD_LIBRARY_PATH'] = str(install / 'lib')
    env['PYTHONUNBUFFERED'] = '1'
    return env


def installed_packages(install: Path) -> set:
    index = install / 'share' / 'ament_index' / 'resource_index' / 'packages'
    return {p.name for p in index.iterdir()}


def test_colcon_installs_every_package(workspace):
    assert installed_packages(workspace) >= set(ALL)
    for pkg in ALL:
        assert (workspace / 'share' / pkg / 'package.xml').exists(), pkg
    for pkg, exe in SCRIPTS:
        assert (workspace / 'lib' / pkg / exe).exists(), (pkg, exe)
    assert (site_of(workspace) / 'ship_interfaces' / 'msg' / '_reference_state.py').exists()
    assert (site_of(workspace) / 'ship_sil' / 'run' / 'fastdds_profile.xml').exists()
    for pkg, node in (('ship_plant', 'plant'), ('ship_planner', 'planner'),
                      ('ship_controller', 'controller'), ('ship_vessel_driver', 'nmea_driver'),
                      ('ship_sil', 'recorder')):
        assert (workspace / 'share' / pkg / 'config' / f'{node}.yaml').exists(), pkg


def test_the_boat_side_builds_without_the_simulator(boat_workspace):
    assert installed_packages(boat_workspace) == set(BOAT_CLOSURE)
    site = site_of(boat_workspace)
    assert not (site / 'ship_plant').exists() and not (site / 'ship_sil').exists()
    assert {p.name for p in (boat_workspace / 'lib').iterdir() if p.name.startswith('ship_')} \
        == set(BOAT)


LOAD_ENTRY_POINTS = textwrap.dedent('''
    import importlib.metadata as md, json, sys
    out = {}
    for d in md.distributions():
        if not (d.metadata['Name'] or '').replace('-', '_').startswith('ship_'):
            continue
        for ep in d.entry_points:
            if ep.group == 'console_scripts':
                fn = ep.load()
                out[ep.name] = sys.modules[fn.__module__].__file__
    print(json.dumps(out))
''')


@pytest.mark.parametrize('which', ('workspace', 'boat_workspace'))
def test_every_console_script_loads_from_the_install_space_alone(which, request, tmp_path):
    install = request.getfixturevalue(which)
    proc = subprocess.run([str(_env.VENV / 'bin' / 'python'), '-c', LOAD_ENTRY_POINTS],
                          cwd=tmp_path, env=install_env(install), capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    loaded = json.loads(proc.stdout)
    scripts = {exe for pkg, exe in SCRIPTS
               if which == 'workspace' or pkg in BOAT}
    assert set(loaded) == scripts, loaded
    for exe, path in loaded.items():  # from the install space, not from the sources
        assert Path(path).resolve().is_relative_to(install.resolve()), (exe, path)


LISTENER = textwrap.dedent('''
    """Count the controller's commands by status until the planner has ended and then some."""
    import json, math, sys, time
    import rclpy
    from rclpy.qos import QoSProfile, HistoryPolicy, ReliabilityPolicy
    from ship_interfaces.msg import ControllerDiagnostics
    rclpy.init()
    node = rclpy.create_node('listener', namespace='/ship')
    seen = {'ok': 0, 'stale_reference': 0, 'stale_odometry': 0, 'error': {}}
    first = []
    def on_diag(m):
        if m.status == ControllerDiagnostics.STATUS_OK:
            seen['ok'] += 1
            t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
            first.append(t) if not first else None
            e = math.hypot(m.x_e, m.y_e)
            second = str(int(t - first[0]))  # the largest error in each second of the run
            seen['error'][second] = max(seen['error'].get(second, 0.0), e)
        elif m.status == ControllerDiagnostics.STATUS_STALE_REFERENCE:
            seen['stale_reference'] += 1
        else:
            seen['stale_odometry'] += 1
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(ControllerDiagnostics, 'controller/diagnostics', on_diag, qos)
    print(json.dumps({'listening': True}), flush=True)
    deadline = time.monotonic() + float(sys.argv[1])
    while time.monotonic() < deadline and seen['stale_reference'] < 25:
        rclpy.spin_once(node, timeout_sec=0.1)
    print(json.dumps(seen), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
''')


def test_deployable_nodes_started_by_hand_drive_the_vessel_emulator(boat_workspace, tmp_path):
    """The driver, planner and controller from the install space, as a user starts them."""
    from ship_sil.run.isolation import claim_domain, release_domain
    from test_vessel import free_udp_ports
    domain = claim_domain()
    env = install_env(boat_workspace, dict(os.environ, ROS_DOMAIN_ID=str(domain),
                                           ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST'))
    nmea, cmd = free_udp_ports(2)
    share, lib = boat_workspace / 'share', boat_workspace / 'lib'
    duration = 20.0  # of the reference; the offline loop is within 0.1 m from 11.06 s
    procs = {}

    def start(name, argv, environment=env, cwd=tmp_path):
        procs[name] = subprocess.Popen(argv, cwd=cwd, env=environment, text=True,
                                       stdout=open(tmp_path / f'{name}.log', 'w'),
                                       stderr=subprocess.STDOUT)

    def node(pkg, exe, params, *overrides):
        return [str(lib / pkg / exe), '--ros-args', '-r', '__ns:=/ship', '--params-file',
                str(share / pkg / 'config' / params), *sum((['-p', o] for o in overrides), [])]

    try:
        # The emulator is the simulation side: it runs from the sources, the nodes do not.
        start('emulator', [sys.executable, 'scripts/vessel_emulator.py', '--nmea-to',
                           f'127.0.0.1:{nmea}', '--commands-on', f'127.0.0.1:{cmd}'],
              environment=dict(os.environ, ROS_DOMAIN_ID=str(domain)), cwd=ROOT)
        listener = subprocess.Popen([str(_env.VENV / 'bin' / 'python'), '-c', LISTENER,
                                     str(duration + 60)], cwd=tmp_path, env=env, text=True,
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        procs['listener'] = listener
        assert json.loads(listener.stdout.readline()) == {'listening': True}
        start('nmea_driver', node('ship_vessel_driver', 'nmea_driver', 'nmea_driver.yaml',
                                  f'nmea_port:={nmea}', f'vessel_port:={cmd}'))
        start('controller', node('ship_controller', 'controller_node', 'controller.yaml'))
        start('planner', node('ship_planner', 'planner_node', 'planner.yaml',
                              f'duration:={duration}'))
        out, _ = listener.communicate(timeout=duration + 90)
        seen = json.loads(out.strip().splitlines()[-1])
        assert procs['planner'].wait(30) == 0, (tmp_path / 'planner.log').read_text()
    finally:
        for name in ('planner', 'controller', 'nmea_driver', 'emulator', 'listener'):
            p = procs.get(name)
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
        codes = {name: p.wait(30) for name, p in procs.items()}
        release_domain(domain)
    logs = {n: (tmp_path / f'{n}.log').read_text() for n in procs if n != 'listener'}
    for name, text in logs.items():
        assert 'Traceback' not in text, (name, text[-3000:])
    assert codes['controller'] in (0, 130) and codes['nmea_driver'] in (0, 130), codes
    # The law commanded the vessel at the driver's odometry rate (50 Hz) along the reference.
    assert seen['ok'] > 0.8 * duration * 50, seen
    assert seen['stale_odometry'] == 0, seen
    # ... and the vessel followed: the largest error as the controller saw it, second by
    # second. The vessel starts at rest 0.5 m beside the path (scenario paper_short); the
    # offline loop is within 0.1 m from 11.06 s. (In the last second the reference has ended
    # and the newest one ages up to stale_timeout, so that second is left out.)
    err = {int(k): v for k, v in seen['error'].items()}
    assert 0.45 < err[0] < 0.55, err
    assert max(err[k] for k in range(13, int(duration))) < 0.1, err
    # When the reference ended, the controller commanded zero thrust and said why.
    assert seen['stale_reference'] >= 25, seen
    report = json.loads([ln for ln in logs['emulator'].splitlines() if ln.startswith('{')][-1])
    assert report['emulator']['commands'] > 0.8 * duration * 50, report
    assert report['last_command'] == [0.0, 0.0], report


def test_scripts_use_a_sourced_workspace(workspace):
    env = install_env(workspace, {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'})
    proc = subprocess.run([str(_env.VENV / 'bin' / 'python'), 'scripts/run_sil.py', '--smoke'],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'environment: workspace' in proc.stdout
    assert f'ship_interfaces from {site_of(workspace)}' in proc.stdout
