"""The robust law's estimator on controller/estimate (ship_interfaces/ControllerEstimate).

Real processes over real DDS (run_sil.py, one process per node, lockstep), the bag read back
with mcap and mcap_ros2 (not with the project's code): one estimate per command, stamped like
it, whose current estimate converges to the true current across the hull while the surge
force estimate explains the rest; the same estimator state as the
law's own when it is given the recorded odometry and references; none with the paper law;
the same payloads in one process.
"""

import math

from mcap.reader import make_reader
import pytest
from sil_helpers import published_counts, read_mcap, run_sil

pytestmark = pytest.mark.ros

CROSS_CURRENT = '''base: paper
name: cross_current
duration: 30
controller: {law: robust}
disturbance: {current: {speed: 0.1, direction: 1.5708}}
'''
STEPS = 1500  # 30 s at 50 Hz
ESTIMATE = '/ship/controller/estimate'
COMMAND = '/ship/cmd_wrench'


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def channels(bag) -> set:
    """Return the topics of every channel of a bag, those without a message too."""
    (f,) = list(bag.glob('*.mcap'))
    with open(f, 'rb') as fh:
        return {ch.topic for ch in make_reader(fh).get_summary().channels.values()}


@pytest.fixture(scope='module')
def robust_run(tmp_path_factory):
    """Return (scenario file, bag, messages) of the 30 s cross-current run, process per node."""
    tmp = tmp_path_factory.mktemp('estimate')
    spec = tmp / 'cross_current.yaml'
    spec.write_text(CROSS_CURRENT)
    bag = tmp / 'estimate_robust'
    run_sil('--scenario', spec, '--out', bag)
    return spec, bag, read_mcap(bag)


def test_every_command_has_its_estimate_and_the_current_converges(robust_run):
    _, bag, msgs = robust_run
    est = sorted(msgs[ESTIMATE], key=lambda m: m[0])
    cmd = sorted(msgs[COMMAND], key=lambda m: m[0])
    diag = {stamp_ns(m): m.step for _, m, _ in msgs['/ship/controller/diagnostics']}
    assert len(est) == len(cmd) == STEPS
    # One estimate per command, stamped like it (and logged at that stamp).
    assert [stamp_ns(m) for _, m, _ in est] == [stamp_ns(m) for _, m, _ in cmd]
    assert [t for t, _, _ in est] == [stamp_ns(m) for _, m, _ in est]
    assert all(m.header.frame_id == 'odom' for _, m, _ in est)
    assert [m.step for _, m, _ in est] == [diag[stamp_ns(m)] for _, m, _ in est]
    assert published_counts(bag)[ESTIMATE] == STEPS
    # The current estimate starts at zero and converges to the true current (0.1 m/s
    # towards +y) across the hull, within 0.01 m/s over the last 5 s; along the hull (here
    # mostly along the current: the path runs north at first) the current is a surge force
    # until the hull turns, and the surge force estimate explains it: -d11 times the
    # estimate's error along the hull, within 0.1 N.
    true = (0.1 * math.cos(1.5708), 0.1 * math.sin(1.5708))

    def error(m):
        return math.hypot(m.current_x - true[0], m.current_y - true[1])

    def along_across(m):
        ex, ey = m.current_x - true[0], m.current_y - true[1]
        c, s = math.cos(m.filter_yaw), math.sin(m.filter_yaw)
        return c * ex + s * ey, -s * ex + c * ey

    assert error(est[0][1]) > 0.05
    assert max(abs(along_across(m)[1]) for _, m, _ in est[-250:]) < 0.01
    d11 = 70.0  # the paper's model
    assert max(abs(m.bias_u + d11 * along_across(m)[0]) for _, m, _ in est[-250:]) < 0.1
    last = est[-1][1]
    fields = ('bias_u', 'bias_v', 'bias_r', 'integral_x', 'integral_y', 'course_offset',
              'sideslip_offset', 'crab_yaw', 'crab_u', 'crab_v', 'crab_r', 'crab_du',
              'crab_dv', 'crab_r_ff', 'water_x', 'water_y', 'course_offset_rate',
              'sideslip_offset_rate', 'course_pull', 'filter_x', 'filter_y', 'filter_yaw',
              'filter_u', 'filter_v', 'filter_r')
    assert all(math.isfinite(getattr(last, f)) for f in fields)
    assert not any(m.integrating for _, m, _ in est)  # k_i is 0 by default


def test_the_estimate_is_the_laws_own_state(robust_run):
    # The same law, given the recorded odometry and references, keeps the same estimator
    # state and crab reference as the recorded messages say, field for field.
    from ship_controller.laws import make_law
    from ship_controller.robust import CrabReference, EstimatorState
    from ship_ros_common.conversions import OdometryCdr
    from ship_ros_common.reference_messages import ReferenceCdr
    from ship_sil.scenario import load_scenario
    spec, _, msgs = robust_run
    s = load_scenario(str(spec))
    law = make_law(s.controller, s.model, s.gains, s.limits, s.period)
    refs = dict(ReferenceCdr.decode(raw)[::2] for _, _, raw in msgs['/ship/reference'])
    est = {stamp_ns(m): m for _, m, _ in msgs[ESTIMATE]}
    crab_names = {'psi': 'crab_yaw', 'u': 'crab_u', 'v': 'crab_v', 'r': 'crab_r',
                  'du': 'crab_du', 'dv': 'crab_dv', 'wx': 'water_x', 'wy': 'water_y',
                  'course_offset_d': 'course_offset_rate',
                  'sideslip_offset_d': 'sideslip_offset_rate', 'r_ff': 'crab_r_ff',
                  'course_pull': 'course_pull', 'sector': 'sector'}
    assert set(crab_names) == set(CrabReference._fields)
    checked = 0
    for _, _, raw in sorted(msgs['/ship/odom'], key=lambda m: m[0]):
        ns, state = OdometryCdr.decode(raw)
        law.compute(*state, refs[ns])
        m = est[ns]
        for name in EstimatorState._fields:
            assert getattr(m, name) == getattr(law.estimate, name), (ns, name)
        for name, field in crab_names.items():
            assert getattr(m, field) == getattr(law.crab, name), (ns, name)
        checked += 1
    assert checked == STEPS


def test_a_paper_run_has_no_estimate_topic(tmp_path):
    run_sil('--duration', 5, '--out', tmp_path / 'estimate_paper')
    assert ESTIMATE not in channels(tmp_path / 'estimate_paper')
    counts = published_counts(tmp_path / 'estimate_paper')
    assert counts[COMMAND] == 250 and ESTIMATE not in counts


def test_in_process_gives_the_estimates_of_the_process_per_node_run(robust_run, tmp_path):
    # Between processes Fast DDS pads a payload to 4 bytes with zeros; within a process the
    # recorder gets the payload as it was serialized. Otherwise byte for byte the same.
    spec, _, msgs = robust_run
    proc = run_sil('--scenario', spec, '--in-process', '--out', tmp_path / 'estimate_one')
    assert 'lockstep, in one process' in proc.stdout
    one = read_mcap(tmp_path / 'estimate_one')
    mine = sorted((t, raw) for t, _, raw in one[ESTIMATE])
    theirs = sorted((t, raw) for t, _, raw in msgs[ESTIMATE])
    assert len(mine) == STEPS
    assert [t for t, _ in mine] == [t for t, _ in theirs]
    for (t, a), (_, b) in zip(mine, theirs):
        assert a == b or (len(b) % 4 == 0 and len(b) - len(a) in (1, 2, 3)
                          and b == a + bytes(len(b) - len(a))), (t, a, b)
