"""Routes and surveys (ship_planner.route, ship_planner.survey, paths): pure core, no ROS."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from ship_core.config import ConfigError
from ship_core.geodesy import DEFAULT_DATUM, LocalFrame
from ship_core.model import ShipParams
from ship_planner.paths import path_from_dict, Survey, Waypoints
from ship_planner.planner import Planner, ReferenceInitial
from ship_planner.route import corner_distance, Route, Turn
from ship_planner.survey import convexity_error, lawnmower

#: Fly-by turns of up to 90.6 deg at 12 m: they pass up to 6.05 m from their waypoints.
ROUTE = Route([(0, 0), (120, 10), (150, 90), (40, 130), (-30, 60)], 0.8, 12.0, tolerance=6.1)


def refused(data, *needles):
    with pytest.raises(ConfigError) as exc:
        path_from_dict(data)
    msg = str(exc.value)
    assert '\n' not in msg
    for needle in needles:
        assert needle in msg, (needle, msg)
    return msg


@pytest.mark.parametrize('route', [
    ROUTE,
    # A 170 deg turn flown over, at 0.7 m/s with 8 m turns.
    Route([(0, 0), (60, 0),
           (60 - 60 * math.cos(math.radians(10)), 60 * math.sin(math.radians(10)))],
          0.7, 8.0, turns=['fly_by', 'fly_over', 'fly_by']),
], ids=['fly_by', 'fly_over'])
def test_derivatives_match_finite_differences_everywhere(route):
    rng = np.random.default_rng(3)
    h = 1e-4
    for t in np.concatenate([rng.uniform(0.0, route.end, 400),
                             route._t_stop + np.array([-0.5, 0.5, 3.0, 7.0])]):  # the stop
        lo, mid, hi = (np.array(route.derivatives(t + d)) for d in (-h, 0.0, h))
        fd = (hi - lo) / (2 * h)
        for order in range(3):
            for axis in (0, 4):
                assert abs(fd[axis + order] - mid[axis + order + 1]) < 1e-6, (t, axis, order)


def test_the_third_derivative_is_continuous_where_pieces_join():
    """The curvature and its slope are continuous: x''' and y''' do not jump at a turn."""
    for t in [p.s0 / ROUTE.speed for p in ROUTE._pieces[1:-1]] + [ROUTE._t_stop]:
        before, after = ROUTE.derivatives(t - 1e-7), ROUTE.derivatives(t + 1e-7)
        for i in range(8):
            assert abs(before[i] - after[i]) < 1e-6, (t, i, before[i], after[i])


def test_positions_agree_with_an_independent_quadrature_of_the_course():
    for deflection in (0.3, -1.2, math.radians(170)):
        turn = Turn(deflection, 7.0)
        for frac in (0.13, 0.5, 0.91, 1.0):
            sigma = frac * turn.length
            x = quad(lambda s: math.cos(turn.course(s)), 0.0, sigma, epsabs=1e-13)[0]
            y = quad(lambda s: math.sin(turn.course(s)), 0.0, sigma, epsabs=1e-13)[0]
            px, py = turn.position(sigma)
            assert abs(px - x) < 1e-10 and abs(py - y) < 1e-10


def test_straight_parts_lie_on_the_legs_and_the_route_ends_at_the_last_waypoint():
    pts = ROUTE.points
    for piece in ROUTE._pieces[:-1]:
        if piece.turn is not None:
            continue
        x, *_, y, _, _, _ = ROUTE.derivatives(piece.s0 / ROUTE.speed + 1e-3)
        k = min(range(len(pts) - 1), key=lambda k: _distance_to_segment((x, y), pts[k],
                                                                        pts[k + 1]))
        assert _distance_to_segment((x, y), pts[k], pts[k + 1]) < 1e-9
    # The reference stops at the last waypoint: within 1 cm at its arrival, nearer later.
    end = ROUTE.derivatives(ROUTE.duration)
    assert abs(math.hypot(end[0] - pts[-1][0], end[4] - pts[-1][1]) - 0.01) < 1e-9
    later = ROUTE.derivatives(ROUTE.end)
    assert math.hypot(later[0] - pts[-1][0], later[4] - pts[-1][1]) < 0.01 * math.exp(-1.9)
    assert 0.0 < math.hypot(later[1], later[5]) < 1e-3


def _distance_to_segment(p, a, b):
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    q = max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / (dx * dx + dy * dy)))
    return math.hypot(p[0] - ax - q * dx, p[1] - ay - q * dy)


def test_speed_is_constant_and_curvature_never_exceeds_one_over_the_turn_radius():
    for t in np.linspace(0.0, ROUTE.end, 3001):
        d = ROUTE.derivatives(t)
        vp = math.hypot(d[1], d[5])
        if t <= ROUTE._t_stop:
            assert abs(vp - 0.8) < 1e-12
        else:  # the stop, on the straight end of the last leg
            assert 0.0 < vp < 0.8 and abs(d[1] * d[6] - d[5] * d[2]) < 1e-15
        kappa = (d[1] * d[6] - d[5] * d[2]) / vp ** 3
        assert abs(kappa) <= 1.0 / 12.0 + 1e-12


def test_turns_begin_and_end_on_the_legs_at_the_corner_distance():
    for deflection in (0.2, 1.0, -2.0, math.radians(175)):
        d = corner_distance(deflection, 5.0)
        assert abs(corner_distance(deflection, 10.0) - 2 * d) < 1e-9  # linear in the radius
        turn = Turn(deflection, 5.0)
        end = turn.position(turn.length)
        # From the waypoint at (d, 0), the end lies d along the outgoing direction.
        assert math.hypot(end[0] - d - d * math.cos(deflection),
                          end[1] - d * math.sin(deflection)) < 1e-9
    assert abs(corner_distance(math.pi / 2, 1.0) - 1.8360) < 1e-4


def test_progress_counts_legs_and_distances():
    p0 = ROUTE.progress(0.0)
    assert (p0.leg, p0.legs, p0.legs_completed) == (1, 4, 0)
    assert abs(p0.route_to_go - ROUTE.length) < 1e-9
    previous = p0
    for t in np.linspace(0.0, ROUTE.duration, 500)[1:]:
        p = ROUTE.progress(t)
        assert p.leg >= previous.leg and p.route_to_go <= previous.route_to_go
        assert abs(p.travelled + p.route_to_go - ROUTE.length) < 1e-9
        previous = p
    end = ROUTE.progress(ROUTE.duration + 1e-6)
    assert (end.leg, end.legs_completed) == (5, 4) and end.route_to_go < 0.01
    assert ROUTE.progress(ROUTE.duration - 1e-3).legs_completed == 3
    # A leg ends in the middle of the turn at its far waypoint.
    mid = [p for p in ROUTE._pieces if p.turn is not None][0]
    t_mid = (mid.s0 + 0.5 * mid.turn.length) / ROUTE.speed
    assert ROUTE.leg_at(t_mid - 1e-6) == 0 and ROUTE.leg_at(t_mid + 1e-6) == 1


def test_geodetic_waypoints_use_the_vessel_drivers_frame_in_every_hemisphere():
    from ship_vessel_driver.nmea import LocalFrame as DriverFrame
    assert DriverFrame is LocalFrame  # one frame for the driver and the planner
    for datum in (DEFAULT_DATUM, (-22.9, -43.2), (-33.86, 151.21), (64.1, -21.9)):
        frame = LocalFrame(*datum)
        local = [(0.0, 0.0), (150.0, -20.0), (200.0, 120.0)]
        lat_lon = [frame.to_geodetic(x, y) for x, y in local]
        w = path_from_dict({'kind': 'waypoints', 'frame': 'geodetic', 'datum_lat': datum[0],
                            'datum_lon': datum[1], 'points': [list(p) for p in lat_lon]})
        for (x, y), (rx, ry) in zip(local, w.route.points):
            assert abs(x - rx) < 1e-6 and abs(y - ry) < 1e-6


def test_a_route_across_the_antimeridian():
    w = path_from_dict({'kind': 'waypoints', 'frame': 'geodetic', 'datum_lat': -17.0,
                        'datum_lon': 179.999, 'points': [[-17.0, 179.999], [-17.0, -179.998],
                                                         [-16.998, -179.998]]})
    assert 300.0 < w.route.leg_lengths[0] < 330.0  # 0.003 deg of longitude, not 360


def test_points_as_pairs_or_flat_lists_and_the_scenario_round_trip():
    a = path_from_dict({'kind': 'waypoints', 'points': [[0, 0], [50, 0], [50, 50]]})
    b = path_from_dict({'kind': 'waypoints', 'points': [0, 0, 50, 0, 50, 50]})
    assert a == b and a.points == (0.0, 0.0, 50.0, 0.0, 50.0, 50.0)
    again = path_from_dict(a.to_dict())
    assert again == a and again.route.length == a.route.length


@pytest.mark.parametrize('data,needles', [
    ({'points': [[0, 0]]}, ('path.points', 'at least two waypoints')),
    ({'points': []}, ('path.points', 'at least two waypoints')),
    ({'points': [[0, 0], [10, 0], [10, 0], [10, 20]]},
     ('waypoint 2 and waypoint 3 are in the same place', 'remove the repeated one')),
    ({'points': [[0, 0], [100, 0], [0, 1]]}, ('turns 179.4 deg at waypoint 2', 'add a waypoint',
                                              'fly over it (fly_over: [2]')),
    ({'points': [[0, 0], [100, 0], [0, 17.6]], 'turn_radius': 6.59},
     ('the fly-by turn at waypoint 2 (170.0 deg at turn_radius 6.59 m) passes 84', 'from it, '
      'farther than waypoint_tolerance 5 m; make turn_radius at most 0.39', 'fly_over: [2]')),
    ({'points': [[0, 0], [100, 0], [100, 100]], 'waypoint_tolerance': 4.0},
     ('passes 4.96 m from it', 'make turn_radius at most 8.06 m')),
    ({'points': [[0, 0], [100, 0], [100, 30]], 'turn': 'fly_over'},
     ('leg 2 (waypoint 2 to 3) is 30 m long but its turns need 44 m at turn_radius 10 m',
      '44 m at waypoint 2 (flown over)', 'make turn_radius at most 6.81 m')),
    ({'points': [[0, 0], [100, 0], [100, 100]], 'fly_over': [3]},
     ('path.fly_over[0]: 3 is not a waypoint with a turn', 'from 2 to 2')),
    ({'points': [[0, 0], [100, 0], [100, 100], [0, 100]], 'fly_over': [2], 'fly_by': [2]},
     ('path.fly_by[0]: waypoint 2 is in both fly_over and fly_by',)),
    ({'points': [[0, 0], [100, 0], [100, 100]], 'fly_over': [2.5]},
     ('path.fly_over[0]: 2.5 is not a waypoint',)),
    ({'points': [[0, 0], [5, 0]], 'speed': 1.0},
     ('leg 1 (waypoint 1 to 2) is too short to stop on', 'needs 7.39 m at 1 m/s',
      'stop_rate 0.2 1/s')),
    ({'turn': 'cut'}, ('path.turn', 'fly_by, fly_over')),
    ({'points': [[0, 0], [100, 0], [100, 15], [200, 15]], 'turn_radius': 10.0},
     ('leg 2 (waypoint 2 to 3) is 15 m long', 'make turn_radius at most 4.08 m')),
    ({'points': [0, 0, 1]}, ('path.points', 'even length')),
    ({'points': [[0, 0], [1, 2, 3]]}, ('path.points[1]', 'pair')),
    ({'points': [[0, 0], [1, 'x']]}, ('path.points[1]', 'two finite numbers')),
    ({'points': [[0, 0], [1, float('nan')]]}, ('path.points[1]', 'two finite numbers')),
    ({'points': [0.0, 0.0, 1.0, float('nan')]}, ('path.points[3]', 'finite number')),
    ({'points': 'somewhere'}, ('path.points', 'list of numbers')),
    ({'frame': 'geodetic', 'datum_lat': 91.0}, ('path.datum_lat', '< 90')),
    ({'frame': 'geodetic', 'datum_lon': 190.0}, ('path.datum_lon', '<= 180')),
    ({'frame': 'geodetic', 'datum_lat': 90.0, 'points': [[89.9, 0], [89.8, 0]]},
     ('path.datum_lat: must be > -90 and < 90 deg, got 90.0',)),
    ({'frame': 'geodetic', 'points': [[63.438, 10.399], [10.403, 63.438]]},
     ('path.points[1]: [10.403, 63.438] is', 'km from the datum (63.438, 10.399)',
      'not [lon, lat]')),
    ({'frame': 'geodetic', 'points': [[0, 0], [50, 0]]}, ('path.points[0]: [0, 0] is',)),
    ({'points': [[0, 0], [1e12, 0]]}, ('path.points: waypoint 2 (1e+12, 0) is 1e+12 m from',)),
    ({'speed': 1.0, 'bare': True},
     ('path.points: a waypoints path needs it', 'points: [[0, 0], [100, 0]')),
    ({'frame': 'geodetic', 'points': [[63.4, 10.4], [95.0, 10.4]]},
     ('path.points[1]', 'latitude 95 deg')),
    ({'frame': 'mercator'}, ('path.frame', 'local, geodetic')),
    ({'speed': 0.0}, ('path.speed', '> 0')),
    ({'turn_radius': -1.0}, ('path.turn_radius', '> 0')),
], ids=lambda v: str(v)[:40])
def test_bad_routes_are_refused_in_one_line_naming_the_key(data, needles):
    data = dict(data)
    given = {} if data.pop('bare', False) else {
        'points': [[63.4, 10.4], [63.41, 10.4]] if data.get('frame') == 'geodetic' else
        [[0, 0], [50, 0]]}
    refused({'kind': 'waypoints', **given, **data}, *needles)


def test_the_radius_that_the_refusal_suggests_is_accepted():
    points = [[0, 0], [100, 0], [100, 15], [200, 15]]
    msg = refused({'kind': 'waypoints', 'points': points, 'turn_radius': 10.0})
    fix = float(msg.split('make turn_radius at most ')[1].split(' m')[0])
    path_from_dict({'kind': 'waypoints', 'points': points, 'turn_radius': fix * 0.999})
    refused({'kind': 'waypoints', 'points': points, 'turn_radius': fix * 1.01}, 'leg 2')


def test_a_lawnmower_covers_the_area_with_parallel_lines_spacing_apart():
    heading = 0.4
    area = [(0, 0), (200, 0), (230, 130), (10, 150)]
    pts = lawnmower(area, 25.0, heading, 'along', 'right', extension=5.0)
    c, s = math.cos(heading), math.sin(heading)
    across = [-x * s + y * c for x, y in pts]
    along = [x * c + y * s for x, y in pts]
    lines = [(across[i], along[i], along[i + 1]) for i in range(0, len(pts), 2)]
    local = [(-x * s + y * c) for x, y in area]
    width = max(local) - min(local)
    assert len(lines) == math.ceil(width / 25.0)
    for j, (w, a0, a1) in enumerate(lines):
        assert abs(across[2 * j + 1] - w) < 1e-9  # each line runs along the heading
        assert (a1 > a0) == (j % 2 == 0)  # the first along, then alternating
        if j:
            assert abs(abs(w - lines[j - 1][0]) - 25.0) < 1e-9
    # The first line is on the right of the heading (smallest offset to the left).
    assert lines[0][0] == min(w for w, _, _ in lines)
    left = lawnmower(area, 25.0, heading, 'against', 'left', extension=5.0)
    first = (-left[0][0] * s + left[0][1] * c, left[0][0] * c + left[0][1] * s,
             left[1][0] * c + left[1][1] * s)
    assert abs(first[0] - max(w for w, _, _ in lines)) < 1e-9 and first[2] < first[1]


def test_survey_lines_reach_beyond_the_area_by_the_turns_length():
    survey = Survey(area=(0.0, 0.0, 100.0, 0.0, 100.0, 80.0, 0.0, 80.0), spacing=40.0,
                    turn_radius=8.0)
    xs = [x for x, _ in survey.route.points]
    ext = corner_distance(math.pi / 2, 8.0)
    assert abs(min(xs) + ext) < 1e-9 and abs(max(xs) - 100.0 - ext) < 1e-9
    assert [round(y, 9) for _, y in survey.route.points] == [20.0, 20.0, 60.0, 60.0]


@pytest.mark.parametrize('data,needles', [
    ({'spacing': 10.0}, ('path.spacing: 10 m is less than', 'turn_radius at most 2.72 m')),
    ({'area': [[0, 0], [100, 0], [50, 10], [100, 100], [0, 100]]},
     ('path.area', 'not convex at vertex 3')),
    ({'area': [[0, 0], [100, 0]]}, ('path.area', 'at least three vertices')),
    ({'area': [[0, 0], [50, 0], [100, 0]]}, ('path.area', 'on one line')),
    ({'area': [[0, 0], [100, 100], [100, 0], [0, 100]]}, ('path.area', 'not convex')),
    ({'first_direction': 'sideways'}, ('path.first_direction', 'along, against')),
    ({'area': [[0, 0], [10, 0], [10, 60], [0, 60]], 'extend_lines': False, 'spacing': 20.0,
      'turn_radius': 5.0}, ('path.area: line 2 is 10 m long', 'or set extend_lines: true')),
], ids=lambda v: str(v)[:40])
def test_bad_surveys_are_refused_in_one_line(data, needles):
    refused({'kind': 'survey', 'area': [[0, 0], [200, 0], [200, 100], [0, 100]],
             'spacing': 40.0, **data}, *needles)


def test_convexity_of_both_windings():
    square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    assert convexity_error(square) == '' and convexity_error(square[::-1]) == ''


@pytest.mark.parametrize('path', [
    Waypoints(points=(0.0, 0.0, 60.0, 0.0, 60.0, 40.0, 10.0, 80.0), speed=0.5, turn_radius=6.0),
    # A 150 deg turn flown over: two turns back to back, then the stop.
    Waypoints(points=(0.0, 0.0, 60.0, 0.0, 60.0 - 60.0 * math.cos(math.radians(30.0)),
                      30.0), speed=0.5, turn_radius=6.0, turn='fly_over'),
], ids=['fly_by', 'fly_over'])
def test_the_reference_and_its_feedforward_are_continuous_along_a_route(path):
    """The planner on a route: no jump in tau_ur, tau_rr where the turns begin and end."""
    planner = Planner(ShipParams(), path, 0.02, init=ReferenceInitial(equilibrium=True))
    taus = []
    for _ in range(int(path.route.end / 0.02)):
        ref = planner.reference()
        taus.append((ref.tau_u, ref.tau_r))
        planner.advance()
    taus = np.array(taus)
    steps = np.abs(np.diff(taus, axis=0)).max(axis=0)
    peaks = np.abs(taus).max(axis=0)
    # One control period changes the feedforward by a small part of its range: no jump.
    assert (steps < 0.01 * peaks + 1e-9).all(), (steps, peaks)
    assert peaks[1] > 0.1  # the turns do ask for a yaw moment


@pytest.mark.parametrize('degrees', [0.01, 0.2, 2.0, 20.0, 45.0, 90.0, 135.0, 175.0])
def test_every_turn_keeps_the_curvature_and_its_slope_bounded(degrees):
    """Small course changes are spread over a 45 deg turn's length: no spike in kappa_s."""
    radius = 10.0
    turn = Turn(math.radians(degrees), radius)
    sigmas = np.linspace(0.0, turn.length, 2001)
    kappa, slope = np.array([turn.curvature(s) for s in sigmas]).T
    assert np.abs(kappa).max() <= 1.0 / radius + 1e-12
    assert np.abs(slope).max() <= 2.0 / radius ** 2 + 1e-12
    assert turn.length >= math.pi / 2 * radius - 1e-12
    if degrees >= 45.0:  # the turns that reach the smallest radius
        assert abs(np.abs(kappa).max() - 1.0 / radius) < 1e-6


def test_a_nearly_straight_route_asks_for_no_more_yaw_moment_than_a_right_angle():
    def peak_tau_r(end):
        path = Waypoints(points=(0.0, 0.0, 40.0, 0.0) + end, speed=1.0, turn_radius=10.0)
        planner = Planner(ShipParams(), path, 0.02, init=ReferenceInitial(equilibrium=True))
        peak = 0.0
        for _ in range(int(path.route.duration / 0.02)):
            peak = max(peak, abs(planner.reference().tau_r))
            planner.advance()
        return peak
    square = peak_tau_r((40.0, 40.0))
    for degrees in (0.2, 2.0):
        a = math.radians(degrees)
        assert peak_tau_r((40.0 + 40.0 * math.cos(a), 40.0 * math.sin(a))) < square


def test_survey_turns_are_right_angles_and_lines_straight_across_any_convex_area():
    area = [(0.0, 0.0), (100.0, 0.0), (25.0, 75.0)]
    survey = Survey(area=tuple(c for p in area for c in p), spacing=20.0, turn_radius=5.0,
                    start_side='left')
    route = survey.route
    for k in range(1, len(route.points) - 1):
        d = math.remainder(route.leg_headings[k] - route.leg_headings[k - 1], 2 * math.pi)
        assert abs(abs(d) - math.pi / 2) < 1e-9, (k, math.degrees(d))
    # Inside the area the path is on a line: its y is one of the lines' and its course 0 or pi.
    lines = sorted({round(y, 9) for _, y in route.points})
    inside = 0
    for t in np.linspace(0.0, route.duration, 4001):
        d = route.derivatives(t)
        x, y = d[0], d[4]
        if _inside(area, x, y):
            inside += 1
            assert min(abs(y - w) for w in lines) < 1e-9, (t, x, y)
            assert abs(d[5]) < 1e-12
    assert inside > 1500


def _inside(polygon, x, y):
    sign = None
    for (ax, ay), (bx, by) in zip(polygon, polygon[1:] + polygon[:1]):
        cross = (bx - ax) * (y - ay) - (by - ay) * (x - ax)
        if sign is None:
            sign = cross > 0
        elif (cross > 0) != sign:
            return False
    return True


def test_survey_refusals_name_lines_not_internal_waypoints():
    msg = refused({'kind': 'survey', 'area': [[0, 0], [10, 0], [10, 60], [0, 60]],
                   'spacing': 20.0, 'extend_lines': False, 'turn_radius': 5.0})
    assert 'line 2 is 10 m long' in msg and 'at the start of line 2' in msg, msg
    assert 'waypoint' not in msg and 'make turn_radius at most 2.72 m' in msg, msg


def test_the_feedforward_rate_is_checked_against_the_rate_limits():
    from ship_core.limits import ActuatorLimits
    from ship_planner.planner import check_limits
    path = Waypoints(points=(0.0, 0.0, 60.0, 0.0, 60.0, 60.0), speed=1.0, turn_radius=5.0)

    def check(limits):
        planner = Planner(ShipParams(), path, 0.02, init=ReferenceInitial(equilibrium=True))
        check_limits(planner, int(100 / 0.02), limits)
    check(ActuatorLimits(tau_r_rate_max=10.0))
    with pytest.raises(ConfigError) as exc:
        check(ActuatorLimits(tau_r_rate_max=0.01))
    assert 'feedforward tau_r rate reaches' in str(exc.value)
    assert 'in the turn at waypoint 2, beyond limits.tau_r_rate_max = 0.01 N m/s' in \
        str(exc.value)


def test_a_routes_datum_is_the_odom_origin_of_the_commands():
    from ship_sil.run.commands import datum_of
    from ship_sil.scenario import BUILTIN, scenario_from_dict
    local = scenario_from_dict({'base': 'paper', 'duration': 100, 'path': {
        'kind': 'waypoints', 'points': [[0, 0], [50, 0]], 'datum_lat': -33.9,
        'datum_lon': 18.4}})
    assert datum_of(local) == (-33.9, 18.4)
    assert datum_of(BUILTIN['paper']) == DEFAULT_DATUM


@pytest.mark.parametrize('datum', [DEFAULT_DATUM, (-22.9, -43.2), (78.2, 15.6), (0.0, 179.99)])
def test_the_local_frame_against_geodesics(datum):
    """Distances in the tangent plane against GeographicLib's geodesics on WGS84."""
    from geographiclib.geodesic import Geodesic
    frame = LocalFrame(*datum)
    g = Geodesic.WGS84
    for reach, tolerance in ((1e3, 1e-4), (5e3, 1e-3), (10e3, 5e-3)):
        for azimuth in (0.0, 45.0, 90.0, 200.0):
            p = g.Direct(datum[0], datum[1], azimuth, reach)
            x, y = frame.to_local(p['lat2'], p['lon2'])
            assert abs(math.hypot(x, y) - reach) < tolerance, (reach, azimuth)
            # Its direction: azimuth clockwise from north is the ENU angle from +y.
            assert abs(math.remainder(math.atan2(x, y) - math.radians(azimuth), 2 * math.pi)) \
                < 1e-6
            back = frame.to_geodetic(x, y)
            assert abs(back[0] - p['lat2']) < 1e-10 and abs(back[1] - p['lon2']) < 1e-10


def test_a_turn_too_short_for_the_control_period_is_refused_with_a_radius_that_fits():
    from ship_sil.scenario import scenario_from_dict
    base = {'base': 'paper', 'duration': 60}
    route = {'kind': 'waypoints', 'points': [[0, 0], [5.00731, 0], [5.00731, 1000]],
             'speed': 1.0, 'turn_radius': 1e-4}
    with pytest.raises(ConfigError) as exc:
        scenario_from_dict({**base, 'path': route})
    msg = str(exc.value)
    assert msg.startswith('path: the turn at waypoint 2 lasts 0.000314 s, less than 10 control '
                          'periods (0.2 s)'), msg
    from ship_planner.planner import check_turns
    radius = float(msg.split('turn_radius at least ')[1].split(' m')[0])
    check_turns(path_from_dict({**route, 'turn_radius': radius}), 0.02)  # the suggestion fits


@pytest.mark.parametrize('data,needles', [
    ({'kind': 'survey', 'area': [[0, 0], [100, 0], [100, 100]], 'spacing': 1e-300},
     ('path.spacing: 1e-300 m gives', 'more than 10000; make the spacing wider')),
    ({'kind': 'waypoints', 'points': [[0, 0], [1000, 0], [1000, 1000]], 'turn_radius': 1e306},
     ('path.turn_radius: must be > 0 and <= 1e+06 m',)),
    ({'kind': 'survey', 'area': [[0, 0], [100, 0], [100, 100]], 'spacing': 40,
      'turn_radius': 1e308}, ('path.turn_radius: must be',)),
    ({'kind': 'waypoints', 'points': [[0, 0], [10 ** 400, 0]]},
     ('path.points[1]: expected two finite numbers',)),
    ({'kind': 'waypoints', 'points': [0, 0, 10 ** 400, 0]},
     ('path.points[2]: expected a finite',)),
    ({'kind': 'waypoints', 'points': [[0, 0], [50, 0]], 'speed': 10 ** 400},
     ('path.speed: must be finite', '401 digits')),
    ({'kind': 'waypoints', 'frame': 'geodetic', 'points': [[63.438, 10.399], [-63.438, -169.601]]},
     ('path.points[1]: [-63.438, -169.601] is 12722.1 km from the datum',)),
], ids=lambda v: str(v)[:40])
def test_absurd_numbers_are_refused_in_one_line_and_quickly(data, needles):
    refused(data, *needles)


def test_a_survey_line_covers_its_whole_swath_even_at_a_vertex_between_lines():
    kite = [(-50.0, -30.0), (35.0, -30.0), (100.0, 0.0), (35.0, 30.0), (-50.0, 30.0)]
    survey = Survey(area=tuple(c for p in kite for c in p), spacing=30.0, turn_radius=8.0)
    ext = corner_distance(math.pi / 2, 8.0)
    assert max(x for x, _ in survey.route.points) == pytest.approx(100.0 + ext)
    route = survey.route
    for t in np.linspace(0.0, route.duration, 3001):  # straight wherever inside the area
        d = route.derivatives(t)
        if _inside(kite, d[0], d[4]):
            assert abs(d[5]) < 1e-12, (t, d[0], d[4])


def test_the_emulator_takes_the_routes_datum_unless_told(tmp_path):
    from ship_sil.vessel.emulator import configure, parse_args
    scenario = tmp_path / 'r.yaml'
    scenario.write_text('base: paper\nduration: 50\npath: {kind: waypoints, frame: geodetic, '
                        'datum_lat: -22.9, datum_lon: -43.2, points: [[-22.9, -43.2], '
                        '[-22.9, -43.199]]}\n')
    emulator, _, _ = configure(parse_args(['--scenario', str(scenario)]))
    assert (emulator.frame.lat0, emulator.frame.lon0) == (-22.9, -43.2)
    emulator, _, _ = configure(parse_args(['--scenario', str(scenario), '--datum=10,20']))
    assert (emulator.frame.lat0, emulator.frame.lon0) == (10.0, 20.0)
    emulator, _, _ = configure(parse_args(['--scenario', 'paper_short']))
    assert (emulator.frame.lat0, emulator.frame.lon0) == DEFAULT_DATUM
