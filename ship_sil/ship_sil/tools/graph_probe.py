"""Print snapshots of the ROS graph's endpoints on the controller's topics, one JSON line each.

``python -m ship_sil.tools.graph_probe --period S`` (started by run_sil.py with a controller
of another project, in the run's ROS domain) looks at the graph every S seconds: every
publisher and subscription on a topic named ``odom``, ``reference`` or ``cmd_wrench`` in any
namespace, with its node and QoS, and the services of the nodes it found. It creates no
publisher or subscription of its own, so it changes no match count of the run; it prints
until SIGINT or SIGTERM. :mod:`ship_sil.run.controller_check` reads the snapshots.
"""

import argparse
import json
import signal
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.topic_endpoint_info import TopicEndpointTypeEnum

NAMES = ('odom', 'reference', 'cmd_wrench')


def _policy(value) -> str:
    return getattr(value, 'name', str(value)).lower()


def snapshot(node) -> dict:
    """Return the endpoints on the controller's topic names and their nodes' services."""
    endpoints, nodes = [], set()
    for topic, _ in node.get_topic_names_and_types():
        if topic.rsplit('/', 1)[-1] not in NAMES:
            continue
        infos = [*node.get_publishers_info_by_topic(topic),
                 *node.get_subscriptions_info_by_topic(topic)]
        for info in infos:
            q = info.qos_profile
            kind = ('publisher' if info.endpoint_type == TopicEndpointTypeEnum.PUBLISHER
                    else 'subscription')
            endpoints.append({'topic': topic, 'kind': kind, 'node': info.node_name,
                              'namespace': info.node_namespace,
                              'reliability': _policy(q.reliability),
                              'durability': _policy(q.durability),
                              'history': _policy(q.history), 'depth': int(q.depth)})
            nodes.add((info.node_name, info.node_namespace))
    services = {}
    for name, ns in sorted(nodes):
        try:
            found = node.get_service_names_and_types_by_node(name, ns)
        except Exception:  # the node left the graph meanwhile  # noqa: B902
            continue
        services[ns.rstrip('/') + '/' + name] = sorted(s for s, _ in found)
    return {'t': time.monotonic(), 'endpoints': endpoints, 'services': services}


def main(argv=None) -> int:
    """Print a snapshot every period until stopped."""
    argv = sys.argv if argv is None else argv
    p = argparse.ArgumentParser(prog='graph_probe', description=__doc__.splitlines()[0])
    p.add_argument('--period', type=float, default=1.0, help='seconds between snapshots')
    args = p.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    rclpy.init(args=argv)
    node = rclpy.create_node('run_sil_graph_probe', start_parameter_services=False)
    try:
        while True:
            print(json.dumps(snapshot(node)), flush=True)
            time.sleep(args.period)
    except (KeyboardInterrupt, ExternalShutdownException, BrokenPipeError):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
