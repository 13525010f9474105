"""Each node's parameters file under its package's config/ is the node's own, key for key.

A node started with ``--ros-args --params-file <pkg>/config/<node>.yaml`` ignores a key it
does not declare, so a misspelt or stale key would silently do nothing: here every key of
each file is a parameter that the node declares, every parameter the node declares is in
the file (with its description as the comment above it), and the node takes the values.
"""

import math

from conftest import ROOT
import pytest
import yaml

pytestmark = pytest.mark.ros

CONFIGS = (
    ('ship_plant', 'plant', 'ship_plant.plant_node', 'PlantNode'),
    ('ship_planner', 'planner', 'ship_planner.planner_node', 'PlannerNode'),
    ('ship_controller', 'controller', 'ship_controller.controller_node', 'ControllerNode'),
    ('ship_vessel_driver', 'nmea_driver', 'ship_vessel_driver.nmea_driver_node',
     'NmeaDriverNode'),
    ('ship_sil', 'recorder', 'ship_sil.bags.recorder', 'RecorderNode'),
    ('ship_allocator', 'allocator', 'ship_allocator.allocator_node', 'AllocatorNode'),
    ('ship_trials', 'trial_node', 'ship_trials.trial_node', 'TrialNode'),
)
#: Parameters that rclpy declares on every node by itself.
RCLPY_OWN = {'use_sim_time', 'start_type_description_service'}


def flatten(tree: dict, prefix: str = '') -> dict:
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(flatten(value, f'{prefix}{key}.'))
        else:
            out[prefix + key] = value
    return out


@pytest.mark.parametrize('pkg,name,module,cls', CONFIGS)
def test_config_file_is_the_nodes_own(pkg, name, module, cls, tmp_path):
    import importlib

    import rclpy
    from ship_ros_common.runner import declare_runner_parameters
    path = ROOT / pkg / 'config' / f'{name}.yaml'
    data = yaml.safe_load(path.read_text())
    assert list(data) == [f'/**/{name}'], list(data)
    in_file = flatten(data[f'/**/{name}']['ros__parameters'])
    # The recorder's bag directory is the one value a user must give (-p output:=DIR),
    given = {'output': str(tmp_path / 'bag')} if name == 'recorder' else {}
    if name == 'trial_node':  # and the trial node's trial set (-p trial_set:=FILE)
        given = {'trial_set': str(ROOT / pkg / 'config' / 'trials_paper.yaml')}
    rclpy.init(args=['--ros-args', '--params-file', str(path),
                     *sum((['-p', f'{k}:={v}'] for k, v in given.items()), [])])
    try:
        node = getattr(importlib.import_module(module), cls)()
        declare_runner_parameters(node)
        declared = set(node._parameters) - RCLPY_OWN
        assert set(in_file) == declared, (f'{path.name}: not declared by the node '
                                          f'{sorted(set(in_file) - declared)}, missing '
                                          f'{sorted(declared - set(in_file))}')
        for key, value in {**in_file, **given}.items():
            got = node.get_parameter(key).value
            if value == []:  # rcl reads an empty list as a parameter not set: the node, empty
                assert got is None or list(got) == [], key
            elif isinstance(value, float) and math.isnan(value):  # .nan: a value not known
                assert isinstance(got, float) and math.isnan(got), key
            else:
                assert got == value, key
        text = path.read_text()
        for key in in_file:
            description = node.describe_parameters([key])[0].description
            assert f'# {description}' in text, (key, description)
        if name == 'recorder':
            node.writer.close()
        node.destroy_node()
    finally:
        rclpy.try_shutdown()


def test_the_planner_takes_a_geodetic_route_from_a_parameters_file(tmp_path):
    """A boat-side planner given a route in its parameters file (docs/missions.md)."""
    import rclpy
    from ship_planner.paths import Waypoints
    from ship_planner.planner_node import PlannerNode
    path = tmp_path / 'planner.yaml'
    path.write_text(
        '/**/planner:\n  ros__parameters:\n    mode: external\n    duration: 300.0\n'
        '    path:\n      kind: waypoints\n      frame: geodetic\n      datum_lat: -22.9\n'
        '      datum_lon: -43.2\n      points: [-22.9, -43.2, -22.9, -43.198, -22.8985, -43.198]\n'
        '      speed: 1.0\n      turn_radius: 10.0\n    reference_initial:\n'
        '      equilibrium: true\n')
    rclpy.init(args=['--ros-args', '--params-file', str(path)])
    try:
        node = PlannerNode()
        route = node.planner.path
        assert route == Waypoints(points=(-22.9, -43.2, -22.9, -43.198, -22.8985, -43.198),
                                  frame='geodetic', datum_lat=-22.9, datum_lon=-43.2,
                                  speed=1.0, turn_radius=10.0)
        assert node.pub_status is not None  # a route reports its progress
        assert 200.0 < route.route.leg_lengths[0] < 210.0  # 0.002 deg of longitude at 22.9 S
        node.destroy_node()
    finally:
        rclpy.shutdown()


def test_a_boat_side_planner_refuses_a_route_without_points_and_takes_integers(tmp_path):
    """A parameters file that forgets path.points is refused; integer lists are taken."""
    import subprocess
    import sys
    path = tmp_path / 'planner.yaml'
    path.write_text('/**/planner:\n  ros__parameters:\n    mode: external\n    path:\n'
                    '      kind: waypoints\n      point: [0, 0, 100, 0]\n')  # a typo
    proc = subprocess.run([sys.executable, '-m', 'ship_planner.planner_node', '--ros-args',
                           '--params-file', str(path)], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1, proc.stderr
    assert 'path.points: a waypoints path needs it; set it in the parameters file' in proc.stderr
    import rclpy
    from ship_planner.planner_node import PlannerNode
    path.write_text('/**/planner:\n  ros__parameters:\n    mode: external\n'
                    '    duration: 300.0\n    path:\n'
                    '      kind: waypoints\n      points: [0, 0, 100, 0, 100, 50]\n'
                    '      fly_over: [2]\n      waypoint_tolerance: 3.0\n'
                    '    reference_initial:\n      equilibrium: true\n')
    rclpy.init(args=['--ros-args', '--params-file', str(path)])
    try:
        node = PlannerNode()
        assert node.planner.path.points == (0.0, 0.0, 100.0, 0.0, 100.0, 50.0)
        assert node.planner.path.route.kinds[1] == 'fly_over'
        assert node.planner.path.route.tolerance == 3.0
        node.destroy_node()
    finally:
        rclpy.shutdown()
    # The planner's default duration (450 s) is longer than this route's stop at waypoint 3.
    path.write_text('/**/planner:\n  ros__parameters:\n    mode: external\n    path:\n'
                    '      kind: waypoints\n      points: [0, 0, 100, 0, 100, 50]\n'
                    '    reference_initial:\n      equilibrium: true\n')
    proc = subprocess.run([sys.executable, '-m', 'ship_planner.planner_node', '--ros-args',
                           '--params-file', str(path)], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1, proc.stderr
    assert 'duration: 450 s is longer than the route: its reference stops at waypoint 3 at ' \
        't = ' in proc.stderr, proc.stderr
