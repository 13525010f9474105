"""Allocator node: the boat-side thrust allocation between the controller and the thrusters.

Subscribes ``cmd_wrench`` (geometry_msgs/WrenchStamped: force.x = tau_u [N], torque.z =
tau_r [N m], the controller's command) and, for every command, publishes one setpoint per
thruster of ``thrusters.names`` and the wrench those setpoints make:

* ``thrusters/<name>/thrust`` (std_msgs/Float64, the thrust [N]; ``output: thrust``, the
  convention of VRX's thruster plugins), or ``thrusters/<name>/command`` (std_msgs/Float64
  in [-1, 1]; ``output: normalised``, for an ESC or PWM driver: the input the thrust curve
  needs over n_max ahead or |n_min| astern);
* ``thrusters/achieved_wrench`` (geometry_msgs/WrenchStamped, the command's stamp and
  frame): force.x, force.y and torque.z that the allocated thrusts make, within each
  thruster's range (``allocation.priority`` says what is kept when they saturate).

With azimuths or propellers with rudders (``thrusters.kinds``) the allocation is
ship_core.allocation.SteeredAllocator, and each azimuth and rudder also gets its angle on
``thrusters/<name>/pos`` (std_msgs/Float64 [rad], VRX's convention: the azimuth's direction
from +x towards +y, the rudder angle > 0 turning the ship to port), published before its
thrust. A rudder's force needs the water over it: the node then subscribes ``odom``
(nav_msgs/Odometry) and takes its body-frame twist (u, v, r) as the ship's velocity through
the water (no current known on the boat), and its propeller's last allocated thrust as the
thrust of the race; before the first odometry the ship is taken at rest. The angles the
allocation starts from are the node's estimate of where the azimuths and rudders point: the
last angles sent, turned at their slew rates over the time between the commands' stamps
(ship_core.allocation.slewed, the plant's own model), so that an azimuth still turning is
sent the thrust along where it points. On the way out the angles stay where they are.

The thrusters and the allocation are the vessel's (``thrusters.*``, ``allocation.*``; the
params file ``config/allocator.yaml`` has the Otter USV's), the allocation the one the SIL's
plant makes (ship_core.allocation). A command that is not finite or beyond MAX_EFFORT gets
zero thrust; on every way out (Ctrl-C, shutdown) zero thrust is sent. Imports neither the
simulator nor the SIL tooling.
"""

import math
import signal
import sys

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from ship_core.allocation import (AllocationConfig, Allocator, OUTPUTS, setpoint_values,
                                  slewed, SteeredAllocator)
from ship_core.config import ConfigError, from_dict
from ship_core.limits import plausible_command
from ship_core.thrusters import Thrusters
from ship_ros_common.conversions import command_of
from ship_ros_common.parameters import declare_record, declare_simple, read_record
from ship_ros_common.runner import run_node
from ship_ros_common.topics import QOS_DATA, TOPIC_ACHIEVED_WRENCH, TOPIC_COMMAND, TOPIC_ODOM
from ship_ros_common.usage import own_arguments
from std_msgs.msg import Float64

#: The suffix of each thruster's topic per output.
SUFFIX = {'thrust': 'thrust', 'normalised': 'command'}


class AllocatorNode(Node):
    """cmd_wrench in, one Float64 per thruster and the achieved wrench out."""

    def __init__(self):
        super().__init__('allocator')
        cfg = {}
        for name, default in (('thrusters', Thrusters()), ('allocation', AllocationConfig())):
            declare_record(self, name + '.', default)
            cfg[name] = from_dict(type(default), read_record(self, name + '.', default),
                                  name + '.')
        self.output = declare_simple(self, 'output', 'thrust', 'what each thruster is sent: '
                                     'its thrust [N] on thrusters/<name>/thrust, or a '
                                     'normalised command in [-1, 1] on '
                                     'thrusters/<name>/command', choices=OUTPUTS)
        self.thrusters = cfg['thrusters']
        if not self.thrusters.count:
            raise ConfigError("thrusters.names: no thrusters; give the vessel's thrusters "
                              '(e.g. --params-file share/ship_allocator/config/allocator.yaml)')
        steered = not self.thrusters.all_fixed
        try:
            kind = SteeredAllocator if steered else Allocator
            self.allocator = kind(self.thrusters, cfg['allocation'])
        except ValueError as exc:
            raise ConfigError(f'thrusters: {exc}') from None
        names = self.thrusters.name_list
        self.pub_angles = [(i, self.create_publisher(Float64, f'thrusters/{names[i]}/pos',
                                                     QOS_DATA)) for i in self.thrusters.steered]
        self.pubs = [self.create_publisher(Float64, f'thrusters/{n}/{SUFFIX[self.output]}',
                                           QOS_DATA) for n in names]
        self.velocity = (0.0, 0.0, 0.0)  # the ship's (u, v, r), from odom (rudders only)
        rest = self.allocator.rest if steered else []
        self.angles, self.goals = list(rest), list(rest)  # where they point, where sent
        self.stamp = None  # of the last command [s]
        self.sub_odom = None
        if self.thrusters.rudders:
            self.sub_odom = self.create_subscription(Odometry, TOPIC_ODOM, self.on_odom,
                                                     QOS_DATA)
        self.pub_achieved = self.create_publisher(WrenchStamped, TOPIC_ACHIEVED_WRENCH,
                                                  QOS_DATA)
        self.sub = self.create_subscription(WrenchStamped, TOPIC_COMMAND, self.on_command,
                                            QOS_DATA)
        self.commands = 0
        self.refused = 0
        self.done = False
        self.exit_code = 0
        # Ctrl-C must leave the ROS context up until zero thrust is out: rclpy's own handler
        # would shut it down first, and then nothing can be published (safe_stop).
        signal.signal(signal.SIGINT, _interrupt)
        signal.signal(signal.SIGTERM, _interrupt)

    def start(self) -> None:
        """Nothing to wait for: setpoints follow commands."""
        self.get_logger().info(f'allocating cmd_wrench to {self.thrusters.names} '
                               f'({self.output}, {self.allocator.config.priority})')

    def on_command(self, msg: WrenchStamped) -> None:
        """Allocate one command; publish the setpoints and the wrench they make."""
        tau = command_of(msg)
        if not plausible_command(*tau):
            self.refused += 1
            tau = (0.0, 0.0)
        if self.pub_angles:
            stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            dt = max(stamp - self.stamp, 0.0) if self.stamp is not None else 0.0
            self.stamp = stamp
            self.angles = slewed(self.thrusters, self.angles, self.goals, dt)
            out = self.allocator.allocate(*tau, self.velocity, angles=self.angles)
            self.goals = list(out.angles)
            for i, pub in self.pub_angles:
                pub.publish(Float64(data=float(out.angles[i])))
        else:
            out = self.allocator.allocate(*tau)
        self.send(out.thrusts)
        achieved = WrenchStamped(header=msg.header)
        achieved.wrench.force.x, achieved.wrench.force.y = out.surge, out.sway
        achieved.wrench.torque.z = out.yaw
        self.pub_achieved.publish(achieved)
        self.commands += 1

    def on_odom(self, msg: Odometry) -> None:
        """Keep the ship's body-frame velocity: the rudders' inflow."""
        twist = msg.twist.twist
        velocity = (twist.linear.x, twist.linear.y, twist.angular.z)
        if all(math.isfinite(x) for x in velocity):
            self.velocity = velocity

    def send(self, thrusts) -> None:
        """Publish one setpoint per thruster for the thrusts [N]."""
        for pub, value in zip(self.pubs, setpoint_values(self.thrusters, thrusts,
                                                         self.output)):
            pub.publish(Float64(data=float(value)))

    def safe_stop(self) -> None:
        """Send zero thrust to every thruster (while the ROS context is up)."""
        if self.context.ok():
            self.send([0.0] * self.thrusters.count)
            said = 'zero thrust sent'
        else:  # the context was shut down by someone else (e.g. an external shutdown)
            said = 'the ROS context was already down: no zero thrust could be sent'
        self.get_logger().info(f'stopped; {said}; {self.commands} commands allocated, '
                               f'{self.refused} refused')

    def finish(self) -> None:
        """Nothing to flush (the node runs until it is stopped)."""


def _interrupt(signum, frame):
    """End the spin with KeyboardInterrupt, the ROS context still up (exit 130)."""
    raise KeyboardInterrupt


def main(args=None) -> int:
    """Run the allocator node."""
    code = own_arguments(args, 'ship_allocator', 'allocator', __file__,
                         __doc__.splitlines()[0])
    return run_node(AllocatorNode, args) if code is None else code


if __name__ == '__main__':
    sys.exit(main(sys.argv))
