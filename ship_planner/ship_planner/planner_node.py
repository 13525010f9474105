"""Planner node: publishes the reference state and feedforward, ahead of the loop.

Publishes ``reference`` (ship_interfaces/ReferenceState), one sample per control step, stamped
t_k = k * period. The reference does not depend on the ship, so the planner runs up to
``lookahead`` steps ahead of ``/clock``: the controller finds reference k waiting when
odometry k arrives, and the planner stays off the lockstep critical path. It stops after the
last step of ``duration``.
"""

import sys

from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from ship_interfaces.msg import ReferenceState
from ship_planner.paths import path_from_dict, PATHS, Sinusoid
from ship_planner.planner import Planner, ReferenceInitial
from ship_planner.ros_messages import reference_msg
from ship_plant.config import from_dict
from ship_plant.model import ShipParams
from ship_plant.ros_interface import (declare_record, declare_simple, finish_publishers,
                                      from_time, period_ns, QOS_DATA, QOS_LATEST, read_record,
                                      run_node, stamp_ns, TOPIC_CLOCK, TOPIC_REFERENCE,
                                      wait_for_subscribers)


class PlannerNode(Node):
    """Steps the regular-formulation planner and publishes its samples."""

    def __init__(self):
        super().__init__('planner')
        rate = declare_simple(self, 'control_rate', 50.0, 'reference rate', 'Hz', gt=0.0,
                              le=1000.0)
        duration = declare_simple(self, 'duration', 450.0, 'duration of the reference', 's',
                                  gt=0.0)
        substeps = declare_simple(self, 'substeps', 1, 'RK4 steps per control period',
                                  ge=1, le=1000)
        self.lookahead = declare_simple(self, 'lookahead', 50, 'steps published ahead of '
                                        '/clock', ge=1, le=100000)
        self.gate = declare_simple(self, 'reference_subscribers', 1, 'subscribers of '
                                   'reference to wait for before the first sample', ge=0)
        kind = declare_simple(self, 'path.kind', Sinusoid.kind, 'kind of path',
                              choices=tuple(PATHS))
        declare_record(self, 'model.', ShipParams())
        declare_record(self, 'path.', PATHS[kind]())
        declare_record(self, 'reference_initial.', ReferenceInitial())
        model = from_dict(ShipParams, read_record(self, 'model.', ShipParams()), 'model.')
        path = path_from_dict({'kind': kind, **read_record(self, 'path.', PATHS[kind]())})
        init = from_dict(ReferenceInitial, read_record(self, 'reference_initial.',
                                                       ReferenceInitial()),
                         'reference_initial.')
        self.period_ns = period_ns(rate)
        self.steps = int(round(duration * rate))
        self.planner = Planner(model, path, 1.0 / rate, substeps, init=init)
        self.pub = self.create_publisher(ReferenceState, TOPIC_REFERENCE, QOS_DATA)
        self.create_subscription(Clock, TOPIC_CLOCK, self.on_clock, QOS_LATEST)
        self.msg = ReferenceState()
        self.done = False
        self.exit_code = 0

    def start(self) -> None:
        """Wait for the run's subscribers, then publish the first lookahead window."""
        wait_for_subscribers(self, ((self.pub, self.gate),))
        self.publish_until(self.lookahead)

    def publish_until(self, k_end: int) -> None:
        """Publish every sample k < min(k_end, steps) not yet published."""
        k_end = min(k_end, self.steps)
        pl = self.planner
        while pl.k < k_end:
            self.pub.publish(reference_msg(pl.reference(), pl.k,
                                           stamp_ns(pl.k, self.period_ns), self.msg))
            pl.advance()
        self.done = pl.k >= self.steps

    def on_clock(self, msg: Clock) -> None:
        self.publish_until(from_time(msg.clock) // self.period_ns + 1 + self.lookahead)

    def finish(self) -> None:
        """Wait until the controller and recorder have every sample."""
        finish_publishers((self.pub,), timeout=60.0)
        self.get_logger().info(f'published {self.pub.topic_name}={self.planner.k}')


def main(args=None) -> int:
    """Run the planner node."""
    return run_node(PlannerNode, args)


if __name__ == '__main__':
    sys.exit(main(sys.argv))
