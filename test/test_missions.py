"""Missions in the SIL and against the vessel emulator: geodetic routes, surveys, progress."""

import json
import math
import subprocess
import sys

from conftest import ROOT
import pytest
from sil_helpers import read_mcap, run_sil
from test_vessel import driver_plant, free_udp_ports, start_emulator, stop

pytestmark = pytest.mark.ros

#: A datum in the southern and western hemispheres (Guanabara Bay).
DATUM = (-22.9, -43.2)


def geodetic_route(tmp_path, local, duration, speed=1.0, turn_radius=5.0, start=(0.0, -1.0),
                   name='route'):
    """Write a scenario whose route has the local waypoints as [lat, lon] around DATUM."""
    from ship_core.geodesy import LocalFrame
    frame = LocalFrame(*DATUM)
    points = ', '.join(f'[{lat:.8f}, {lon:.8f}]'
                       for lat, lon in (frame.to_geodetic(x, y) for x, y in local))
    heading = math.atan2(local[1][1] - local[0][1], local[1][0] - local[0][0])
    path = tmp_path / f'{name}.yaml'
    path.write_text(
        f'name: {name}\nbase: paper\nduration: {duration}\n'
        f'path: {{kind: waypoints, frame: geodetic, datum_lat: {DATUM[0]}, datum_lon: '
        f'{DATUM[1]}, points: [{points}], speed: {speed}, turn_radius: {turn_radius}}}\n'
        f'reference_initial: {{equilibrium: true}}\ncontroller: {{law: robust}}\n'
        f'initial_state: {{x: {start[0]}, y: {start[1]}, psi: {heading}, u: {speed}}}\n'
        f'limits: {{tau_u_max: 150.0, tau_r_max: 40.0}}\n')
    return path


def progress_messages(bag):
    msgs = read_mcap(bag)
    status = msgs['/ship/planner/status']
    refs = {m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
            for _, m, _ in msgs['/ship/reference']}
    out = []
    for _, m, _ in status:
        stamp = m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
        assert stamp in refs  # stamped like the reference sample it describes
        (s,) = m.status
        out.append((stamp, s.message, {kv.key: kv.value for kv in s.values}))
    return out


def test_a_geodetic_route_in_the_sil_reports_its_legs(tmp_path):
    from ship_sil.scenario import load_scenario
    local = [(0.0, 0.0), (60.0, 0.0), (75.0, 45.0), (20.0, 70.0)]
    scenario = geodetic_route(tmp_path, local, 'auto')
    proc = run_sil('--scenario', scenario, '--out', tmp_path / 'bag')
    assert 'route: 3 of 3 legs completed (legs 1, 2, 3) by the ship: 4 of 4 waypoints reached ' \
        'by the ship (within 5 m); the last waypoint reached at t = ' in proc.stdout, proc.stdout
    steps = load_scenario(str(scenario)).steps  # duration: auto, the route's end
    progress = progress_messages(tmp_path / 'bag')
    # One a second of the reference, and the last sample.
    assert len(progress) == len(range(0, steps, 50)) + ((steps - 1) % 50 != 0)
    legs = [int(v['leg']) for _, _, v in progress]
    to_go = [float(v['route_to_go_m']) for _, _, v in progress]
    assert legs == sorted(legs) and legs[0] == 1 and set(legs) == {1, 2, 3, 4}
    assert to_go == sorted(to_go, reverse=True) and to_go[-1] < 0.01  # stopped at the end
    assert progress[0][1].startswith('reference: leg 1 of 3 (waypoint 1 to 2)')
    assert progress[-1][1] == 'reference: route finished, 3 of 3 legs'
    assert all(v['legs'] == '3' and v['progress_of'] == 'reference' for _, _, v in progress)
    # Legs and errors in the analysis; the waypoints are in the XY figure's data.
    out = tmp_path / 'analysis'
    an = subprocess.run([sys.executable, 'scripts/analyze_bag.py', tmp_path / 'bag', '--out',
                         out], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert an.returncode == 0, an.stderr
    mission = json.loads((out / 'metrics.json').read_text())['mission']
    assert mission['legs_completed'] == 3 and len(mission['legs']) == 3
    for (x, y), (wx, wy) in zip(local, mission['waypoints']):
        assert abs(x - wx) < 1e-3 and abs(y - wy) < 1e-3  # lat/lon (8 decimals) back in odom
    first, *rest = mission['legs']
    assert first['cross_track_max_m'] > 0.9  # the ship starts 1 m off the first leg
    assert all(leg['cross_track_max_m'] < 0.5 for leg in rest), mission['legs']
    assert '   3    3 -> 4 ' in an.stdout and (out / 'xy_path.png').stat().st_size > 10000


def test_a_survey_in_the_sil_flies_every_line(tmp_path):
    scenario = tmp_path / 'survey.yaml'
    scenario.write_text(
        'name: survey\nbase: paper\nduration: auto\n'
        'path: {kind: survey, area: [[0, 0], [80, 0], [80, 60], [0, 60]], spacing: 20, '
        'turn_radius: 5, speed: 1.0, line_heading: 0.0, start_side: left}\n'
        'reference_initial: {equilibrium: true}\ncontroller: {law: robust}\n'
        'initial_state: {x: -9.2, y: 50.0, psi: 0.0, u: 1.0}\n')
    proc = run_sil('--scenario', scenario, '--out', tmp_path / 'bag')
    # Three lines at y = 50, 30, 10 (the first on the left), joined by two legs across.
    assert 'route: 5 of 5 legs completed' in proc.stdout, proc.stdout
    assert 'survey coverage 99.' in proc.stdout or 'survey coverage 100.0 %' in proc.stdout
    from ship_sil.analysis.metrics import load_run, metrics
    mission = metrics(load_run(tmp_path / 'bag'))['mission']
    assert mission['coverage']['fraction'] >= 0.99, mission['coverage']
    ys = [round(y, 6) for _, y in mission['waypoints']]
    assert ys == [50.0, 50.0, 30.0, 30.0, 10.0, 10.0]
    assert all(leg['cross_track_max_m'] < 0.05 for leg in mission['legs']), mission['legs']


def test_a_sharp_fly_over_turn_in_the_sil_is_flown_through_its_waypoint(tmp_path):
    """A 170 deg turn flown over, over DDS: the ship's track in the bag, read independently."""
    a = math.radians(170.0)
    points = [(0.0, 0.0), (60.0, 0.0), (60.0 + 45.0 * math.cos(a), 45.0 * math.sin(a))]
    scenario = tmp_path / 'sharp.yaml'
    scenario.write_text(
        'name: sharp\nbase: paper\nduration: auto\n'
        f'path: {{kind: waypoints, points: {[list(p) for p in points]}, speed: 1.0, '
        'turn_radius: 8.0, turn: fly_over}\n'
        'initial_state: {x: 0.0, y: -1.0, psi: 0.0, u: 1.0}\n'
        'limits: {tau_u_max: 150.0, tau_r_max: 40.0}\n')
    proc = run_sil('--scenario', scenario, '--out', tmp_path / 'bag')
    assert 'route: 2 of 2 legs completed (legs 1, 2) by the ship: 3 of 3 waypoints reached by ' \
        'the ship (within 5 m); the last waypoint reached at t = ' in proc.stdout, proc.stdout
    msgs = read_mcap(tmp_path / 'bag')
    track = [(m.pose.pose.position.x, m.pose.pose.position.y) for _, m, _ in msgs['/ship/odom']]
    ref = [(m.x, m.y) for _, m, _ in msgs['/ship/reference']]

    def closest(xy, p):
        return min(math.hypot(x - p[0], y - p[1]) for x, y in xy)
    assert closest(ref, points[1]) < 0.02  # the reference goes through the turn's waypoint
    assert closest(track, points[1]) < 0.1, closest(track, points[1])  # and so does the ship
    assert math.hypot(track[-1][0] - points[2][0], track[-1][1] - points[2][1]) < 0.05
    last = progress_messages(tmp_path / 'bag')[-1]
    assert last[1] == 'reference: route finished, 2 of 2 legs', last


def test_a_geodetic_route_against_the_emulator_in_a_southern_datum(vessel_env, tmp_path):
    """The emulator and the driver in the route's datum: the vessel flies the route."""
    local = [(0.0, 0.0), (22.0, 0.0), (30.0, 16.0)]
    scenario = geodetic_route(tmp_path, local, 42, start=(0.0, -0.3), name='southern')
    ports = free_udp_ports(2)
    emu = start_emulator(vessel_env, ports, tmp_path, 'emulator', '--scenario', str(scenario),
                         f'--datum={DATUM[0]},{DATUM[1]}')
    try:
        plant = driver_plant(ports, 'datum_lat:={datum_lat}', 'datum_lon:={datum_lon}')
        proc = subprocess.run([sys.executable, 'scripts/run_sil.py', '--plant', plant,
                               '--scenario', scenario, '--out', tmp_path / 'bag'],
                              cwd=ROOT, env=vessel_env, capture_output=True, text=True,
                              timeout=300)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    finally:
        assert stop(emu) == 0
    assert f'datum_lat:={DATUM[0]!r} -p datum_lon:={DATUM[1]!r}' in proc.stdout
    assert 'route: 2 of 2 legs completed' in proc.stdout, proc.stdout
    from ship_sil.analysis.metrics import load_run, metrics
    run = load_run(tmp_path / 'bag')
    mission = metrics(run)['mission']
    assert all(leg['samples'] > 100 for leg in mission['legs'])
    # The vessel's true track (the emulator's, in its datum's frame) passes the last waypoint
    # and the middle of the first leg: the route, the driver and the emulator share one frame
    # (another datum would put them kilometres apart). 5 m leaves room for a loaded machine,
    # where wall-clock odometry gaps set the vessel off by metres; unloaded it is centimetres.
    truth = [[float(v) for v in row.split(',')[1:3]]
             for row in (tmp_path / 'emulator_truth.csv').read_text().split()[1:]]
    for px, py in ((11.0, 0.0), local[-1]):
        assert min(math.hypot(x - px, y - py) for x, y in truth) < 5.0, (px, py)
