"""The package layout holds its rules: what goes on a boat never imports the simulator.

Read statically from the sources (every import statement, at any depth, by ``ast``):

* the boat-side packages (controller, planner, vessel driver) import neither ``ship_plant``
  nor ``ship_sil``; the controller never imports the planner; the foundation packages import
  none of the functional ones;
* the numeric cores import no rclpy and no message package;
* each package's ``package.xml`` lists exactly the packages its code imports (no more, no
  fewer), and its ``setup.py`` installs every Python package folder it has;
* the example controllers and plants of other projects (``examples/``) import rclpy, message
  packages and themselves only (the plant PyYAML too): nothing of the SIL's Python code
  (docs/controller_interface.md, docs/plant_interface.md).
"""

import ast
from pathlib import Path
import sys
import xml.etree.ElementTree as ET

from conftest import ROOT
import pytest

PACKAGES = ('ship_core', 'ship_ros_common', 'ship_plant', 'ship_planner', 'ship_controller',
            'ship_vessel_driver', 'ship_allocator', 'ship_trials', 'ship_sil')
BOAT = ('ship_controller', 'ship_planner', 'ship_vessel_driver', 'ship_allocator',
        'ship_trials')
FOUNDATION = ('ship_core', 'ship_ros_common')
SIMULATION = ('ship_plant', 'ship_sil')
#: Packages of other projects' controllers and plants, in examples/.
EXAMPLES = ('los_autopilot', 'faulty_controller', 'twin_hull_plant')
#: Libraries an example may use besides the standard library, ROS and message packages: the
#: plant reads the scenario file ({scenario}, YAML).
EXAMPLE_LIBRARIES = {'twin_hull_plant': {'yaml'}}
#: Modules that are numeric cores: no rclpy, no message package (everything of ship_core).
CORES = {
    'ship_plant': ('plant', 'environment', 'mismatch'),
    'ship_planner': ('paths', 'planner'),
    'ship_controller': ('backstepping', 'pairing', 'robust', 'laws'),
    'ship_vessel_driver': ('nmea', 'estimator'),
    'ship_trials': ('trial_core',),
}
#: Imported top-level module -> the package.xml dependency that provides it.
KEYS = {
    'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib', 'mcap': 'python3-mcap', 'rosbags': 'python3-rosbags',
    'distributed': 'python3-distributed', 'backports': 'python3-backports-zstd',
    'foxglove': 'python3-foxglove-sdk-pip', 'websocket': 'python3-websocket',
}
ROS = {'rclpy', 'ament_index_python', 'builtin_interfaces', 'diagnostic_msgs', 'geometry_msgs',
       'nav_msgs', 'rcl_interfaces', 'rosgraph_msgs', 'std_msgs', 'ship_interfaces',
       'visualization_msgs', 'sensor_msgs'}
STDLIB = set(sys.stdlib_module_names)


def imports_of(path: Path) -> set:
    """Return the top-level module names imported anywhere in a Python file."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(a.name.split('.')[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.split('.')[0])
    return names


def home(pkg: str) -> Path:
    """Return the folder of a package (its package.xml)."""
    return ROOT / 'examples' / pkg if pkg in EXAMPLES else ROOT / pkg


def sources(pkg: str):
    """Return the Python files of a package's code (not its setup.py)."""
    return sorted((home(pkg) / pkg).rglob('*.py'))


def package_imports(pkg: str) -> set:
    out = set()
    for f in sources(pkg):
        out |= imports_of(f)
    return out - STDLIB - {pkg}


def declared(pkg: str) -> set:
    root = ET.parse(home(pkg) / 'package.xml').getroot()
    return {e.text.strip() for e in root if e.tag in ('depend', 'exec_depend')}


def test_every_package_is_checked():
    found = {p.parent.name for p in ROOT.glob('ship_*/package.xml')} - {'ship_interfaces'}
    assert found == set(PACKAGES)


@pytest.mark.parametrize('pkg', BOAT)
def test_boat_side_packages_never_import_the_simulator(pkg):
    for f in sources(pkg):
        bad = imports_of(f) & set(SIMULATION)
        assert not bad, f'{f.relative_to(ROOT)} imports {sorted(bad)}'


def test_the_controller_does_not_borrow_from_the_planner():
    for f in sources('ship_controller'):
        assert 'ship_planner' not in imports_of(f), f


@pytest.mark.parametrize('pkg', FOUNDATION)
def test_foundations_import_no_functional_package(pkg):
    functional = set(PACKAGES) - set(FOUNDATION)
    for f in sources(pkg):
        assert not imports_of(f) & functional, f
    if pkg == 'ship_core':
        for f in sources(pkg):
            assert not imports_of(f) - STDLIB - {'ship_core'}, f'{f} imports beyond the stdlib'


@pytest.mark.parametrize('pkg', sorted(CORES))
def test_numeric_cores_import_no_ros(pkg):
    for name in CORES[pkg]:
        f = ROOT / pkg / pkg / f'{name}.py'
        assert f.exists(), f
        bad = {m for m in imports_of(f) if m in ROS or m.endswith('_msgs')
               or m == 'ship_ros_common'}
        assert not bad, f'{f.relative_to(ROOT)} imports {sorted(bad)}'


@pytest.mark.parametrize('pkg', EXAMPLES)
def test_example_controllers_import_nothing_of_the_sil(pkg):
    for f in sources(pkg):
        bad = imports_of(f) - STDLIB - ROS - {pkg} - EXAMPLE_LIBRARIES.get(pkg, set())
        assert not bad, f'{f.relative_to(ROOT)} imports {sorted(bad)}'
    assert sources(pkg), pkg


@pytest.mark.parametrize('pkg', PACKAGES + EXAMPLES)
def test_package_xml_lists_exactly_what_the_code_imports(pkg):
    needed = {KEYS.get(m, m) for m in package_imports(pkg)}
    unknown = {m for m in needed if m not in ROS and m not in KEYS.values()
               and m not in PACKAGES}
    assert not unknown, f'{pkg}: no package.xml key known for {sorted(unknown)}'
    have = declared(pkg)
    assert have == needed, (f'{pkg}/package.xml: missing {sorted(needed - have)}, '
                            f'unused {sorted(have - needed)}')


@pytest.mark.parametrize('pkg', PACKAGES + EXAMPLES)
def test_every_python_folder_is_a_package(pkg):
    top = home(pkg) / pkg
    folders = [p for p in top.rglob('*') if p.is_dir() and p.name != '__pycache__']
    for d in [top, *folders]:
        assert (d / '__init__.py').exists(), f'{d.relative_to(ROOT)} has no __init__.py'
