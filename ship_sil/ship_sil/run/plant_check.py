"""Judge the stamps of a lockstep plant of another project (docs/plant_interface.md).

A plant started with ``run_sil.py --plant CMD --plant-clock sim`` must publish sample k of
``odom`` and ``/clock`` stamped t_k = k * period (integer nanoseconds), each once, k = 0, 1,
... in order. :class:`StampJudge` is fed the stamps the recorder takes from both topics and
says, in one line, the first rule the plant broke: a stamp published twice (or going back),
a stamp skipped, a stamp off the scenario's grid, odometry without any /clock. Pure: no
ROS; the recorder converts its messages and run_sil.py ends the run on the first fault.

:func:`diagnose_graph` says what a snapshot of the ROS graph shows wrong with such a plant's
endpoints (no publisher of odom or /clock, no subscription of cmd_wrench, BEST_EFFORT, in
another namespace): what run_sil.py says when a run with a foreign plant does not start.
"""

from ship_sil.run.controller_check import full_name, SIL_NODES

#: What the plant must have, per topic (relative to the run's namespace, or absolute).
PLANT_NEEDED = (('odom', 'publisher'), ('/clock', 'publisher'), ('cmd_wrench', 'subscription'))

#: Odometry samples a plant may publish before its first /clock counts as never publishing
#: it. Half the planner's lookahead (50 samples): the reference then still runs ahead, so
#: the loop has not stalled yet, and a /clock sent right after its odometry cannot be 25
#: round trips of the loop late.
NO_CLOCK_SAMPLES = 25


class StampJudge:
    """The first fault of a plant's odometry and /clock stamps (None while it keeps the rule).

    period_ns: the scenario's control period [ns]; steps: its number of samples (a stamp
    at or beyond steps * period is a stamp after the end).
    """

    def __init__(self, period_ns: int, steps: int):
        if period_ns <= 0 or steps <= 0:
            raise ValueError(f'period_ns and steps must be positive, got {period_ns}, {steps}')
        self.period = period_ns
        self.steps = steps
        self.newest = {'odom': None, 'clock': None}  # topic -> newest sample index taken
        self.fault = None

    def _seconds(self, ns: int) -> str:
        return f'{ns * 1e-9:.9g} s'

    def take(self, topic: str, ns: int) -> str:
        """Take a stamp [ns] of topic ('odom' or 'clock'); return the first fault or None.

        Once a fault is found it is kept: later stamps are not judged.
        """
        if self.fault is not None:
            return self.fault
        if topic not in self.newest:
            raise ValueError(f"topic must be 'odom' or 'clock', got {topic!r}")
        name = 'odometry' if topic == 'odom' else '/clock'
        k, rest = divmod(ns, self.period)
        newest = self.newest[topic]
        expected = 0 if newest is None else newest + 1
        if rest or ns < 0:
            self.fault = (f"published {name} stamped {self._seconds(ns)}, off the scenario's "
                          f'grid of {self._seconds(self.period)} (stamp sample k with k * period '
                          f'in integer nanoseconds)')
        elif newest is not None and k <= newest:
            what = 'twice' if k == newest else \
                f'after that of {self._seconds(newest * self.period)}'
            self.fault = (f'published {name} stamped {self._seconds(ns)} {what} (publish each '
                          f'sample once, in order)')
        elif k >= self.steps:
            self.fault = (f'published {name} stamped {self._seconds(ns)}, after the last sample '
                          f'of the run ({self._seconds((self.steps - 1) * self.period)})')
        elif k != expected:
            self.fault = (f'skipped {name} stamped {self._seconds(expected * self.period)} (it '
                          f'published {self._seconds(ns)} next; publish every sample of the grid)')
        else:
            self.newest[topic] = k
            if topic == 'odom' and self.newest['clock'] is None and k >= NO_CLOCK_SAMPLES:
                self.fault = (f'published odometry up to {self._seconds(ns)} but never /clock '
                              f'(publish /clock stamped t_k with each sample)')
        return self.fault


def diagnose_graph(snapshot: dict, namespace: str) -> list:
    """Return what a graph snapshot shows wrong with a foreign plant, one line each ([]: none).

    snapshot: that of :mod:`ship_sil.tools.graph_probe` (see ship_sil.run.controller_check).
    The plant's endpoints are those of the nodes that are not the SIL's planner, recorder
    and probe (the SIL's own plant does not run with a foreign one).
    """
    if not snapshot:
        return []
    own = {full_name(namespace, n) for n in SIL_NODES if n != 'plant'} | {'/' + SIL_NODES[-1]}
    ours = [e for e in snapshot.get('endpoints', [])
            if full_name(e['namespace'], e['node']) not in own]
    problems = []
    for topic, kind in PLANT_NEEDED:
        full = topic if topic.startswith('/') else full_name(namespace, topic)
        found = [e for e in ours if e['topic'] == full and e['kind'] == kind]
        verb = 'publishes' if kind == 'publisher' else 'subscribes'
        if not found:
            name = topic.lstrip('/')
            elsewhere = sorted({(full_name(e['namespace'], e['node']), e['topic']) for e in ours
                                if e['kind'] == kind and e['topic'].rsplit('/', 1)[-1] == name})
            if elsewhere:
                where = ', '.join(f'{who} on {t}' for who, t in elsewhere)
                problems.append(f'no node {verb} {full} ({where} instead: start the plant in '
                                f"the run's namespace, -r __ns:={{namespace}})")
            else:
                problems.append(f'no node {verb} {full}: a lockstep plant '
                                f'{verb} it (docs/plant_interface.md)')
            continue
        for e in found:
            if e['reliability'] == 'best_effort':
                problems.append(f'{full_name(e["namespace"], e["node"])}: its {kind} on {full} '
                                f'is BEST_EFFORT, which the RELIABLE endpoints of the SIL '
                                f'never match; make it RELIABLE')
    return problems
