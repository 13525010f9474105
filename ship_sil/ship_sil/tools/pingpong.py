"""The middleware floor: a bare two-process rclpy ping-pong of a small message.

``python -m ship_sil.tools.pingpong echo`` answers every ``ping`` with a ``pong``;
``python -m ship_sil.tools.pingpong ping --count N`` sends N pings one at a time and prints the
round-trip times as JSON. Same DDS, QoS (RELIABLE, KEEP_ALL) and executor as the SIL's nodes,
but no work: one lockstep step of the SIL needs at least one such round trip (odometry out,
command back), so this is the floor its per-step cost is compared with.

``--relay``: a third process, ``relay``, passes every ``pong`` on as ``relayed``, which the
pinger waits for instead: the round trip of a loop with one more process on it, as a node
between the controller and the plant (an allocator) would add to every lockstep step.
"""

import argparse
import json
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from ship_ros_common.runner import make_executor
from ship_ros_common.topics import QOS_DATA
from std_msgs.msg import Float64


def main(argv=None) -> int:
    """Run the echo or the pinger."""
    argv = sys.argv if argv is None else argv
    p = argparse.ArgumentParser()
    p.add_argument('role', choices=('echo', 'ping', 'relay'))
    p.add_argument('--relay', action='store_true',
                   help='ping: wait for the relayed pong (a relay process runs)')
    p.add_argument('--count', type=int, default=5000)
    p.add_argument('--warmup', type=int, default=500)
    p.add_argument('--timeout', type=float, default=60.0)
    args = p.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = Node(f'pingpong_{args.role}')
    out_topic, in_topic = {'ping': ('ping', 'relayed' if args.relay else 'pong'),
                           'echo': ('pong', 'ping'), 'relay': ('relayed', 'pong')}[args.role]
    pub = node.create_publisher(Float64, out_topic, QOS_DATA)
    received = []
    if args.role != 'ping':
        node.create_subscription(Float64, in_topic, pub.publish, QOS_DATA)
    else:
        node.create_subscription(Float64, in_topic, lambda m: received.append(
            time.perf_counter()), QOS_DATA)
    executor = make_executor()
    executor.add_node(node)
    rc = 0
    try:
        deadline = time.monotonic() + args.timeout
        if args.role != 'ping':  # until stopped (SIGINT) or the timeout
            while time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.5)
            return 0
        while (pub.get_subscription_count() == 0 or node.count_publishers(in_topic) == 0) \
                and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.3)  # let the echo's side of the matching settle too
        rtts = []
        msg = Float64()
        for i in range(args.warmup + args.count):
            t0 = time.perf_counter()
            msg.data = float(i)
            pub.publish(msg)
            n = len(received)
            while len(received) == n:
                executor.spin_once(timeout_sec=1.0)
                if time.monotonic() > deadline:
                    raise TimeoutError('no pong within the timeout')
            if i >= args.warmup:
                rtts.append(received[-1] - t0)
        print(json.dumps({'rtt_s': rtts}))
    except TimeoutError as exc:
        print(f'pingpong: {exc}', file=sys.stderr)
        rc = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        rc = 0 if args.role != 'ping' else 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == '__main__':
    sys.exit(main())
