"""The plant swapped for a vessel: NMEA driver + emulated vessel over loopback UDP, wall clock.

Real processes throughout: the vessel emulator (no ROS), the NMEA driver node, and run_sil.py
with --plant external (driver started here) or --plant CMD (driver started by run_sil). Bags
are read back with the mcap reader; the emulator's true state comes from its --truth CSV.
"""

import json
import math
import re
import signal
import socket
import subprocess
import sys
import time

from conftest import ROOT
import numpy as np
import pytest
from sil_helpers import read_mcap, run_sil

pytestmark = pytest.mark.ros

STALE = 0.5  # the controller's and the driver's default stale_timeout [s]
STATUS_OK, STATUS_STALE_ODOMETRY = 0, 1


def free_udp_ports(n):
    """Return n UDP ports free on loopback now."""
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(n)]
    for s in socks:
        s.bind(('127.0.0.1', 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def start_emulator(env, ports, tmp_path, name='emulator', *extra):
    out = open(tmp_path / f'{name}.out', 'w')
    return subprocess.Popen([sys.executable, 'scripts/vessel_emulator.py', '--nmea-to',
                             f'127.0.0.1:{ports[0]}', '--commands-on', f'127.0.0.1:{ports[1]}',
                             '--truth', str(tmp_path / f'{name}_truth.csv'), *extra],
                            cwd=ROOT, env=env, stdout=out, stderr=subprocess.STDOUT, text=True)


def stop(proc, sig=signal.SIGINT):
    if proc.poll() is None:
        proc.send_signal(sig)
    return proc.wait(30)


def emulator_report(tmp_path, name='emulator'):
    for line in (tmp_path / f'{name}.out').read_text().splitlines():
        if line.startswith('{'):
            return json.loads(line)
    raise AssertionError((tmp_path / f'{name}.out').read_text())


def driver_cmd(ports, ns='/ship'):
    return [sys.executable, 'scripts/nmea_driver.py', '--ros-args', '-r', f'__ns:={ns}', '-p',
            f'nmea_port:={ports[0]}', '-p', f'vessel_port:={ports[1]}']


def driver_plant(ports, *params):
    """Return the NMEA driver's command line for run_sil.py --plant, with -p params."""
    return ' '.join(['{python}', 'scripts/nmea_driver.py', '--ros-args', '-r',
                     '__ns:={namespace}', '-p', f'nmea_port:={ports[0]}', '-p',
                     f'vessel_port:={ports[1]}'] + [f'-p {p}' for p in params])


def run_against_emulator(env, tmp_path, run_args, driver_params=(), emulator_args=()):
    """Run run_sil.py with the NMEA driver as its plant against a vessel emulator.

    The paper_short scenario for 20 s into tmp_path/bag; both must end cleanly.
    """
    ports = free_udp_ports(2)
    emu = start_emulator(env, ports, tmp_path, 'emulator', *emulator_args)
    try:
        proc = subprocess.run([sys.executable, 'scripts/run_sil.py', '--plant',
                               driver_plant(ports, *driver_params), '--scenario', 'paper_short',
                               '--duration', '20', '--out', tmp_path / 'bag', *run_args],
                              cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    finally:
        assert stop(emu) == 0


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_external_vessel_tracks_the_path_like_the_simulation(vessel_env, tmp_path):
    from ship_sil.analysis.metrics import load_run, metrics
    from ship_sil.analysis.tracking import settling_time
    from ship_sil.run.closed_loop import simulate
    from ship_sil.scenario import BUILTIN
    ports = free_udp_ports(2)
    emu = start_emulator(vessel_env, ports, tmp_path)
    drv = subprocess.Popen(driver_cmd(ports), cwd=ROOT, env=vessel_env,
                           stdout=open(tmp_path / 'driver.log', 'w'), stderr=subprocess.STDOUT)
    try:
        proc = subprocess.run([sys.executable, 'scripts/run_sil.py', '--plant', 'external',
                               '--scenario', 'paper_short', '--duration', '40', '--out',
                               tmp_path / 'bag'], cwd=ROOT, env=vessel_env,
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    finally:
        assert stop(drv) in (0, 130)
        time.sleep(0.5)  # let the driver's last zero-thrust commands land
        assert stop(emu) == 0
    assert 'external vessel' in proc.stdout
    run = load_run(tmp_path / 'bag')
    m = metrics(run)
    offline = simulate(BUILTIN['paper_short'].with_(duration=40.0))
    ts_offline = settling_time(offline.t, offline.position_error, 0.1)
    # Offline the error is < 0.1 m from 11.06 s; over UDP, NMEA at 10 Hz and the wall clock it
    # must settle about as fast and end as close.
    assert m['position_settling_s'] < ts_offline + 3.0, (m['position_settling_s'], ts_offline)
    assert m['final']['position_m'] < 0.05 and m['final']['heading_rad'] < 0.01, m['final']
    assert abs(m['final']['position_m'] - offline.position_error[-1]) < 0.03
    assert m['heading_settling_s'] < 2.0
    # Commands went out at the driver's odometry rate (50 Hz) for the whole run.
    assert 40 * 50 * 0.9 < len(run.t) <= 40 * 50 + 60, len(run.t)
    # The true vessel (not just its estimate) is on the path: truth against the reference.
    truth = np.loadtxt(tmp_path / 'emulator_truth.csv', delimiter=',', skiprows=1)
    bag = read_mcap(tmp_path / 'bag')
    refs = [(stamp_ns(m), m) for _, m, _ in bag['/ship/reference']]
    t_end, ref_end = refs[-1]
    row = truth[np.argmin(np.abs(truth[:, 0] - t_end * 1e-9))]
    assert abs(row[0] - t_end * 1e-9) < 0.05
    true_error = math.hypot(row[1] - ref_end.x, row[2] - ref_end.y)
    assert true_error < 0.06, true_error
    # The driver's odometry is the emulator's true state to within the 10 Hz sensor sampling.
    odom = [(stamp_ns(m), m) for _, m, _ in bag['/ship/odom']]
    errs = []
    for ns, o in odom[::25]:
        row = truth[np.argmin(np.abs(truth[:, 0] - ns * 1e-9))]
        errs.append(math.hypot(row[1] - o.pose.pose.position.x, row[2] - o.pose.pose.position.y))
    assert max(errs) < 0.02, max(errs)
    print(f'external: settled {m["position_settling_s"]:.2f} s (offline {ts_offline:.2f} s), '
          f'final {m["final"]["position_m"]:.4f} m (offline {offline.position_error[-1]:.4f}), '
          f'true final error {true_error:.4f} m, odometry vs truth max {max(errs):.4f} m, '
          f'{len(run.t)} commands')
    # Every command was the law's (no watchdog zero), and the vessel ended at zero thrust.
    assert {d.status for _, d, _ in bag['/ship/controller/diagnostics']} == {STATUS_OK}
    assert emulator_report(tmp_path)['last_command'] == [0.0, 0.0]
    # The driver reported its counters; nothing was refused on a clean link.
    status = bag['/ship/nmea/status'][-1][1].status[0]
    values = {kv.key: int(kv.value) for kv in status.values if kv.value.isdigit()}
    assert values['accepted'] > 1000 and values['checksum'] == values['malformed'] == 0
    # Replay works on a vessel's bag: the controller re-run on its data answers identically,
    # but where a reference reached the live controller after the odometry it belonged to
    # (a planner starved on a loaded machine): on the wall clock the controller answers at
    # once with the newest reference it holds, and the re-run, which has every reference,
    # pairs the right one (docs/replay.md). At most 2 of the ~2000 commands may so differ.
    proc = subprocess.run([sys.executable, 'scripts/resim_controller.py', tmp_path / 'bag',
                           '--fail-on-difference'], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    if proc.returncode == 0:
        assert 'identical to the recording' in proc.stdout, proc.stdout + proc.stderr
    else:
        counts = re.search(r'cmd_wrench\s+(\d+)/(\d+) identical', proc.stdout)
        same, total = (int(n) for n in counts.groups())
        assert proc.returncode == 1 and total > 1000 and same >= total - 2, \
            proc.stdout + proc.stderr


def test_watchdog_zeroes_commands_while_the_vessel_is_gone_and_recovers(vessel_env, tmp_path):
    ports = free_udp_ports(2)
    emu = start_emulator(vessel_env, ports, tmp_path, 'first')
    plant = driver_plant(ports)
    run = subprocess.Popen([sys.executable, 'scripts/run_sil.py', '--plant', plant,
                            '--scenario', 'paper_short', '--duration', '24', '--out',
                            tmp_path / 'bag', '--log-dir', tmp_path / 'logs'], cwd=ROOT,
                           env=vessel_env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    second = None
    try:
        line = run.stdout.readline()  # the first line is printed once the run starts
        assert 'plant command' in line, line
        time.sleep(8.0)
        t_kill = time.time()
        assert stop(emu, signal.SIGTERM) == 0
        time.sleep(3.0)
        t_back = time.time()
        second = start_emulator(vessel_env, ports, tmp_path, 'second')
        out, _ = run.communicate(timeout=120)
        assert run.returncode == 0, line + out
    finally:
        if run.poll() is None:
            run.kill()
        for p in (emu, second):
            if p is not None:
                stop(p)
    bag = read_mcap(tmp_path / 'bag')
    odom = sorted(stamp_ns(m) for _, m, _ in bag['/ship/odom'])
    diags = sorted((stamp_ns(d), d.status, d) for _, d, _ in bag['/ship/controller/diagnostics'])
    cmds = {stamp_ns(c): c for _, c, _ in bag['/ship/cmd_wrench']}
    stale = [(ns, d) for ns, st, d in diags if st == STATUS_STALE_ODOMETRY]
    assert stale, 'the watchdog never fired'
    last_odom = max(ns for ns in odom if ns < stale[0][0])
    # Odometry stopped within the driver's stale timeout of the kill ...
    assert last_odom * 1e-9 - t_kill < STALE + 0.25, last_odom * 1e-9 - t_kill
    # ... and the controller went to zero within its own timeout of the last odometry.
    assert (stale[0][0] - last_odom) * 1e-9 < STALE + 0.25, (stale[0][0] - last_odom) * 1e-9
    for ns, _ in stale:
        c = cmds[ns]
        assert c.wrench.force.x == 0.0 and c.wrench.torque.z == 0.0
    # It kept commanding zero at the control rate until data returned ...
    gap = (stale[-1][0] - stale[0][0]) * 1e-9
    assert len(stale) > 0.8 * 50 * gap, (len(stale), gap)
    # ... and the law's commands resumed once the second emulator's sentences came.
    resumed = [ns for ns, st, _ in diags if st == STATUS_OK and ns > stale[-1][0]]
    assert resumed and resumed[0] * 1e-9 - t_back < 5.0, resumed[:1]
    assert len(resumed) > 50 * 5
    assert any(abs(cmds[ns].wrench.force.x) > 1.0 for ns in resumed)
    assert 'controller: ' in out and "'stale_odometry': 1" in out, out
    # The driver's counts per source: in the summary, and in nmea/status in the bag.
    summary = next(ln for ln in out.splitlines()
                   if 'plant: per measurement: position sentences=' in ln)
    assert 'heading sentences=' in summary and 'rate_of_turn sentences=' in summary, summary
    sources = next(ln for ln in out.splitlines() if 'plant: per source: ' in ln)
    assert 'GPGGA sentences=' in sources and 'in use: position GPGGA, heading HEHDT' in \
        sources, sources
    status = {kv.key: kv.value for kv in bag['/ship/nmea/status'][-1][1].status[0].values}
    assert status['in_use.position'] == 'GPGGA' and status['in_use.heading'] == 'HEHDT', status
    status = {k: int(v) for k, v in status.items() if v.isdigit()}
    assert status['position.sentences'] > 100 and status['heading.sentences'] > 100, status
    assert status['position.out_of_order'] == status['heading.out_of_order'] == 0, status
    print(f'watchdog: odometry stopped {last_odom * 1e-9 - t_kill:.3f} s after the kill, zero '
          f'command {(stale[0][0] - last_odom) * 1e-9:.3f} s after the last odometry, '
          f'{len(stale)} zero commands over {gap:.2f} s, law resumed '
          f'{resumed[0] * 1e-9 - t_back:.2f} s after the restart')
    # The driver said it lost its data; the vessel got zero thrust when the run ended.
    plant_log = (tmp_path / 'logs' / 'plant.log').read_text()
    assert 'no odometry: ' in plant_log and 'zero thrust sent' in plant_log
    assert emulator_report(tmp_path, 'second')['last_command'] == [0.0, 0.0]
    # it sailed before the kill (measured: 85-400 commands; fewer when the start is slow)
    assert emulator_report(tmp_path, 'first')['emulator']['commands'] > 25


def test_external_mode_without_a_vessel_says_so(vessel_env, tmp_path):
    proc = subprocess.run([sys.executable, 'scripts/run_sil.py', '--plant', 'external',
                           '--vessel-timeout', '2', '--out', tmp_path / 'bag'], cwd=ROOT,
                          env=vessel_env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and 'no vessel driver' in err[0] and '/ship/odom' in err[0], err
    assert 'Traceback' not in proc.stderr
    assert not (tmp_path / 'bag').exists()


@pytest.mark.parametrize('args, expected', [
    (['--plant', 'external', '--realtime'], '--realtime: an external vessel'),
    (['--plant', 'no-such-driver --flag'], "--plant: 'no-such-driver' is neither"),
    (['--plant', '{python} {nope}'], '--plant: cannot use'),
    (['--plant', 'external', '--vessel-timeout', '-1'], '--vessel-timeout'),
])
def test_bad_plant_options_are_one_line(args, expected, tmp_path):
    proc = run_sil(*args, '--out', tmp_path / 'bag', check=False, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().count('\n') == 0 and expected in proc.stderr, proc.stderr
    assert not (tmp_path / 'bag').exists()


def test_emulator_bad_options_are_one_line(tmp_path):
    for args, expected in ((['--nmea-to', 'nohost'], '--nmea-to'),
                           (['--set', 'gga_hz=-1'], 'gga_hz'),
                           (['--set', 'no_field=1'], 'no_field'),
                           (['--datum', '95,10'], '--datum')):
        proc = subprocess.run([sys.executable, 'scripts/vessel_emulator.py', *args], cwd=ROOT,
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2, (args, proc.stderr)
        assert proc.stderr.count('\n') == 1 and expected in proc.stderr, proc.stderr


def test_a_vessel_in_the_southern_and_western_hemispheres(vessel_env, tmp_path):
    """The emulator and the driver at Rio de Janeiro (-22.9, -43.2), as a user types it."""
    from ship_sil.analysis.metrics import load_run, metrics
    run_against_emulator(vessel_env, tmp_path, (), ('datum_lat:=-22.9', 'datum_lon:=-43.2'),
                         ('--datum', '-22.9,-43.2'))
    m = metrics(load_run(tmp_path / 'bag'))
    assert m['final']['position_m'] < 0.2, m['final']
    truth = np.loadtxt(tmp_path / 'emulator_truth.csv', delimiter=',', skiprows=1)
    odom = read_mcap(tmp_path / 'bag')['/ship/odom']
    # The odometry is the emulator's local position, not a hemisphere away.
    x, y = odom[-1][1].pose.pose.position.x, odom[-1][1].pose.pose.position.y
    assert np.min(np.hypot(truth[:, 1] - x, truth[:, 2] - y)) < 0.05


def test_a_boats_own_network_replayed_into_the_driver(vessel_env, tmp_path):
    """A real boat's network (GPRMC and IIRMC, a magnetic compass, AIS) sent over UDP.

    The capture (test/boat_corpus/) goes to the driver at four times its own pace; the
    driver's nmea/status, read over DDS, names the sources it uses and the variation it
    applied, counts the AIS as unsupported and nothing as malformed, and odometry flows.
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from ship_ros_common.topics import QOS_DATA, QOS_LATEST
    from ship_vessel_driver.nmea import checksum, Fix, NmeaError, parse
    capture = ROOT / 'test' / 'boat_corpus' / 'opencpn_hakefjord_gprmc_iirmc_ais.nmea'
    lines = [ln for ln in capture.read_text().splitlines() if ln.strip()]
    ais = sum(1 for ln in lines if ln.startswith('!AIVDM') and
              checksum(ln[1:ln.rindex('*')]) == ln[ln.rindex('*') + 1:])
    ports = free_udp_ports(2)
    log = open(tmp_path / 'driver.log', 'w')
    driver = subprocess.Popen(driver_cmd(ports) + ['-p', 'stale_timeout:=2.0'], cwd=ROOT,
                              env=vessel_env, stdout=log, stderr=subprocess.STDOUT, text=True)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(vessel_env['ROS_DOMAIN_ID']))
    status, odom = [], []
    try:
        node = rclpy.create_node('listener', namespace='/ship', context=ctx)
        node.create_subscription(DiagnosticArray, 'nmea/status', status.append, QOS_LATEST)
        node.create_subscription(Odometry, 'odom', odom.append, QOS_DATA)
        executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        deadline = time.monotonic() + 60.0
        while 'listening for NMEA' not in (tmp_path / 'driver.log').read_text():
            assert driver.poll() is None and time.monotonic() < deadline, \
                (tmp_path / 'driver.log').read_text()
            executor.spin_once(timeout_sec=0.05)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        start, first = time.monotonic(), None
        for line in lines:
            try:
                msg = parse(line)
                utc = msg.time_s if isinstance(msg, Fix) else None
            except NmeaError:
                utc = None
            if utc is not None:
                first = utc if first is None else first
                while time.monotonic() < start + (utc - first) / 4.0:
                    executor.spin_once(timeout_sec=0.01)
            sock.sendto((line + '\r\n').encode('ascii'), ('127.0.0.1', ports[0]))
        sock.close()
        status.clear()
        while len(status) < 2 and time.monotonic() < deadline:  # a status after the last line
            executor.spin_once(timeout_sec=0.05)
    finally:
        rclpy.shutdown(context=ctx)
        code = stop(driver)
    assert code == 130, (tmp_path / 'driver.log').read_text()  # stopped by Ctrl-C
    assert status, 'no nmea/status received'
    values = {kv.key: kv.value for kv in status[-1].status[0].values}
    assert values['in_use.heading'] == 'IIHDG', values
    assert values['heading.variation'].endswith('(IIHDG)'), values
    assert values['in_use.position'] in ('GPGGA', 'GPRMC'), values
    assert values['unsupported.AIVDM'] == str(ais) and int(values['unsupported']) > ais, values
    assert values['malformed'] == '0' and values['out_of_order'] == '0', values
    assert int(values['source.IIRMC.sentences']) > 10 and int(values['odometry']) > 0, values
    assert len(odom) > 0
    assert 'Traceback' not in (tmp_path / 'driver.log').read_text()


@pytest.mark.parametrize('param, expected', [
    ('rate:=abc', "Trying to set parameter 'rate' to 'abc' of type 'STRING'"),
    ('magnetic_variation:=200.0', 'magnetic_variation: 200.0 is not within +-180 deg'),
    ('magnetic_deviation:=[1.0,2.0]', 'give one deviation per heading'),
    ('magnetic_deviation_headings:=[0.0,90.0]', 'magnetic_deviation has 1 values and '
     'magnetic_deviation_headings 2'),
    ('talkers.position:=[gp]', "talkers.position: ['gp'] are not talkers"),
])
def test_bad_driver_parameters_are_one_line(vessel_env, param, expected):
    proc = subprocess.run(driver_cmd(free_udp_ports(2)) + ['-p', param], cwd=ROOT,
                          env=vessel_env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and expected in err[0] and 'bad parameter' in err[0], proc.stderr
