"""The end condition of run_sil.py --until (ship_sil.run.end_condition), and its refusals.

* the condition alone: parsed from TOPIC:KEY=VALUE[,VALUE...], met by the first message whose
  status has one of the values, due the grace later in sim time, or on the steady clock
  without /clock;
* run_sil.py's options: a bad --until or --until-grace, or one on a topic the run does not
  record as a DiagnosticArray, is one line (a UsageError) before anything starts.
"""

import pytest

from ship_sil.run.end_condition import EndCondition, parse_until, Until

S = 1_000_000_000  # ns


def test_the_condition_is_parsed_and_said_back():
    u = parse_until('trial/phase:phase=done,aborted')
    assert u == Until('trial/phase', 'phase', ('done', 'aborted'))
    assert str(u) == 'trial/phase:phase=done,aborted'
    assert parse_until('/ship/plant/status:level= 2 ').values == ('2',)


@pytest.mark.parametrize('text, said', [
    ('trial/phase', 'expected TOPIC:KEY=VALUE'),
    ('trial/phase:phase', 'expected TOPIC:KEY=VALUE'),
    ('trial/phase:=done', 'expected TOPIC:KEY=VALUE'),
    ('trial/phase:phase=', 'expected TOPIC:KEY=VALUE'),
    ('trial/phase:phase=done,', 'expected TOPIC:KEY=VALUE'),
    ('trial phase:phase=done', 'is not a ROS topic name'),
    ('trial//phase:phase=done', 'is not a ROS topic name'),
    (':phase=done', 'is not a ROS topic name'),
])
def test_a_bad_condition_is_named_in_one_line(text, said):
    with pytest.raises(ValueError) as exc:
        parse_until(text)
    assert said in str(exc.value) and '\n' not in str(exc.value)


def test_the_first_matching_message_meets_it_and_the_run_ends_the_grace_later():
    end = EndCondition(parse_until('trial/phase:phase=done,aborted'), grace=2.0)
    assert not end.due(100 * S, 0.0) and end.report() == {}
    # a phase that is not the end, and a status without the key, meet nothing
    assert not end.take(10 * S, [{'phase': 'zig', 'manoeuvre': '1'}, {'other': 'x'}], 1.0)
    assert not end.met and not end.due(20 * S, 2.0)
    assert end.take(64 * S, [{'manoeuvre': '-1', 'phase': 'done'}], 3.0)
    assert end.report() == {'t': 64.0, 'said': 'trial/phase: phase=done'}
    assert not end.due(64 * S, 3.0)
    assert not end.due(66 * S - 1, 100.0)  # sim time rules when there is a /clock
    assert end.due(66 * S, 3.0) and end.due(70 * S, 3.0)
    # a later message that would meet it changes nothing: the first one counts
    assert not end.take(65 * S, [{'phase': 'aborted'}], 4.0)
    assert end.report()['t'] == 64.0 and end.said == 'phase=done'


def test_without_a_clock_the_grace_is_counted_on_the_steady_clock():
    end = EndCondition(parse_until('trial/phase:phase=aborted'), grace=1.5)
    assert end.take(1_700_000_000 * S, [{'phase': 'aborted'}], 50.0)
    assert not end.due(None, 51.4)
    assert end.due(None, 51.5)


def test_a_zero_grace_ends_at_the_message_and_a_bad_one_is_refused():
    end = EndCondition(parse_until('a:b=c'), grace=0.0)
    end.take(5 * S, [{'b': 'c'}], 0.0)
    assert end.due(5 * S, 0.0)
    for grace in (-1.0, float('nan'), float('inf')):
        with pytest.raises(ValueError):
            EndCondition(parse_until('a:b=c'), grace)


@pytest.mark.parametrize('args, said', [
    (['--until', 'trial/phase'], '--until: expected TOPIC:KEY=VALUE'),
    (['--until', 'trial/phase:phase=done'], '--until: trial/phase is not a recorded '
     'diagnostic_msgs/msg/DiagnosticArray topic; name one of plant/status'),
    (['--record-topic', 'trial/phase|std_msgs/msg/String', '--until', 'trial/phase:phase=done'],
     'is not a recorded diagnostic_msgs/msg/DiagnosticArray topic'),
    (['--record-topic', 'trial/phase|diagnostic_msgs/msg/DiagnosticArray', '--until',
      'trial/phase:phase=done', '--until-grace', '-1'], '--until-grace: must be a number of '
     'seconds >= 0, got -1'),
    (['--until', 'plant/status:level=2', '--no-record'], '--until: is judged on what the '
     'recorder records; drop --no-record'),
    (['--until', 'plant/status:level=2', '--in-process'], '--until: ends a run of one process '
     'per node; drop --in-process'),
])
def test_run_sil_refuses_an_until_it_cannot_judge(args, said, tmp_path):
    from ship_sil.run import cli
    with pytest.raises(cli.UsageError) as exc:
        cli.resolve(cli.parse_args([*args, '--out', str(tmp_path / 'bag')]))
    assert said in str(exc.value), str(exc.value)
    assert not (tmp_path / 'bag').exists()


def test_run_sil_takes_an_until_on_a_recorded_status_topic(tmp_path):
    from ship_sil.run import cli
    for args in (['--until', 'plant/status:level=2'],
                 ['--until', '/ship/trial/phase:phase=done', '--record-topic',
                  'trial/phase|diagnostic_msgs/msg/DiagnosticArray']):
        cli.resolve(cli.parse_args([*args, '--out', str(tmp_path / 'bag')]))
