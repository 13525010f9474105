"""Pairing odometry with references, and the watchdog (pure core, no ROS)."""

import random
import re

from conftest import ROOT
from ship_controller.pairing import (LAW_FAILED, LockstepPairing, MAX_WAITING, OK,
                                     RealtimePairing, REFUSED_ODOMETRY, STALE_ODOMETRY,
                                     STALE_REFERENCE, STALE_WHAT, Watchdog, ZeroCommand)

MS = 1_000_000  # [ns]
STALE = 500 * MS  # the node's default stale_timeout, 0.5 s


def state(k):
    return ('state', k)


def ref(k):
    return ('ref', k)


def test_statuses_are_those_of_controller_diagnostics():
    text = (ROOT / 'ship_interfaces' / 'msg' / 'ControllerDiagnostics.msg').read_text()
    msg = {m[1]: int(m[2]) for m in re.finditer(r'^uint8 STATUS_(\w+)=(\d+)', text, re.M)}
    assert msg == {'OK': OK, 'STALE_ODOMETRY': STALE_ODOMETRY,
                   'STALE_REFERENCE': STALE_REFERENCE, 'REFUSED_ODOMETRY': REFUSED_ODOMETRY,
                   'LAW_FAILED': LAW_FAILED}
    assert STALE_WHAT == {STALE_ODOMETRY: 'odometry', STALE_REFERENCE: 'reference'}


# ---- Lockstep ---------------------------------------------------------------------------


def test_lockstep_pairs_odometry_that_arrives_first():
    p = LockstepPairing()
    assert p.odometry(20 * MS, state(1)) is None
    assert p.reference(0, 0, ref(0)) is None  # another stamp: waits for its own odometry
    assert p.reference(20 * MS, 1, ref(1)) == (state(1), 1, ref(1))
    assert p.states == {} and list(p.refs) == [0] and p.commands == 1


def test_lockstep_pairs_reference_that_arrives_first():
    p = LockstepPairing()
    assert p.reference(20 * MS, 1, ref(1)) is None
    assert p.odometry(0, state(0)) is None  # another stamp: waits for its own reference
    assert p.odometry(20 * MS, state(1)) == (state(1), 1, ref(1))
    assert p.refs == {} and list(p.states) == [0] and p.commands == 1


def test_lockstep_pairs_interleaved_arrivals_by_stamp_only():
    rng = random.Random(3)
    events = [('odom', k) for k in range(200)] + [('ref', k) for k in range(200)]
    rng.shuffle(events)
    p = LockstepPairing()
    pairs = []
    for kind, k in events:
        if kind == 'odom':
            out = p.odometry(k * 20 * MS, state(k))
        else:
            out = p.reference(k * 20 * MS, k, ref(k))
        if out is not None:
            pairs.append(out)
    assert sorted(pairs) == [(state(k), k, ref(k)) for k in range(200)]
    assert p.refs == {} and p.states == {} and p.commands == 200


def test_lockstep_keeps_the_reference_of_a_late_odometry_while_few_wait():
    p = LockstepPairing()
    for k in range(MAX_WAITING + 1):
        p.reference(k, k, ref(k))
    assert p.odometry(1, state(1)) == (state(1), 1, ref(1))  # MAX_WAITING still wait
    assert p.odometry(0, state(0)) == (state(0), 0, ref(0))  # late, but paired


def test_lockstep_drops_the_reference_of_a_lost_odometry_once_more_than_1000_wait():
    p = LockstepPairing()
    for k in range(MAX_WAITING + 2):  # the odometry of stamp 0 is lost
        p.reference(k, k, ref(k))
    assert p.odometry(1, state(1)) == (state(1), 1, ref(1))  # MAX_WAITING + 1 wait: drop
    assert 0 not in p.refs and len(p.refs) == MAX_WAITING
    assert p.odometry(0, state(0)) is None  # its reference is gone
    assert p.odometry(2, state(2)) == (state(2), 2, ref(2))  # newer ones are kept


def test_lockstep_drops_lost_references_also_when_a_reference_completes_the_pair():
    p = LockstepPairing()
    for k in range(MAX_WAITING + 1):  # none of their odometry comes
        p.reference(k, k, ref(k))
    assert p.odometry(5000, state(9)) is None
    assert p.reference(5000, 9, ref(9)) == (state(9), 9, ref(9))
    assert p.refs == {}


def test_lockstep_is_done_with_the_last_step_only():
    p = LockstepPairing(last_step=2)
    for k in range(3):
        assert not p.done
        p.reference(k, k, ref(k))
        p.odometry(k, state(k))
    assert p.done
    assert not LockstepPairing(None).done


# ---- Realtime and external -------------------------------------------------------------


def test_realtime_pairs_the_newest_reference_not_later_than_the_odometry():
    p = RealtimePairing(STALE)
    for k in range(4):
        assert p.reference(k * 20 * MS, k, ref(k)) is None
    assert p.odometry(45 * MS, state(0), 0) == (state(0), 2, ref(2))
    assert p.odometry(60 * MS, state(1), 0) == (state(1), 3, ref(3))  # stamp equal: paired
    assert p.odometry(61 * MS, state(2), 0) == (state(2), 3, ref(3))  # still the newest
    assert p.commands == 3 and p.counts == {'no_reference': 0, 'reference_out_of_order': 0}


def test_realtime_refuses_a_reference_older_than_stale_timeout():
    p = RealtimePairing(STALE)
    p.reference(0, 0, ref(0))
    assert p.odometry(STALE, state(0), 0) == (state(0), 0, ref(0))  # exactly stale_timeout
    assert p.odometry(STALE + 1, state(1), 0) is None
    assert p.counts['no_reference'] == 1 and p.commands == 1


def test_realtime_refuses_odometry_older_than_every_reference():
    p = RealtimePairing(STALE)
    p.reference(100 * MS, 5, ref(5))
    assert p.odometry(99 * MS, state(0), 0) is None
    assert p.counts['no_reference'] == 1


def test_realtime_drops_and_counts_references_out_of_order():
    p = RealtimePairing(STALE)
    p.reference(0, 0, ref(0))
    p.reference(40 * MS, 2, ref(2))
    assert p.reference(20 * MS, 1, ref(1)) is None  # older than the newest held
    assert p.reference(40 * MS, 9, ref(9)) is None  # same stamp as the newest
    assert p.counts['reference_out_of_order'] == 2
    assert p.odometry(30 * MS, state(0), 0) == (state(0), 0, ref(0))  # not the dropped one
    assert p.odometry(40 * MS, state(1), 0) == (state(1), 2, ref(2))


def test_realtime_does_not_count_odometry_before_any_reference():
    p = RealtimePairing(STALE)
    for k in range(5):
        assert p.odometry(k * 20 * MS, state(k), 0) is None
    assert p.counts['no_reference'] == 0
    p.reference(200 * MS, 10, ref(10))
    assert p.odometry(180 * MS, state(9), 0) is None  # a reference exists: counted
    assert p.counts['no_reference'] == 1


def test_realtime_records_odometry_arrival_and_is_done_with_the_last_step():
    p = RealtimePairing(STALE, last_step=1)
    p.reference(0, 0, ref(0))
    p.odometry(0, state(0), 7 * MS)
    assert p.odom_arrival == 7 * MS and not p.done
    p.odometry(-5, state(1), 9 * MS)  # no command, but it arrived
    assert p.odom_arrival == 9 * MS
    p.reference(20 * MS, 1, ref(1))
    p.odometry(20 * MS, state(2), 10 * MS)
    assert p.done


# ---- Watchdog ---------------------------------------------------------------------------


def commanded(now_ns=0, step=0):
    """Return a realtime pairing that has made one command at now_ns, and its watchdog."""
    p = RealtimePairing(STALE)
    w = Watchdog(p, STALE)
    p.reference(now_ns, step, ref(step))
    assert p.odometry(now_ns, state(step), now_ns) is not None
    assert w.command() is None  # nothing to resume
    return p, w


def test_watchdog_is_not_armed_before_the_first_command():
    p = RealtimePairing(STALE)
    w = Watchdog(p, STALE)
    assert w.tick(10 * STALE) is None  # nothing at all
    p.reference(0, 0, ref(0))
    p.odometry(-1, state(0), 0)  # answered by nothing
    assert w.tick(10 * STALE) is None
    p.odometry(0, state(0), 0)
    assert w.tick(10 * STALE) is not None
    assert w.zero_commands == 1


def test_watchdog_reports_stale_odometry():
    p, w = commanded()
    assert w.tick(STALE) is None  # exactly stale_timeout: not yet
    zero = w.tick(STALE + 1)
    assert zero == ZeroCommand(STALE_ODOMETRY, 0, STALE + 1, True)
    assert w.counts == {'stale_odometry': 1, 'stale_reference': 0}


def test_watchdog_reports_stale_reference_while_odometry_is_fresh():
    p, w = commanded(step=3)
    now = 2 * STALE
    p.odometry(now, state(1), now)  # fresh odometry, only an old reference: no command
    zero = w.tick(now)
    assert zero == ZeroCommand(STALE_REFERENCE, 3, 2 * STALE, True)
    assert w.counts == {'stale_odometry': 0, 'stale_reference': 1}


def test_watchdog_prefers_stale_odometry_when_both_are_stale():
    p, w = commanded()
    assert w.tick(10 * STALE).status == STALE_ODOMETRY


def test_watchdog_is_quiet_while_both_are_fresh_and_once_done():
    p = RealtimePairing(STALE, last_step=1)
    w = Watchdog(p, STALE)
    p.reference(0, 0, ref(0))
    p.odometry(0, state(0), 0)
    p.reference(100 * MS, 1, ref(1))
    assert w.tick(STALE + 1) is not None  # odometry is stale
    p.odometry(100 * MS, state(1), 100 * MS)  # the last step
    assert w.tick(100 * MS + STALE) is None  # both fresh
    assert p.done
    assert w.tick(10 * STALE) is None and w.zero_commands == 1


def test_watchdog_reports_each_change_of_status_once():
    p, w = commanded()
    changes = [w.tick(STALE + 1 + k * 20 * MS).changed for k in range(5)]
    assert changes == [True, False, False, False, False]
    now = STALE + 200 * MS
    p.odometry(now, state(1), now)  # odometry back, the reference still old
    zero = w.tick(now)
    assert zero.status == STALE_REFERENCE and zero.changed
    assert not w.tick(now + 20 * MS).changed
    assert w.counts == {'stale_odometry': 1, 'stale_reference': 1}
    assert w.zero_commands == 7
    assert w.command() == 2  # the resume counts the zero commands since the last change


def test_watchdog_reports_resume_with_the_number_of_zero_commands():
    p, w = commanded()
    for k in range(4):
        w.tick(STALE + 1 + k * 20 * MS)
    now = 2 * STALE
    p.reference(now, 1, ref(1))
    assert p.odometry(now, state(1), now) is not None
    assert w.command() == 4
    assert w.command() is None  # once
    assert w.tick(now + 20 * MS) is None  # fresh again
    zero = w.tick(now + STALE + 1)
    assert zero.changed and w.counts['stale_odometry'] == 2  # a new outage is a new change


def test_watchdog_status_holds_until_the_law_commands_again():
    p, w = commanded()
    assert w.tick(STALE + 1).changed
    now = 2 * STALE
    p.reference(now - 1, 1, ref(1))  # fresh data, but no odometry of it paired yet
    assert p.odometry(now - 2, state(2), now) is None  # (too old for its reference)
    assert w.tick(now) is None
    assert w.tick(now + STALE + 1) == ZeroCommand(STALE_ODOMETRY, 1, STALE + 1, False)
    assert w.counts['stale_odometry'] == 1
    assert w.command() == 2  # both zero commands since the change
