"""Scenario configuration: built-ins, YAML loading and one clear error per bad value."""

import pytest
from ship_core.config import ConfigError
from ship_sil.scenario import BUILTIN, load_scenario, Scenario, scenario_from_dict


def test_builtins():
    paper, drag = BUILTIN['paper'], BUILTIN['paper_drag']
    assert paper.duration == 450.0 and paper.control_rate == 50.0 and paper.steps == 22500
    assert paper.disturbance.drag_u == 0.0 and drag.disturbance.drag_u == 0.05
    assert drag.disturbance.drag_v == 0.05 and drag.model == paper.model
    assert (paper.gains.k1, paper.gains.k, paper.gains.c1) == (0.01, 0.03, 10.0)
    assert (paper.gains.cr, paper.gains.c, paper.gains.c4) == (3.0, 10.0, 1.0)
    assert paper.initial_state.as_tuple() == (0.12, 2.5, 0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize('name', list(BUILTIN))
def test_round_trip_through_plain_data(name):
    sc = BUILTIN[name]
    assert scenario_from_dict(sc.to_dict()) == sc


def test_yaml_file_with_base_and_overrides(tmp_path):
    f = tmp_path / 'short_circle.yaml'
    f.write_text('base: paper\nduration: 60\nmodel: {d22: 120}\n'
                 'path: {kind: circle, radius: 25, speed: 0.4}\n'
                 'reference_initial: {equilibrium: true}\n'
                 'limits: {tau_u_max: .inf, tau_r_max: 40}\n')
    sc = load_scenario(str(f))
    assert sc.name == 'short_circle' and sc.duration == 60.0 and sc.model.d22 == 120.0
    assert sc.model.m11 == 200.0 and sc.path.kind == 'circle' and sc.path.radius == 25.0
    assert isinstance(sc.duration, float)
    assert sc.limits.tau_u_max == float('inf') and sc.limits.tau_r_max == 40.0


@pytest.mark.parametrize('data, message', [
    ({'model': {'m11': 0}}, r'^model\.m11: must be > 0 kg, got 0\.0$'),
    ({'model': {'d22': -5}}, r'^model\.d22: must be > 0 kg/s'),
    ({'gains': {'k': -0.1}}, r'^gains\.k: must be > 0'),
    ({'gains': {'c4': -1}}, r'^gains\.c4: must be >= 0'),
    ({'gains': {'derivative': 'approx'}}, r'^gains\.derivative: must be one of exact, printed'),
    ({'duration': float('nan')}, r'^duration: must be finite'),
    ({'control_rate': 'fast'}, r'^control_rate: expected a number in Hz'),
    ({'plant_substeps': 1.5}, r'^plant_substeps: expected an integer'),
    ({'plant_substeps': 0}, r'^plant_substeps: must be >= 1'),
    ({'colour': 'red'}, r'^colour: unknown key; allowed keys here: allocation, control_rate, '),
    ({'model': {'mass': 1}}, r'^model\.mass: unknown key; allowed keys here: d11, d22'),
    ({'model': 3}, r'^model: expected a mapping'),
    ({'path': {'kind': 'spiral'}}, r'^path\.kind: must be one of sinusoid, line, circle'),
    ({'path': {'kind': 'line', 'speed': 0}}, r'^path\.speed: must be > 0'),
    ({'path': {'speed_x': 0.0}}, r'^path\.speed_x: must be > 0'),
    ({'reference_initial': {'u_r': 0.3, 'v_r': 0.1}}, r'must equal the path speed'),
    ({'reference_initial': {'u_r': 0.3, 'v_r': None}}, r'^reference_initial\.v_r: expected a'),
    ({'model': {'m22': float('inf')}}, r'^model\.m22: must be finite'),
    ({'model': {'m11': 300}}, r'^model: m11 = 300 > m22 = 250'),
    ({'initial_state': {'x': float('inf')}}, r'^initial_state\.x: must be finite'),
    ({'disturbance': {'current': {'speed': -1}}}, r'^disturbance\.current\.speed: must be >= 0'),
    ({'limits': {'tau_u_max': 0}}, r'^limits\.tau_u_max: must be > 0'),
    ({'duration': 10.01}, r'^duration: 10\.01 s is not a whole number of control periods'),
    ({'name': 'a b'}, r'^name: use letters'),
    ({'disturbance': {'drag_u': True}}, r'^disturbance\.drag_u: expected a number'),
])
def test_bad_values_name_the_key_and_the_allowed_range(data, message):
    with pytest.raises(ConfigError, match=message):
        scenario_from_dict({'base': 'paper', **data})


def test_bad_files(tmp_path):
    with pytest.raises(ConfigError,
                       match=r'not a built-in scenario \(paper, paper_drag, paper_short\)'):
        load_scenario('no_such_scenario')
    with pytest.raises(ConfigError, match=r'cannot read the scenario file'):
        load_scenario(str(tmp_path / 'missing.yaml'))
    bad = tmp_path / 'bad.yaml'
    bad.write_text('duration: [1, 2\n')
    with pytest.raises(ConfigError, match=r'bad\.yaml: not valid YAML at line'):
        load_scenario(str(bad))
    wrong = tmp_path / 'wrong.yaml'
    wrong.write_text('base: paper\ngains: {c1: -1}\n')
    with pytest.raises(ConfigError, match=r'wrong\.yaml: gains\.c1: must be > 0'):
        load_scenario(str(wrong))
    listing = tmp_path / 'list.yaml'
    listing.write_text('- 1\n- 2\n')
    with pytest.raises(ConfigError, match=r'list\.yaml: expected a mapping'):
        load_scenario(str(listing))


def test_direct_construction_is_validated_too():
    with pytest.raises(ConfigError, match='duration'):
        Scenario(duration=-1.0)


def test_run_reports_take_only_topic_counts_from_the_logs(tmp_path):
    from ship_sil.run.launch import SilRun
    sil = SilRun({'planner': {}}, {}, '/ship', tmp_path)
    (tmp_path / 'planner.log').write_text(
        '[INFO] [1.0] [ship.planner]: published /ship/reference=500\n'
        '[INFO] [2.0] [ship.planner]: published ahead 3 times after /clock was silent\n'
        '[WARN] [3.0] [ship.planner]: finished with {"late": 2}\n')
    sil.logs = {'planner': open(tmp_path / 'planner.log')}
    r = sil.reports()
    assert r['published'] == {'/ship/reference': 500}
    assert r['warnings'] == ['planner: {"late": 2}']


def test_a_route_starts_on_its_first_waypoint_with_the_robust_law_unless_told_otherwise():
    route = {'kind': 'waypoints', 'points': [[10, 5], [100, 50], [100, 100]], 'speed': 0.8}
    s = scenario_from_dict({'base': 'paper', 'duration': 100, 'path': route})
    assert s.initial_state.as_tuple() == pytest.approx((10, 5, 0.4636476, 0.8, 0, 0))
    assert s.reference_initial.equilibrium and s.controller.law == 'robust'
    again = scenario_from_dict(s.to_dict())  # what the bag stores resolves to the same
    assert again == s
    given = scenario_from_dict({'base': 'paper', 'duration': 100, 'path': route,
                                'controller': {'law': 'paper'}, 'initial_state': {'x': 3.0}})
    assert given.controller.law == 'paper' and given.initial_state.x == 3.0
    assert given.initial_state.y == 2.5  # the rest from the base, as for every other key
    # Other paths keep the paper's defaults.
    line = scenario_from_dict({'base': 'paper', 'path': {'kind': 'line', 'speed': 0.301496}})
    assert line.controller.law == 'paper' and not line.reference_initial.equilibrium


@pytest.mark.parametrize('name', ['harbour_route', 'area_survey'])
def test_the_example_missions_load(name):
    from conftest import ROOT
    s = load_scenario(str(ROOT / 'scenarios' / f'{name}.yaml'))
    assert s.name == name and s.path.route.duration <= s.duration


def test_route_defaults_apply_per_field():
    route = {'kind': 'waypoints', 'points': [[0, 0], [100, 0]]}
    s = scenario_from_dict({'base': 'paper', 'duration': 60, 'path': route,
                            'controller': {'robust': {'guidance_gain': 0.1}},
                            'reference_initial': {}})
    assert s.controller.law == 'robust' and s.controller.robust.guidance_gain == 0.1
    assert s.reference_initial.equilibrium


def test_model_names_a_vessel_whose_nominal_model_the_controller_uses():
    """The plant sails the vessel's hull; the planner and controller use another's model."""
    from ship_core.config import to_dict
    from ship_sil.vessels import load_vessel
    sc = scenario_from_dict({'vessel': 'cybership2', 'model': 'paper'})
    assert to_dict(sc.model) == to_dict(load_vessel('paper').nominal_model())
    assert to_dict(sc.hull) == to_dict(load_vessel('cybership2').hull)
    assert sc.limits == load_vessel('cybership2').limits
    alone = scenario_from_dict({'model': 'cybership2'})  # no vessel: eq. (4) of that model
    assert to_dict(alone.model) == to_dict(load_vessel('cybership2').nominal_model())
    with pytest.raises(ConfigError, match=r'^model: .*no_such_boat'):
        scenario_from_dict({'vessel': 'paper', 'model': 'no_such_boat'})
