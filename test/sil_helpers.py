"""Helpers of the SIL tests: run scripts/run_sil.py, read bags with an independent reader."""

from pathlib import Path
import re
import subprocess
import sys

from conftest import ROOT
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def run_log_dir(bag) -> Path:
    """Return where the tests' runs of a bag keep their node logs: next to the bag.

    (run_sil.py's own default, log/runs/<bag name>/, is shared by every bag of that name: two
    tests' runs at once would find another run's logs there.)
    """
    return Path(f'{bag}.logs')


def run_sil(*args, timeout=600, check=True):
    """Run scripts/run_sil.py with args; return the CompletedProcess.

    A run that records (--out) and names no --log-dir gets run_log_dir(its bag).
    """
    args = [str(a) for a in args]
    if '--out' in args[:-1] and '--log-dir' not in args:
        args += ['--log-dir', str(run_log_dir(args[args.index('--out') + 1]))]
    proc = subprocess.run([sys.executable, 'scripts/run_sil.py', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)
    if check:
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:] + \
            node_logs(args)
    return proc


def node_logs(args, lines: int = 12) -> str:
    """Return the last lines of every node log of the run of run_sil.py's args (for failures).

    The logs are in --log-dir's directory (run_sil gives every recording run one).
    """
    args = [str(a) for a in args]
    if '--log-dir' in args[:-1]:
        log_dir = Path(args[args.index('--log-dir') + 1])
    elif '--out' in args[:-1]:
        log_dir = run_log_dir(args[args.index('--out') + 1])
    else:
        return ''
    out = []
    for log in sorted(log_dir.glob('*.log')):
        tail = log.read_text(errors='replace').strip().splitlines()[-lines:]
        out.append(f'\n--- {log.name} (last {len(tail)} lines)\n' + '\n'.join(tail))
    return ''.join(out)


def read_mcap(bag: Path) -> dict:
    """Return {topic: [(log time ns, decoded message, raw bytes)]} read with mcap itself."""
    files = list(Path(bag).glob('*.mcap'))
    assert len(files) == 1, files
    out = {}
    with open(files[0], 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, decoded, message.data))
    return out


def fitted_coefficients(stdout: str, names) -> dict:
    """Return {name: value} of the coefficient table an identification script printed."""
    out = {}
    for line in stdout.splitlines():
        parts = line.split()
        if parts and parts[0] in names:
            out[parts[0]] = float(parts[1])
    return out


def run_campaign(spec: Path, out: Path, *args):
    """Run scripts/campaign.py spec --out out with args; return the CompletedProcess."""
    return subprocess.run([sys.executable, 'scripts/campaign.py', str(spec), '--out', str(out),
                           *map(str, args)], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)


def campaign_rows(spec: Path, out: Path) -> list:
    """Run a campaign (one worker) that must succeed; return its results.csv as row dicts."""
    proc = run_campaign(spec, out, '--workers', 1)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    table = (out / 'results.csv').read_text().splitlines()
    return [dict(zip(table[0].split(','), line.split(','))) for line in table[1:]]


def published_counts(bag: Path) -> dict:
    """Return {topic: count} that the nodes logged as published at the end of the run."""
    counts = {}
    for log in run_log_dir(bag).glob('*.log'):
        for m in re.finditer(r'published ((?:\S+=\d+ ?)+)', log.read_text()):
            for item in m.group(1).split():
                topic, n = item.split('=')
                counts[topic] = int(n)
    return counts


def children(pid: int) -> dict:
    """Return {pid: command line} of the child processes of pid (from /proc)."""
    out = {}
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
            if int(fields[1]) == pid:
                out[int(stat.parent.name)] = (stat.parent / 'cmdline').read_bytes().replace(
                    b'\0', b' ').decode(errors='replace')
        except (OSError, IndexError, ValueError):
            continue
    return out


#: The boat-side allocator's params file with the Otter's propellers.
ALLOCATOR_CONFIG = ROOT / 'ship_allocator' / 'config' / 'allocator.yaml'


def allocator_exchange(commands, tmp_path, *args, config=ALLOCATOR_CONFIG,
                       names=('port', 'starboard'), suffix='thrust', extra=(), velocity=None):
    """Run the allocator node over DDS: send commands, return (what it sent, exit code, log).

    args: more --ros-args of the node (e.g. '-p', 'output:=normalised'). What it sent:
    got[name] the Float64 setpoints on thrusters/<name>/<suffix>, got[f'{name}/{e}'] those on
    thrusters/<name>/<e> for e in extra (e.g. 'pos'), got['achieved'] the achieved wrenches,
    each in order, with the zero thrust sent on the way out (Ctrl-C) last. velocity: one
    odometry (u, v, r) sent before the commands (the rudders' inflow).
    """
    import os
    import signal
    import time

    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from ship_ros_common.topics import QOS_DATA
    from ship_sil.run.isolation import claim_domain, release_domain
    from std_msgs.msg import Float64
    domain = claim_domain()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('probe', namespace='/ship', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    topics = {name: f'thrusters/{name}/{suffix}' for name in names}
    topics.update({f'{name}/{e}': f'thrusters/{name}/{e}' for name in names for e in extra})
    got = {key: [] for key in [*topics, 'achieved']}
    for key, topic in topics.items():
        node.create_subscription(Float64, topic, lambda m, k=key: got[k].append(m.data),
                                 QOS_DATA)
    node.create_subscription(WrenchStamped, 'thrusters/achieved_wrench',
                             got['achieved'].append, QOS_DATA)
    pub = node.create_publisher(WrenchStamped, 'cmd_wrench', QOS_DATA)
    pub_odom = node.create_publisher(Odometry, 'odom', QOS_DATA)
    log = tmp_path / 'allocator.log'
    with open(log, 'w') as out:
        proc = subprocess.Popen([sys.executable, '-m', 'ship_allocator.allocator_node',
                                 '--ros-args', '-r', '__ns:=/ship', '--params-file',
                                 str(config), *args],
                                env=dict(os.environ, ROS_DOMAIN_ID=str(domain)), stdout=out,
                                stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 60.0
        while (pub.get_subscription_count() < 1 or (velocity is not None and
                                                    pub_odom.get_subscription_count() < 1)
               or any(node.count_publishers('/ship/' + t) < 1 for t in topics.values())) \
                and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        time.sleep(0.5)  # let the subscriptions match the node's writers too
        if velocity is not None:
            odom = Odometry()
            odom.twist.twist.linear.x, odom.twist.twist.linear.y = velocity[:2]
            odom.twist.twist.angular.z = velocity[2]
            pub_odom.publish(odom)
            time.sleep(0.5)  # the node takes the velocity before the first command
        for k, (tau_u, tau_r) in enumerate(commands):
            msg = WrenchStamped()
            msg.header.stamp.sec = k
            msg.header.frame_id = 'base_link'
            msg.wrench.force.x, msg.wrench.torque.z = tau_u, tau_r
            pub.publish(msg)
        deadline = time.monotonic() + 30.0
        while len(got['achieved']) < len(commands) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        proc.send_signal(signal.SIGINT)
        code = proc.wait(30)
        deadline = time.monotonic() + 5.0  # the zero thrust sent on the way out
        while len(got[names[0]]) <= len(commands) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
        release_domain(domain)
    return got, code, log.read_text()
