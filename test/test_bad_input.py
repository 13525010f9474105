"""Bad input gets one line naming what is wrong and the fix, exit 2, no traceback, no bag.

Scenario files, campaign specs and their options, damaged bags for resim_controller.py,
YAML 1.2 numbers in every YAML the tooling reads, and --help of every script.
"""

from pathlib import Path
import shutil
import subprocess
import sys

from conftest import ROOT
import pytest

pytestmark = pytest.mark.ros


def script(name, *args, timeout=120):
    return subprocess.run([sys.executable, f'scripts/{name}', *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def refused(proc, *needles):
    """Assert exit 2 with one line on stderr holding every needle, and no traceback."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout[-2000:], proc.stderr[-2000:])
    assert proc.stderr.count('\n') == 1, proc.stderr
    assert 'Traceback' not in proc.stderr + proc.stdout
    for needle in needles:
        assert needle in proc.stderr, (needle, proc.stderr)


SCENARIOS = [
    ('garbage', b'\xff\x00\x81garbage\x80\x9f\n', 'not a text file'),
    ('nul', b'\x00\x01\x02', 'not a text file'),
    ('baselist', b'base: [a]\n', "base: must be one of paper, paper_drag, paper_short, got ['a']"),
    ('basemap', b'base: {a: 1}\n', 'base: must be one of'),
    ('mixed', b'base: paper\n1: 2\nfoo: 3\n', '1: not a key name'),
    ('mixednested', b'base: paper\ngains: {1: 2, kk: 3}\n', 'gains.1: not a key name'),
    ('tinycircle', b'base: paper\npath: {kind: circle, radius: 1.0e-300}\n',
     'path: its derivatives overflow at t = 0.00 s'),
    ('smallcircle', b'base: paper\npath: {kind: circle, radius: 1.0e-6}\n',
     'path: its course rate reaches'),
    ('fastline', b'base: paper\npath: {kind: line, speed: 1000.0}\n',
     'path: its speed v_p reaches 1e+03 m/s at t = 0.00 s, beyond the plausible 100'),
    ('farline', b'base: paper\npath: {kind: line, x0: 2.0e+7}\n',
     'path: its position reaches 2e+07 m from the origin'),
    ('hugesine', b'base: paper\npath: {kind: sinusoid, amplitude: 1.0e+300, omega: 1.0e+10}\n',
     'path: its derivatives overflow'),
    ('kindlist', b'base: paper\npath: {kind: [1]}\n', 'path.kind: must be one of'),
    ('longname', b'name: ' + b'a' * 65 + b'\n', 'name: use letters, digits, "-" and "_" only, '
     '1 to 64 of them'),
    # Routes and surveys (path kinds waypoints, survey).
    ('onepoint', b'base: paper\npath: {kind: waypoints, points: [[0, 0]]}\n',
     'path.points: a route needs at least two waypoints, got 1'),
    ('repeated', b'base: paper\npath: {kind: waypoints, points: [[0, 0], [0, 0], [9, 9]]}\n',
     'path.points: waypoint 1 and waypoint 2 are in the same place'),
    ('sharpturn', b'base: paper\npath: {kind: waypoints, turn_radius: 10, points: [[0, 0], '
     b'[100, 0], [100, 10], [0, 10]]}\n', 'path.points: leg 2 (waypoint 2 to 3) is 10 m long'),
    ('datum', b'base: paper\npath: {kind: waypoints, frame: geodetic, datum_lat: -95, '
     b'points: [[-22.9, -43.2], [-22.8, -43.2]]}\n', 'path.datum_lat: must be > -90 and < 90 deg'),
    ('latlon', b'base: paper\npath: {kind: waypoints, frame: geodetic, datum_lat: -22.9, '
     b'datum_lon: -43.2, points: [[-22.9, -43.2], [-43.2, -222.9]]}\n',
     'path.points[1]: [-43.2, -222.9] is not [lat, lon] in degrees'),
    ('surveytolerance', b'base: paper\npath: {kind: survey, spacing: 50, turn_radius: 12, area: '
     b'[[0, 0], [200, 0], [200, 100], [0, 100]]}\n', 'path.area: the fly-by turn at the end of '
     'line 1 (90.0 deg at turn_radius 12 m) passes 5.95 m from it, farther than '
     'waypoint_tolerance 5 m; make turn_radius at most 10 m, or fly over the ends of the lines '
     '(turn: fly_over)'),
    ('narrowsurvey', b'base: paper\npath: {kind: survey, spacing: 20, turn_radius: 10, area: '
     b'[[0, 0], [90, 0], [90, 90]]}\n',
     'path.spacing: 20 m is less than the two 90 deg fly-by turns between lines need'),
    ('noarea', b'base: paper\npath: {kind: survey, spacing: 50}\n',
     'path.area: a survey path needs it; give it, e.g. area: [[0, 0], [200, 0]'),
    ('swapped', b'base: paper\npath: {kind: waypoints, frame: geodetic, points: [[63.438, '
     b'10.399], [10.403, 63.438]]}\n', 'path.points[1]: [10.403, 63.438] is'),
    ('tautoobig', b'base: paper\nduration: auto\nreference_initial: {equilibrium: true}\nlimits: '
     b'{tau_r_max: 0.5}\npath: {kind: waypoints, points: [[0, 0], [100, 0], [100, 100]]}\n',
     'path: its feedforward tau_r reaches 1.401 N m at t = 188.06 s on leg 1 (waypoint 1 to 2), '
     'in the turn at waypoint 2, beyond limits.tau_r_max = 0.5 N m'),
    ('routeinit', b'base: paper\nduration: 200\npath: {kind: waypoints, points: [[0, 0], '
     b'[100, 0]]}\n'
     b'reference_initial: {equilibrium: false}\n',
     'reference_initial: sqrt(u_r^2 + v_r^2) = 0.301496 m/s must equal the path speed'),
    # Azimuths and rudders (thrusters.kinds).
    ('thrusterkind', b'base: paper\nthrusters: {names: a, kinds: sail, x: [0], y: [0], '
     b'angle: [0], k_ahead: [1], k_astern: [1], n_max: [1], n_min: [-1], deadband: [0], '
     b'time_constant: [0], rate_max: [0]}\n',
     'thrusters.kinds: give one of fixed, azimuth, rudder per thruster (1: a), separated by '
     "commas, got 'sail'"),
    ('rudderfields', b'base: paper\nthrusters: {names: a, kinds: rudder, x: [0], y: [0], '
     b'angle: [0], k_ahead: [1], k_astern: [1], n_max: [1], n_min: [-1], deadband: [0], '
     b'time_constant: [0], rate_max: [0]}\n',
     'thrusters.angle_min: give one value per thruster (1: a; 0 where it does not apply), '
     'got 0'),
    ('cutcorner', b'base: paper\npath: {kind: waypoints, points: [[0, 0], [100, 0], [0, 17.6]], '
     b'speed: 1.0, turn_radius: 6.59}\n',
     'path.points: the fly-by turn at waypoint 2 (170.0 deg at turn_radius 6.59 m) passes 84.'),
    ('flyovershort', b'base: paper\npath: {kind: waypoints, points: [[0, 0], [100, 0], '
     b'[100, 20]], turn: fly_over}\n',
     'path.points: leg 2 (waypoint 2 to 3) is 20 m long but its turns need 44 m at turn_radius '
     '10 m (44 m at waypoint 2 (flown over), 0 m at waypoint 3); make turn_radius at most 4.54'),
    ('routetoolong', b'base: paper\nduration: 900\npath: {kind: waypoints, points: [[0, 0], '
     b'[100, 0]]}\n', 'duration: 900 s is longer than the route: its reference stops at '
     'waypoint 2 at t = '),
    ('autonoroute', b'base: paper\nduration: auto\n', 'duration: auto needs a route'),
    ('hardstop', b'base: paper\nduration: auto\npath: {kind: waypoints, points: [[0, 0], '
     b'[100, 0]], stop_rate: 2.0}\n', 'path: it decelerates too hard at t = '),
]


@pytest.mark.parametrize('name, content, message', SCENARIOS, ids=[c[0] for c in SCENARIOS])
def test_bad_scenario_files_are_refused_in_one_line(tmp_path, name, content, message):
    path = tmp_path / f'{name}.yaml'
    path.write_bytes(content)
    proc = script('run_sil.py', '--scenario', path, '--out', tmp_path / 'bag')
    refused(proc, f'{name}.yaml: {message}')
    assert not (tmp_path / 'bag').exists()


def test_scenario_files_in_utf16_and_names_from_any_file_name(tmp_path):
    from ship_sil.scenario import load_scenario, NAME_MAX, scenario_from_dict
    from ship_core.config import ConfigError
    utf16 = tmp_path / 'wide.yaml'
    utf16.write_bytes('base: paper\nduration: 12\n'.encode('utf-16'))  # with its BOM
    assert load_scenario(str(utf16)).duration == 12.0
    odd = tmp_path / ('my run, v2 ' + 'x' * 80 + '.yaml')
    odd.write_text('base: paper_short\n')
    sc = load_scenario(str(odd))
    assert sc.name == ('my_run__v2_' + 'x' * 80)[:NAME_MAX]
    assert scenario_from_dict({'base': 'paper', 'name': 'n' * NAME_MAX}).name == 'n' * NAME_MAX
    with pytest.raises(ConfigError, match=r"^name: .* got 'n{20}'\.\.\. \(65 long\)$"):
        scenario_from_dict({'base': 'paper', 'name': 'n' * (NAME_MAX + 1)})


def test_yaml_12_numbers_in_every_yaml_the_tooling_reads(tmp_path):
    """1e6, -2.5E-3, .5 and .inf are numbers (YAML 1.2); '1e6' quoted stays a string."""
    from ship_sil import yaml_io
    from ship_sil.bags.mcap_io import bag_metadata, BagWriter
    from ship_sil.campaign.spec import expand, load_spec
    from ship_sil.scenario import load_scenario
    from ship_sil.tools.resim import apply_overrides
    from ship_sil.vessel.emulator import configure, parse_args
    assert yaml_io.load('[1e6, -2.5E-3, .5, -.5, 1., .inf, -.Inf, 10, 0x1f, "1e6", 1e, e6]') \
        == [1e6, -2.5e-3, 0.5, -0.5, 1.0, float('inf'), float('-inf'), 10, 31, '1e6', '1e',
            'e6']
    assert yaml_io.load(yaml_io.dump({'a': '1e6', 'b': 1e20})) == {'a': '1e6', 'b': 1e20}
    sc = tmp_path / 'sci.yaml'
    sc.write_text('base: paper\nduration: 2e2\ngains: {k: 3E-2}\nlimits: {tau_u_max: 1e3}\n')
    scenario = load_scenario(str(sc))
    assert (scenario.duration, scenario.gains.k, scenario.limits.tau_u_max) == (200.0, 0.03,
                                                                                1000.0)
    spec = tmp_path / 'campaign.yaml'
    spec.write_text('name: sci\nscenario: {base: paper, duration: 1e2}\nsteady_after: 5e1\n'
                    'lost_m: 2.5e0\nbounds: {position_m: 1e-1}\n'
                    'grid: {gains.k: [1e-2, 2e-2]}\n')
    runs = expand(load_spec(spec), tmp_path)
    assert [r['scenario']['gains']['k'] for r in runs] == [0.01, 0.02]
    assert runs[0]['scenario']['duration'] == 100.0
    emulator, _, _ = configure(parse_args(['--set', 'position_noise_m=2e-2']))
    assert emulator.sensors.position_noise_m == 0.02
    # A bag's metadata and stored scenario, and resim's --set.
    w = BagWriter(tmp_path / 'bag', {'scenario': 'duration: 1e2\ncontrol_rate: 5e1\n'})
    w.close()
    stored = yaml_io.load(bag_metadata(tmp_path / 'bag')['scenario'])
    assert stored == {'duration': 100.0, 'control_rate': 50.0}
    assert apply_overrides(load_scenario('paper').to_dict(), ['gains.k=5e-2'])['gains']['k'] \
        == 0.05


CAMPAIGNS = [
    ('intkey', 'grid:\n  1: [1, 2]\n', 'grid: 1: not a scenario field'),
    ('steady_text', 'steady_after: abc\n', 'steady_after: expected a number >= 0 (in s), '
     "got 'abc'"),
    ('lost_text', 'lost_m: abc\n', "lost_m: expected a number > 0 (in m), got 'abc'"),
    ('bounds_list', 'bounds: [1]\n', 'bounds: expected a mapping of position_m and/or '
     'heading_rad'),
    ('bounds_key', 'bounds: {position: 1}\n', 'bounds: expected a mapping'),
    ('seed_list', 'random: {n: 2, seed: [1], fields: {gains.k: {uniform: [0.01, 0.02]}}}\n',
     'random.seed: expected an integer, got [1]'),
    ('field_key', 'random: {n: 2, fields: {1: {uniform: [0, 1]}}}\n',
     'random.fields: 1: not a scenario field'),
    ('steady_late', 'steady_after: 20\n', 'steady_after: 20 s leaves the verdict no sample to '
     'judge: the runs last 20 s'),
    ('steady_late_run', 'scenario: {base: paper, duration: 200}\ngrid: {duration: [200, 50]}\n'
     'steady_after: 100\n', 'run 1 (duration=50) lasts 50 s'),
    ('top_mixed', '1: 2\nfoo: 3\n', '1: unknown key; allowed: bounds, grid'),
    ('long_name', 'name: ' + 'c' * 57 + '\n', 'name: use letters, digits, "-" and "_" only, '
     '1 to 56 of them'),
]


@pytest.mark.parametrize('name, text, message', CAMPAIGNS, ids=[c[0] for c in CAMPAIGNS])
def test_bad_campaign_specs_are_refused_before_any_run(tmp_path, name, text, message):
    spec = tmp_path / f'{name}.yaml'
    head = ('' if 'name:' in text else f'name: {name}\n') + \
        ('' if 'scenario:' in text else 'scenario: {base: paper, duration: 20}\n')
    spec.write_text(head + text)
    proc = script('campaign.py', spec, '--dry-run', '--out', tmp_path / 'out')
    refused(proc, message)
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('args, message', [
    (['--timeout', '0'], '--timeout: must be a positive number of seconds, got 0'),
    (['--timeout', 'nan'], '--timeout: must be a positive number of seconds, got nan'),
    (['--timeout', '-5'], '--timeout: must be a positive number of seconds, got -5'),
    (['--out', Path('/tmp') / ('o' * 300)], 'File name too long'),
])
def test_bad_campaign_options_are_refused_up_front(tmp_path, args, message):
    spec = tmp_path / 'ok.yaml'
    spec.write_text('name: ok\nscenario: {base: paper, duration: 20}\nsteady_after: 5\n')
    proc = script('campaign.py', spec, *args)
    refused(proc, message)


def test_a_damaged_campaign_directory_is_refused(tmp_path):
    spec = tmp_path / 'ok.yaml'
    spec.write_text('name: ok\nscenario: {base: paper, duration: 20}\nsteady_after: 5\n')
    damaged = tmp_path / 'damaged'
    damaged.mkdir()
    (damaged / 'campaign.json').write_text('{')
    refused(script('campaign.py', spec, '--out', damaged), 'campaign.json is damaged (not JSON)')
    assert (damaged / 'campaign.json').read_text() == '{'


@pytest.fixture(scope='module')
def two_second_bag(tmp_path_factory):
    from sil_helpers import run_sil
    bag = tmp_path_factory.mktemp('bad_input') / 'b'
    run_sil('--duration', 2, '--out', bag)
    return bag


def _damaged(src: Path, dst: Path, how: str) -> Path:
    shutil.copytree(src, dst)
    mcap = next(dst.glob('*.mcap'))
    data = mcap.read_bytes()
    if how == 'truncated':
        mcap.write_bytes(data[:len(data) // 2])
    elif how == 'no_mcap':
        mcap.unlink()
    elif how == 'empty_mcap':
        mcap.write_bytes(b'')
    elif how == 'corrupt_chunk':  # 400 bytes in the middle of the largest chunk's records
        from mcap.reader import make_reader
        with open(mcap, 'rb') as f:
            chunk = max(make_reader(f).get_summary().chunk_indexes,
                        key=lambda c: c.compressed_size)
        mid = chunk.chunk_start_offset + chunk.chunk_length - chunk.compressed_size // 2 - 200
        mcap.write_bytes(data[:mid] + bytes(b ^ 0x55 for b in data[mid:mid + 400])
                         + data[mid + 400:])
    elif how == 'no_metadata':
        (dst / 'metadata.yaml').unlink()
        mcap.write_bytes(data[:len(data) // 2])
    return dst


@pytest.mark.parametrize('how, message', [
    ('truncated', 'cannot read the bag (File end magic is invalid); if it was cut short or '
     'damaged, recover it: python scripts/recover_bag.py'),
    ('no_mcap', 'the bag has no .mcap file (its data); nothing to read'),
    ('empty_mcap', 'the bag has an empty .mcap file (0 bytes); nothing to read'),
    ('corrupt_chunk', 'cannot read the bag ('),
    ('no_metadata', 'no metadata.yaml (its recorder did not end it); recover it: python '
     'scripts/recover_bag.py'),
])
def test_damaged_bags_are_refused_by_resim_and_play_in_one_line(two_second_bag, tmp_path,
                                                                how, message):
    bag = _damaged(two_second_bag, tmp_path / how, how)
    refused(script('resim_controller.py', bag), f'resim: {bag}: {message}')
    refused(script('play_bag.py', bag), f'play_bag: {bag}: {message}')


def test_recover_bag_refuses_an_output_name_too_long(two_second_bag, tmp_path):
    bag = _damaged(two_second_bag, tmp_path / 'cut', 'no_metadata')
    proc = script('recover_bag.py', bag, '--out', tmp_path / ('r' * 300))
    refused(proc, 'is 300 bytes long, more than the 255 a file name may have here')
    proc = script('recover_bag.py', bag, '--out', tmp_path / ('r' * 250))
    refused(proc, 'is 257 bytes long', '<name>_0.mcap')


SCRIPTS = sorted(p.name for p in (ROOT / 'scripts').glob('*.py') if not p.name.startswith('_'))


@pytest.mark.parametrize('name', SCRIPTS)
def test_every_script_prints_help_and_starts_nothing(name):
    proc = script(name, '--help', timeout=60)
    assert proc.returncode == 0, (name, proc.stdout[-1000:], proc.stderr[-1000:])
    assert 'usage' in proc.stdout.lower() and 'Traceback' not in proc.stderr, proc.stdout


def test_run_sil_help_lists_every_built_in_scenario_and_placeholder():
    from ship_sil.run.commands import PLACEHOLDERS
    from ship_sil.scenario import BUILTIN
    text = ' '.join(script('run_sil.py', '--help', timeout=60).stdout.split())
    assert f'built-in scenario ({", ".join(BUILTIN)})' in text and 'paper_short' in text
    for name, (kind, _) in PLACEHOLDERS.items():
        assert f'{{{name}}} ({kind}:' in text, name


def test_an_offline_campaign_naming_a_foreign_controller_is_refused_up_front(tmp_path):
    spec = tmp_path / 'spec.yaml'
    spec.write_text('name: foreign\nscenario: {base: paper, duration: 10}\nsteady_after: 5\n'
                    "grid:\n  controller: [paper, '{python} -m los_autopilot.node']\n")
    proc = script('campaign.py', spec, '--engine', 'offline', '--out', tmp_path / 'out')
    refused(proc, "--engine offline: runs the project's laws only, and the spec names a "
                  "controller of another project ('{python} -m los_autopilot.node')")
    assert not (tmp_path / 'out').exists()


def test_node_entry_points_print_help_and_refuse_stray_arguments():
    for module, needle in (('ship_vessel_driver.nmea_driver_node', 'nmea_port (default 10110)'),
                           ('ship_sil.bags.recorder', "output (default ''): bag directory"),
                           ('ship_sil.vessel.emulator', '--nmea-to')):
        proc = subprocess.run([sys.executable, '-m', module, '--help'], cwd=ROOT, timeout=60,
                              capture_output=True, text=True)
        assert proc.returncode == 0 and needle in proc.stdout, (module, proc.stderr)
    for module in ('ship_vessel_driver.nmea_driver_node', 'ship_sil.bags.recorder'):
        proc = subprocess.run([sys.executable, '-m', module, '--colour', '--ros-args'],
                              cwd=ROOT, timeout=60, capture_output=True, text=True)
        refused(proc, "unknown argument '--colour'; parameters go after --ros-args")
    proc = script('nmea_driver.py', '--help')
    assert 'ship_vessel_driver/config/nmea_driver.yaml' in proc.stdout
    assert '--params-file' in proc.stdout and '-p NAME:=VALUE' in proc.stdout
