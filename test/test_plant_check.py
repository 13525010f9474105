"""The judge of a foreign plant's stamps (ship_sil.run.plant_check), on stamps alone."""

import pytest
from ship_sil.run.plant_check import diagnose_graph, NO_CLOCK_SAMPLES, StampJudge

P = 20_000_000  # 50 Hz


def feed(judge, samples, clock=True):
    """Feed odom (and /clock) stamps in the order a plant sends them; return the first fault."""
    fault = None
    for ns in samples:
        fault = judge.take('odom', ns) or (judge.take('clock', ns) if clock else None)
        if fault:
            break
    return fault


def test_a_plant_that_keeps_the_rule_is_never_faulted():
    judge = StampJudge(P, 500)
    assert feed(judge, [k * P for k in range(500)]) is None
    assert judge.newest == {'odom': 499, 'clock': 499}


def test_a_stamp_published_twice():
    fault = feed(StampJudge(P, 500), [0, P, 2 * P, 2 * P, 3 * P])
    assert fault == ('published odometry stamped 0.04 s twice (publish each sample once, in '
                     'order)')


def test_a_stamp_that_goes_back():
    fault = feed(StampJudge(P, 500), [0, P, 2 * P, P])
    assert fault.startswith('published odometry stamped 0.02 s after that of 0.04 s')


def test_a_skipped_stamp_names_the_missing_one():
    fault = feed(StampJudge(P, 500), [0, P, 3 * P])
    assert fault == ('skipped odometry stamped 0.04 s (it published 0.06 s next; publish every '
                     'sample of the grid)')


def test_an_off_grid_stamp():
    fault = feed(StampJudge(P, 500), [0, P, 2 * P + P // 2])
    assert fault.startswith("published odometry stamped 0.05 s, off the scenario's grid of "
                            '0.02 s')


def test_a_stamp_after_the_last_sample():
    fault = feed(StampJudge(P, 3), [0, P, 2 * P, 3 * P])
    assert fault == ('published odometry stamped 0.06 s, after the last sample of the run '
                     '(0.04 s)')


def test_odometry_without_clock():
    judge = StampJudge(P, 500)
    assert feed(judge, [k * P for k in range(NO_CLOCK_SAMPLES)], clock=False) is None
    fault = judge.take('odom', NO_CLOCK_SAMPLES * P)
    assert fault == 'published odometry up to 0.5 s but never /clock (publish /clock stamped ' \
        't_k with each sample)'


def test_clock_is_judged_like_odometry_and_the_first_fault_is_kept():
    judge = StampJudge(P, 500)
    assert judge.take('odom', 0) is None
    assert judge.take('clock', P) == ('skipped /clock stamped 0 s (it published 0.02 s next; '
                                      'publish every sample of the grid)')
    assert judge.take('odom', 7 * P) == judge.fault  # kept: later stamps are not judged


def test_clock_arriving_before_its_odometry_is_fine():
    judge = StampJudge(P, 10)
    for k in range(10):  # the two topics are not ordered with each other at the reader
        assert judge.take('clock', k * P) is None
    assert feed(judge, [k * P for k in range(10)], clock=False) is None


def test_bad_arguments():
    with pytest.raises(ValueError):
        StampJudge(0, 10)
    with pytest.raises(ValueError):
        StampJudge(P, 10).take('reference', 0)


def _ep(topic, kind, node='twin_hull_plant', ns='/ship', reliability='reliable'):
    return {'topic': topic, 'kind': kind, 'node': node, 'namespace': ns,
            'reliability': reliability, 'durability': 'volatile', 'history': 'keep_all',
            'depth': 0}


SIL_SIDE = [_ep('/ship/odom', 'subscription', 'recorder'),
            _ep('/clock', 'subscription', 'planner'),
            _ep('/ship/cmd_wrench', 'publisher', 'controller')]


def test_a_plant_with_every_endpoint_shows_nothing_wrong():
    snap = {'endpoints': SIL_SIDE + [_ep('/ship/odom', 'publisher'), _ep('/clock', 'publisher'),
                                     _ep('/ship/cmd_wrench', 'subscription')]}
    assert diagnose_graph(snap, '/ship') == []
    assert diagnose_graph(None, '/ship') == []  # no snapshot yet: nothing said


def test_a_plant_without_a_clock_publisher_is_told_so():
    snap = {'endpoints': SIL_SIDE + [_ep('/ship/odom', 'publisher'),
                                     _ep('/ship/cmd_wrench', 'subscription')]}
    assert diagnose_graph(snap, '/ship') == [
        'no node publishes /clock: a lockstep plant publishes it (docs/plant_interface.md)']


def test_a_plant_in_another_namespace_and_a_best_effort_writer_are_named():
    snap = {'endpoints': SIL_SIDE + [
        _ep('/odom', 'publisher', ns='/'), _ep('/cmd_wrench', 'subscription', ns='/'),
        _ep('/clock', 'publisher', ns='/', reliability='best_effort')]}
    said = diagnose_graph(snap, '/ship')
    assert said[0] == ('no node publishes /ship/odom (/twin_hull_plant on /odom instead: start '
                       "the plant in the run's namespace, -r __ns:={namespace})")
    assert said[1].startswith('/twin_hull_plant: its publisher on /clock is BEST_EFFORT')
    assert said[2].startswith('no node subscribes /ship/cmd_wrench (/twin_hull_plant on '
                              '/cmd_wrench instead')
