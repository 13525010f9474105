"""Judge the stamps of a lockstep plant of another project (docs/plant_interface.md).

A plant started with ``run_sil.py --plant CMD --plant-clock sim`` must publish sample k of
``odom`` and ``/clock`` stamped t_k = k * period (integer nanoseconds), each once, k = 0, 1,
... in order. :class:`StampJudge` is fed the stamps the recorder takes from both topics and
says, in one line, the first rule the plant broke: a stamp published twice (or going back),
a stamp skipped, a stamp off the scenario's grid, odometry without any /clock. Pure: no
ROS; the recorder converts its messages and run_sil.py ends the run on the first fault.
"""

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
