"""The common main() of every node: executor, spin loop, exit codes, profiling.

Two parameters of every node run by :func:`run_node` choose how it is spun: ``executor``
(``events``, rclpy's EventsExecutor, the default, or ``single``, SingleThreadedExecutor) and
``profile_dir`` (a directory: write a cProfile of the spin loop there, one file per node).
run_sil.py sets them from ``--executor`` and ``--profile``.
"""

import os
import sys

import rclpy
from ship_core.config import ConfigError
from ship_ros_common.parameters import declare_simple

#: Executors a node can be spun with (parameter ``executor``). rclpy's EventsExecutor
#: (experimental in Jazzy) dispatches from C++ and is the default (docs/benchmarks.md);
#: SingleThreadedExecutor is the conservative fallback. Node logic does not depend on which
#: one runs it.
EXECUTORS = ('events', 'single')


def make_executor(name: str = 'events'):
    """Return a new executor of the kind name (one of EXECUTORS)."""
    if name == 'single':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor()
    if name != 'events':
        raise ConfigError(f'executor: must be one of {", ".join(EXECUTORS)}, got {name!r}')
    from rclpy.experimental import EventsExecutor
    return EventsExecutor()


def declare_runner_parameters(node) -> tuple:
    """Declare ``executor`` and ``profile_dir`` on node; return their values."""
    executor = declare_simple(node, 'executor', 'events', 'rclpy executor that spins the node',
                              choices=EXECUTORS)
    profile_dir = declare_simple(node, 'profile_dir', '', 'measurement aid: write a cProfile '
                                 'of the spin loop into this directory; empty: none')
    return executor, profile_dir


#: How often a spinning loop looks at its nodes' ``done`` flags [s of wall time]. In between,
#: the executor dispatches every callback without coming back to Python. A loop so ends at
#: most this much later than its last step (shut-down, not stepping).
DONE_POLL = 0.05


def spin_until_done(executor, nodes, between=None) -> None:
    """Spin until every node's ``done`` is true; call between() at every look (if given)."""
    from rclpy.task import Future
    never = Future()
    while not all(n.done for n in nodes):
        executor.spin_until_future_complete(never, timeout_sec=DONE_POLL)
        if between is not None:
            between()


def run_node(factory, args=None) -> int:
    """Run a node until it is done: the common main() of every node of the project.

    factory() builds the node (declaring and validating its parameters); its ``start()`` is
    called once (start-up gate, first samples), then the node is spun until its ``done`` is
    true, then ``finish()`` waits for its last samples to be acknowledged. A node with a
    ``safe_stop()`` (a vessel driver) has it called on every way out. Exit codes: 0 when
    done, 2 for a bad parameter (one line on stderr), 1 for a start-up timeout or a failed
    run, 130 on Ctrl-C or an external shutdown.
    """
    from rclpy.executors import ExternalShutdownException
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        executor_name, profile_dir = declare_runner_parameters(node)
        executor = make_executor(executor_name)
        executor.add_node(node)
        node.start()
        if profile_dir:  # measurement aid: cProfile of the spin loop, one file per node
            import cProfile
            prof = cProfile.Profile()
            prof.enable()
        spin_until_done(executor, (node,))
        if profile_dir:
            prof.disable()
            prof.dump_stats(os.path.join(profile_dir, f'{node.get_name()}.prof'))
        node.finish()
        return node.exit_code
    except ConfigError as exc:
        name = node.get_name() if node is not None else 'node'
        print(f'{name}: bad parameter: {exc}', file=sys.stderr)
        return 2
    except TimeoutError as exc:
        node.get_logger().error(f'start-up failed: {exc}')
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return 130
    finally:
        if node is not None:
            if hasattr(node, 'safe_stop'):  # a vessel driver: zero thrust, whatever happened
                node.safe_stop()
            node.destroy_node()
        rclpy.try_shutdown()
