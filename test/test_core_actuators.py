"""Azimuthing thrusters and propellers with rudders, their allocation and the plant, no ROS."""

import math
import random

import numpy as np
import pytest
from ship_core import rudder
from ship_core.allocation import AllocationConfig, slewed, SteeredAllocator
from ship_core.config import ConfigError, to_dict
from ship_core.thrusters import Thrusters
from ship_plant.plant import Plant, ShipState
from ship_plant.thruster_dynamics import SimulatedThrusters
from ship_sil.run.closed_loop import simulate
from ship_sil.scenario import scenario_from_dict
from ship_sil.vessels import load_vessel

#: The keys of a resolved scenario's thrusters before the new kinds (the Otter's).
FIXED_KEYS = {'names', 'x', 'y', 'angle', 'k_ahead', 'k_astern', 'n_max', 'n_min', 'deadband',
              'time_constant', 'rate_max', 'input_unit'}


def azimuths(**changes) -> Thrusters:
    """Two azimuths 1 m aft, 0.5 m either side: 100 N ahead, 64 N astern, turning 0.5 rad/s."""
    data = {'names': 'port,starboard', 'kinds': 'azimuth,azimuth', 'x': (-1.0, -1.0),
            'y': (0.5, -0.5), 'angle': (0.0, 0.0), 'k_ahead': (0.01, 0.01),
            'k_astern': (0.0064, 0.0064), 'n_max': (100.0, 100.0), 'n_min': (-100.0, -100.0),
            'deadband': (0.0, 0.0), 'time_constant': (0.0, 0.0), 'rate_max': (0.0, 0.0),
            'angle_min': (-math.pi, -math.pi), 'angle_max': (math.pi, math.pi),
            'slew_rate': (0.5, 0.5)}
    data.update(changes)
    return Thrusters(**data)


def kvlcc2() -> Thrusters:
    return load_vessel('kvlcc2').thrusters


def mmg_normal_force(u, v, r, thrust, delta):
    """Return the MMG rudder normal force, written out for the KVLCC2 file's numbers (by hand)."""
    rho, d_p, h_r, a_r, f_a = 1025.0, 0.216, 0.345, 0.0539, 2.747
    u_p = (1 - 0.40) * u
    k_t_over_j2 = thrust / (rho * u_p ** 2 * d_p ** 2)  # K_T / J^2 = T / (rho u_P^2 D^2)
    eta = d_p / h_r
    u_r = 1.09 * u_p * math.sqrt(
        eta * (1 + 0.5 * (math.sqrt(1 + 8 * k_t_over_j2 / math.pi) - 1)) ** 2 + 1 - eta)
    v_r = -0.5175 * (v - 4.97 * r)
    alpha = delta - math.atan2(v_r, u_r)
    return 0.5 * rho * a_r * (u_r ** 2 + v_r ** 2) * f_a * math.sin(alpha)


def test_the_rudder_force_is_the_mmg_model_and_nothing_without_inflow():
    t = kvlcc2()
    # the approach condition of the paper: U_0 = 1.179 m/s, 10.4 rps (46.50 N), 35 deg
    for u, v, r, thrust, delta in ((1.179, 0.0, 0.0, 46.50, 0.61087),
                                   (0.8, 0.05, -0.02, 30.0, -0.3), (1.0, -0.1, 0.03, 5.0, 0.2)):
        flow = rudder.inflow(t, 0, u, v, r, thrust)
        assert rudder.normal_force(t, 0, flow, delta) == pytest.approx(
            mmg_normal_force(u, v, r, thrust, delta), rel=1e-12)
    flow = rudder.inflow(t, 0, 1.179, 0.0, 0.0, 46.50)
    assert rudder.normal_force(t, 0, flow, 0.61087) == pytest.approx(57.6, abs=0.05)
    surge, sway, yaw = rudder.forces(t, 0, flow, 0.61087, 0.0)
    assert yaw == pytest.approx(212.0, abs=1.0) and sway < 0.0 and surge < 0.0
    # no speed and no thrust: no force at any angle; thrust alone: the race alone
    for delta in (-0.6, 0.0, 0.3):
        assert rudder.forces(t, 0, rudder.inflow(t, 0, 0.0, 0.0, 0.0, 0.0), delta, 0.0) == \
            (0.0, 0.0, 0.0)
    bollard = rudder.inflow(t, 0, 0.0, 0.0, 0.0, 46.5)
    race = 1.09 * 0.5 * math.sqrt(0.216 / 0.345 * 8 * 46.5 / (1025 * math.pi * 0.216 ** 2))
    assert bollard.u == pytest.approx(race, rel=1e-12) and bollard.v == 0.0
    # astern thrust makes no race over the rudder
    assert rudder.inflow(t, 0, 0.0, 0.0, 0.0, -30.0).speed_sq == 0.0


def test_the_rudder_angle_inverts_the_lift_curve_and_clips_to_its_range():
    t = kvlcc2()
    flow = rudder.inflow(t, 0, 1.0, 0.03, -0.01, 40.0)
    for moment in (-150.0, -20.0, 0.0, 35.0, 120.0):
        delta = rudder.angle_for(t, 0, flow, moment)
        made = rudder.forces(t, 0, flow, delta, 0.0)[2]
        assert made == pytest.approx(moment, abs=1e-9)
        # the finite difference of the moment is the closed form's derivative c cos(2d - b)
        h = 1e-6
        slope = (rudder.forces(t, 0, flow, delta + h, 0.0)[2]
                 - rudder.forces(t, 0, flow, delta - h, 0.0)[2]) / (2 * h)
        assert slope == pytest.approx(
            flow.gain * math.cos(2 * delta - math.atan2(flow.v, flow.u)), rel=1e-6)
    # going astern (the water from behind the rudder): the other branch of the inverse
    astern = rudder.inflow(t, 0, -0.5, 0.01, 0.0, 0.0)
    for moment in (-10.0, 0.0, 8.0):  # it makes at most about 18 N m
        delta = rudder.angle_for(t, 0, astern, moment)
        assert abs(delta) < 0.5  # not the branch near 90 deg
        assert rudder.forces(t, 0, astern, delta, 0.0)[2] == pytest.approx(moment, abs=1e-9)
    assert rudder.angle_for(t, 0, flow, 1e4) == t.angle_max[0]
    assert rudder.angle_for(t, 0, flow, -1e4) == t.angle_min[0]
    # without inflow no angle makes a moment: the rudder stays where it is
    still = rudder.inflow(t, 0, 0.0, 0.0, 0.0, 0.0)
    assert rudder.angle_for(t, 0, still, 100.0, now=0.2) == 0.2


def test_azimuths_make_the_demanded_wrench_without_sway_where_they_can():
    """Extended thrust: the least-norm forces of the 3 x 4 system, then angles and thrusts."""
    t = azimuths()
    alloc = SteeredAllocator(t)
    b = np.array([[1, 0, 1, 0], [0, 1, 0, 1], [-0.5, -1.0, 0.5, -1.0]])  # (Fx, Fy) per azimuth
    rng = random.Random(7)
    worst = 0.0
    for _ in range(200):
        tau = (rng.uniform(-100, 150), rng.uniform(-40, 40))
        out = alloc.allocate(*tau)
        forces = np.linalg.pinv(b) @ np.array([tau[0], 0.0, tau[1]])
        if np.hypot(forces[0::2], forces[1::2]).max() > 100.0:
            continue
        assert not out.saturated
        worst = max(worst, abs(out.surge - tau[0]), abs(out.sway), abs(out.yaw - tau[1]))
        for i in range(2):
            assert -math.pi <= out.angles[i] <= math.pi
            assert -64.0 <= out.thrusts[i] <= 100.0
            made = out.thrusts[i] * np.array([math.cos(out.angles[i]), math.sin(out.angles[i])])
            assert made == pytest.approx(forces[2 * i:2 * i + 2], abs=1e-9)
    assert worst < 1e-9
    # beyond the thrusters: yaw first keeps the moment, and every thrust stays in range
    out = alloc.allocate(400.0, 30.0)
    assert out.saturated and out.yaw == pytest.approx(30.0, abs=1e-6)
    assert out.surge < 400.0 and max(out.thrusts) <= 100.0 + 1e-9


def test_an_azimuth_reverses_rather_than_leave_its_range():
    """Range +-90 deg: a force astern is made with the thrust astern, the angle near 0."""
    half = (-math.pi / 2, -math.pi / 2), (math.pi / 2, math.pi / 2)
    alloc = SteeredAllocator(azimuths(angle_min=half[0], angle_max=half[1]))
    out = alloc.allocate(-60.0, 0.0)
    assert all(abs(a) < 1e-9 for a in out.angles) and out.thrusts == pytest.approx((-30, -30))
    assert out.surge == pytest.approx(-60.0) and not out.saturated
    # with the full circle too, the nearest way that makes the thrust; beyond the 64 N astern
    # it turns round
    alloc = SteeredAllocator(azimuths())
    assert alloc.allocate(-60.0, 0.0).angles == pytest.approx((0.0, 0.0), abs=1e-9)
    out = alloc.allocate(-150.0, 0.0)
    assert all(abs(abs(a) - math.pi) < 1e-9 for a in out.angles) and not out.saturated
    assert out.thrusts == pytest.approx((75.0, 75.0)) and out.surge == pytest.approx(-150.0)
    # while they still point ahead, they are sent the force's component along where they
    # point (astern, at most 64 N), not 75 N ahead; slewed turns them at 0.5 rad/s
    out = alloc.allocate(-150.0, 0.0, angles=[0.0, 0.0])
    assert out.thrusts == pytest.approx((-64.0, -64.0)) and out.surge == pytest.approx(-128.0)
    turned = slewed(alloc.thrusters, [0.0, 0.0], out.angles, 1.0)
    assert [abs(a) for a in turned] == pytest.approx([0.5, 0.5])
    assert [a * b > 0 for a, b in zip(turned, out.angles)] == [True, True]


def test_the_simulated_azimuths_slew_within_their_limits_and_make_their_wrench():
    """Azimuths on the centre line 1 m ahead and aft: the yaw moment needs them turned."""
    t = azimuths(time_constant=(0.2, 0.2), x=(1.0, -1.0), y=(0.0, 0.0))
    sim = SimulatedThrusters(t, AllocationConfig(), 0.1)
    angles = [list(sim.angles)]
    for k in range(80):
        tau = (50.0, 20.0) if k < 40 else (-60.0, -10.0)
        surge, sway, yaw, _ = sim.step(*tau, (0.5, 0.0, 0.0))
        angles.append(list(sim.angles))
        # the wrench from the period's mean angles and thrusts
        mean = [0.5 * (a + b) for a, b in zip(angles[-2], angles[-1])]
        expect = sum(np.array([math.cos(a), math.sin(a), x * math.sin(a) - y * math.cos(a)])
                     * f for a, f, x, y in zip(mean, sim.thrusts, t.x, t.y))
        assert (surge, sway, yaw) == pytest.approx(tuple(expect), abs=1e-12)
    rates = np.diff(np.array(angles), axis=0) / 0.1
    assert np.abs(rates).max() <= 0.5 + 1e-12
    assert np.abs(rates).max() == pytest.approx(0.5)  # the turn was slew-limited
    # at the end the azimuths point where the allocation asks and make the wrench asked for
    out = SteeredAllocator(t).allocate(-60.0, -10.0)
    assert sim.angles == pytest.approx(list(out.angles), abs=1e-9)
    assert (surge, sway, yaw) == pytest.approx((-60.0, 0.0, -10.0), abs=1e-3)


def test_the_kvlcc2_allocation_makes_surge_with_thrust_and_yaw_with_the_rudder():
    t = kvlcc2()
    alloc = SteeredAllocator(t, AllocationConfig())
    velocity, thrust = (1.1, 0.02, -0.01), [45.0]
    for tau in ((36.3, 0.0), (36.3, 120.0), (20.0, -150.0), (60.0, 50.0)):
        out = alloc.allocate(*tau, velocity, thrust)
        assert not out.saturated
        assert (out.surge, out.yaw) == pytest.approx(tau, abs=1e-9)
        assert t.angle_min[0] <= out.angles[0] <= t.angle_max[0]
    # random inflows, thrusts and demands: what fits is made (measured: 421 of 500 fit, to
    # 4.5e-13)
    rng, made = random.Random(3), 0
    for _ in range(500):
        velocity = (rng.uniform(0.3, 1.3), rng.uniform(-0.05, 0.05), rng.uniform(-0.02, 0.02))
        tau = (rng.uniform(0.0, 80.0), rng.uniform(-150.0, 150.0))
        out = alloc.allocate(*tau, velocity, [rng.uniform(5.0, 100.0)])
        if not out.saturated:
            made += 1
            assert (out.surge, out.yaw) == pytest.approx(tau, abs=1e-9)
    assert made > 400
    # more yaw than the rudder makes at this inflow: the rudder at its stop, surge kept
    out = alloc.allocate(36.3, 1000.0, velocity, thrust)
    assert out.saturated and out.angles[0] == t.angle_max[0]
    assert out.surge == pytest.approx(36.3, abs=1e-9) and 0.0 < out.yaw < 1000.0
    # at rest with the propeller stopped the rudder cannot turn the ship
    out = alloc.allocate(0.0, 100.0, (0.0, 0.0, 0.0), [0.0])
    assert out.yaw == 0.0 and out.thrusts == (0.0,)


def test_the_kvlcc2_file_sails_at_the_speed_its_propeller_makes_and_turns_with_its_rudder():
    """At the paper's 10.4 rps (46.50 N) the file's ship sails at sqrt((1 - t_P) T / x_uu).

    Then 35 deg of rudder (the paper's turning test) turns it to port, the rudder slewing at
    15.8 deg/s, with the yaw moment from the rudder alone.
    """
    v = load_vessel('kvlcc2')
    plant = Plant(v.hull, ShipState(u=1.0), 0.05, thrusters=v.thrusters,
                  allocation=v.allocation)
    for _ in range(4000):  # 200 s
        plant.step(0.78 * 46.50, 0.0)
    assert plant.thrusters.thrusts[0] == pytest.approx(46.50, rel=1e-9)
    assert plant.state[3] == pytest.approx(math.sqrt(0.78 * 46.50 / 36.3055), rel=1e-4)
    assert plant.state[3] == pytest.approx(0.9995, abs=1e-4)
    angles = []
    for _ in range(1200):  # 60 s with the rudder's largest moment asked for
        plant.step(0.78 * 46.50, 212.0)
        angles.append(plant.thrusters.angles[0])
    rates = np.diff(angles) / 0.05
    assert np.abs(rates).max() <= 0.27576 + 1e-12 and max(angles) == pytest.approx(0.61087)
    assert plant.state[5] > 0.02 and plant.state[2] > 0.5  # turning to port


def test_a_bad_actuator_field_is_one_line_naming_it():
    base = to_dict(kvlcc2())
    cases = (
        ({'kinds': 'rudder,fixed'}, r'kinds: give one of fixed, azimuth, rudder per thruster '
                                    r'\(1: main\)'),
        ({'kinds': 'sail'}, r'kinds: give one of fixed, azimuth, rudder'),
        ({'rudder_area': []}, r'rudder_area: give one value per thruster \(1: main; 0 where '
                              r'it does not apply\), got 0'),
        ({'rudder_area': [0.0]}, r'rudder_area\[0\] \(main\): must be > 0 for a rudder'),
        ({'wake_fraction': [1.2]}, r'wake_fraction\[0\] \(main\): must be >= 0 and < 1'),
        ({'angle_max': [-0.1]}, r'angle_min\[0\], angle_max\[0\] \(main\): give -2 pi <= '
                                r'angle_min <= 0 <= angle_max <= 2 pi'),
        ({'slew_rate': [-1.0]}, r'slew_rate\[0\] \(main\): must be >= 0'),
        ({'angle': [0.3]}, r'angle\[0\] \(main\): a propeller with a rudder points ahead'),
        ({'propeller_diameter': [0.5]}, r'propeller_diameter\[0\] \(main\): must be <= '
                                        r'rudder_span'),
    )
    for change, message in cases:
        with pytest.raises(ConfigError, match=message):
            Thrusters(**{k: tuple(v) if isinstance(v, list) else v
                         for k, v in {**base, **change}.items()})


def test_a_bad_vessel_file_is_refused_naming_the_file_and_the_key(tmp_path):
    from conftest import ROOT
    text = (ROOT / 'vessels' / 'kvlcc2.yaml').read_text().replace(
        'slew_rate: [0.27576]', 'slew_rate: [-0.27576]')
    path = tmp_path / 'myship.yaml'
    path.write_text(text)
    with pytest.raises(ConfigError, match=r'vessel: .*myship.yaml: thrusters.slew_rate\[0\] '
                                          r'\(main\): must be >= 0 \(0: no limit\), got '
                                          r'-0.27576'):
        scenario_from_dict({'name': 'x', 'vessel': str(path)})


def test_fixed_thrusters_resolve_as_before_and_the_new_kinds_round_trip():
    otter = scenario_from_dict({'name': 'o', 'vessel': 'otter'})
    assert set(otter.to_dict()['thrusters']) == FIXED_KEYS
    kv = scenario_from_dict({'name': 'k', 'vessel': 'kvlcc2', 'duration': 10.0,
                             'path': {'kind': 'line', 'speed': 1.0},
                             'reference_initial': {'equilibrium': True}})
    resolved = kv.to_dict()
    assert resolved['thrusters']['kinds'] == 'rudder'
    assert scenario_from_dict(resolved) == kv


def test_the_offline_engine_sails_the_kvlcc2_on_a_line_with_its_propeller_and_rudder():
    """The robust law through the KVLCC2's propeller and rudder, on the vessel's own gains.

    At its approach speed, started 0.5 m off the line; measured 2026-12-23: largest error
    0.51 m (the start), 0.008 m at 200 s, heading within 0.035 rad, saturated 2.7 %.
    """
    data = {'name': 'kvlcc2_line', 'vessel': 'kvlcc2', 'duration': 200.0,
            'path': {'kind': 'line', 'speed': 1.179, 'heading': 0.0},
            'reference_initial': {'equilibrium': True},
            'initial_state': {'y': 0.5, 'u': 1.179}, 'controller': {'law': 'robust'}}
    traj = simulate(scenario_from_dict(data))
    assert traj.position_error.max() < 0.55 and traj.position_error[-1] < 0.05
    assert np.abs(traj.heading_error).max() < 0.1 and traj.saturated.mean() < 0.1
    # the rudder made the yaw moment: the plant applied more than the thrust alone can
    assert np.abs(traj.cmd[:, 1]).max() > 100.0


def test_the_kvlcc2_allocator_params_file_is_the_vessel_files_and_the_nodes_own_keys():
    """config/allocator_kvlcc2.yaml: allocator.yaml's keys, the vessel file's thrusters."""
    import yaml
    from conftest import ROOT
    from ship_core.config import from_dict

    def params(name):
        data = yaml.safe_load((ROOT / 'ship_allocator' / 'config' / name).read_text())
        return data['/**/allocator']['ros__parameters']

    def keys(tree, prefix=''):
        return {k for key, value in tree.items()
                for k in (keys(value, f'{prefix}{key}.') if isinstance(value, dict)
                          else {prefix + key})}

    kv, otter = params('allocator_kvlcc2.yaml'), params('allocator.yaml')
    assert keys(kv) == keys(otter)
    assert from_dict(Thrusters, kv['thrusters']) == kvlcc2()
    assert from_dict(Thrusters, otter['thrusters']) == load_vessel('otter').thrusters


def test_the_offline_engine_sails_a_boat_with_azimuths_from_an_edited_vessel():
    """The Otter's propellers on azimuths 0.8 m aft (+-pi, 1 rad/s), given in the scenario.

    The robust law on a line, started 0.5 m off: measured 0.0027 m calm and 0.0054 m in a
    0.1 m/s cross current, largest after 100 s.
    """
    thrusters = to_dict(load_vessel('otter').thrusters)
    thrusters.update(kinds='azimuth,azimuth', x=[-0.8, -0.8], angle_min=[-math.pi] * 2,
                     angle_max=[math.pi] * 2, slew_rate=[1.0, 1.0])
    for current, bound in ((0.0, 0.004), (0.1, 0.007)):
        data = {'name': 'otter_azimuths', 'vessel': 'otter', 'duration': 200.0,
                'thrusters': thrusters, 'path': {'kind': 'line', 'speed': 1.5},
                'reference_initial': {'equilibrium': True},
                'disturbance': {'current': {'speed': current, 'direction': math.pi / 2}},
                'initial_state': {'y': 0.5, 'u': 1.5}, 'controller': {'law': 'robust'}}
        scenario = scenario_from_dict(data)
        assert scenario.to_dict()['thrusters']['kinds'] == 'azimuth,azimuth'
        traj = simulate(scenario)
        assert traj.position_error[5000:].max() < bound
