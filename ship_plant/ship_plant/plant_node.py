"""Plant node: the simulated ship (ship_plant.plant) behind the vessel interface.

Publishes ``odom`` (nav_msgs/Odometry) and owns ``/clock``; subscribes ``cmd_wrench``
(geometry_msgs/WrenchStamped: force.x = tau_u [N], torque.z = tau_r [N m]). What it made of
the commands is published on ``plant/status`` (diagnostic_msgs/DiagnosticArray, one status
``<node>: commands``) every ``round(control_rate)`` steps (each second of sim time at an
integer rate) and once at the end, stamped with sim time: the counts :data:`STATUS_KEYS`,
level WARN once any command was rejected, ignored, late or timed out. Whoever wrote the
controller, its faults are so in the bag.

Modes (parameter ``mode``):

* ``lockstep`` (default): sample k (stamp t_k = k * period) of /clock and odom is published,
  then the plant waits for the command stamped t_k, integrates one period with it and
  publishes sample k + 1. Nothing depends on the wall clock, so runs are deterministic and
  as fast as the machine allows. A command with any other stamp, or one that comes before
  sample 0 (in either mode), is counted (``stale``) and ignored.
* ``realtime``: a wall-clock timer paces the steps; each step applies the latest command.
  A command stamped no later than the one before it (a second answer, or an old sample's)
  is counted ``stale`` and ignored.
  A command that has not arrived by the end of its step is counted as late; when the newest
  command is older than ``command_timeout``, the plant applies zero thrust (safe state).

A command that is not finite or beyond MAX_EFFORT is never integrated: it is counted, logged
(throttled) and replaced by zero thrust. Configured actuator limits clip every command.

A simulated ship whose state is not finite or beyond the plausibility bounds
(ship_core.limits: the initial state, or any state after a step, Plant.divergence), or whose
step's integration overflowed (Plant.step raises Diverged), ends the run: the plant logs one
line naming the variable, its value and the sim time, publishes nothing more (that state is
never published) and exits 1.

The odometry goes through the scenario's odometry sensor (``odometry.*``: noise, dropouts,
ship_plant.environment.OdometrySensor). When it is imperfect, the true state is published as
well, on ``odom/ground_truth``, so a bag shows both. A dropped sample is not published; in
lockstep the plant then integrates the step with the previous command held (no command can
come for a sample the controller never saw).

With thrusters (``thrusters.*``, ``allocation.*``: ship_plant.thruster_dynamics), each
integrated period [t_k, t_k+1) is published, stamped t_k, on ``thrusters/setpoint`` and
``thrusters/state`` (sensor_msgs/JointState, one entry per thruster in ``thrusters.names``
order): the allocation's thrust [N] in ``effort`` and the input it asks for in ``velocity``
(setpoint), and the thrust the propeller made [N] in ``effort`` and its input at t_k+1 in
``velocity`` (state; the input in ``thrusters.input_unit``). With azimuths or rudders
(``thrusters.kinds``) each message has one more entry per azimuth and rudder after the
thrusters', ``<name>/angle``, and every entry has a ``position``: an angle entry's is the
angle [rad] (setpoint: the allocated one; state: the angle at t_k+1), its ``velocity`` the
angle's mean rate over the period [rad/s] (state; 0 in the setpoint) and its ``effort`` the
rudder's normal force F_N [N] (state; 0 for an azimuth and in the setpoint); a thruster
entry's position is 0. Fixed thrusters only: no angle entries and no positions.
"""

import sys
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock as RosClock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from ship_core.allocation import AllocationConfig
from ship_core.config import from_dict
from ship_core.frames import BODY_FRAME, WORLD_FRAME
from ship_core.limits import ActuatorLimits
from ship_core.limits import MAX_EFFORT, plausible_command
from ship_core.liveness import Liveness
from ship_core.manoeuvring import ManoeuvringModel
from ship_core.thrusters import Thrusters
from ship_plant.environment import OdometryNoise, OdometrySensor
from ship_plant.plant import Disturbance, Diverged, Plant, ShipState
from ship_ros_common.cdr import encode_clock, encode_diagnostic_array, TWIST
from ship_ros_common.conversions import OdometryCdr, WrenchCdr
from ship_ros_common.parameters import declare_record, declare_simple, read_record
from ship_ros_common.runner import run_node
from ship_ros_common.stamps import period_ns, stamp_ns
from ship_ros_common.startup import (finish_publishers, PeerProbe, ReadyGate,
                                     wait_for_publishers, wait_for_subscribers)
from ship_ros_common.timing import Timing
from ship_ros_common.topics import (QOS_DATA, TOPIC_CLOCK, TOPIC_COMMAND, TOPIC_CURRENT,
                                    TOPIC_ODOM, TOPIC_PLANT_STATUS, TOPIC_THRUSTER_SETPOINTS,
                                    TOPIC_THRUSTER_STATES, TOPIC_TRUTH, TOPIC_WIND)
from ship_ros_common.usage import own_arguments

#: The counts of plant/status, in this order: commands received; applied (integrated: one per
#: step, lockstep); rejected (not finite or beyond MAX_EFFORT: zero thrust applied instead);
#: stale (stamped for another step, e.g. a second answer: ignored); late (realtime:
#: no command for the step when it ended); timeouts (realtime: the newest command older than
#: command_timeout: zero thrust); dropped (odometry samples the sensor model lost).
STATUS_KEYS = ('received', 'applied', 'rejected', 'stale', 'late', 'timeouts', 'dropped')
#: The counts of STATUS_KEYS that make the status a warning, and what each means.
FAULT_MEANING = {
    'rejected': f'not finite or beyond {MAX_EFFORT:g}, zero thrust applied instead',
    'stale': 'stamped for another step, or sent before sample 0 (a second answer, one for an '
             'old sample, one on a timer of its own), ignored',
    'late': 'no command for the step when it ended, the newest one applied',
    'timeouts': 'the newest command older than command_timeout, zero thrust applied',
}
FAULTS = tuple(FAULT_MEANING)
#: The start of the line that counts the odometry samples the sensor model dropped (run_sil
#: reads it from the log: ship_sil.run.launch.SilRun.reports).
DROPPED_LINE = 'odometry samples dropped by the sensor model: '

RECORDS = (('model', ManoeuvringModel()), ('initial_state', ShipState()),
           ('disturbance', Disturbance()), ('limits', ActuatorLimits()),
           ('odometry', OdometryNoise()), ('thrusters', Thrusters()),
           ('allocation', AllocationConfig()))


class PlantNode(Node):
    """Integrates the hull model (eq. (4) by default) one control period per command."""

    def __init__(self):
        super().__init__('plant')
        rate = declare_simple(self, 'control_rate', 50.0, 'control (odometry) rate', 'Hz',
                              gt=0.0, le=1000.0)
        duration = declare_simple(self, 'duration', 450.0, 'simulated duration', 's', gt=0.0)
        substeps = declare_simple(self, 'substeps', 1, 'RK4 steps per control period',
                                  ge=1, le=1000)
        self.mode = declare_simple(self, 'mode', 'lockstep', 'lockstep or realtime',
                                   choices=('lockstep', 'realtime'))
        self.liveness = Liveness(declare_simple(
            self, 'stall_timeout', 30.0, 'lockstep: end the run (exit 1) when no command has '
            'come for this long after a sample (wall time; start-up has startup_timeout)', 's',
            gt=0.0))
        self.command_timeout = declare_simple(
            self, 'command_timeout', 0.5, 'realtime: zero thrust when the newest command is '
            'older than this', 's', gt=0.0)
        self.gates = (declare_simple(self, 'odom_subscribers', 1, 'subscribers of odom to '
                                     'wait for before the first sample', ge=0),
                      declare_simple(self, 'clock_subscribers', 0, 'subscribers of /clock to '
                                     'wait for before the first sample', ge=0),
                      declare_simple(self, 'truth_subscribers', 0, 'subscribers of '
                                     'odom/ground_truth to wait for', ge=0),
                      declare_simple(self, 'status_subscribers', 0, 'subscribers of '
                                     'plant/status to wait for', ge=0),
                      declare_simple(self, 'environment_subscribers', 0, 'subscribers of '
                                     'each environment/* topic to wait for', ge=0),
                      declare_simple(self, 'thruster_subscribers', 0, 'subscribers of '
                                     'thrusters/setpoint and thrusters/state to wait for',
                                     ge=0))
        self.command_publishers = declare_simple(self, 'command_publishers', 1, 'publishers '
                                                 'of cmd_wrench to wait for (reader side)',
                                                 ge=0)
        self.ready = ReadyGate.declare(self, 'sample 0')
        seed = declare_simple(self, 'seed', 0, 'seed of the disturbances and the odometry '
                              'noise', ge=0, le=2 ** 31 - 1)
        self.timing = Timing(declare_simple(
            self, 'report_timing', False, 'realtime: log the jitter of the step period '
            '(|wall interval - period|, p50, p99) at the end'))
        self.last_tick = None
        cfg = {}
        for name, default in RECORDS:
            declare_record(self, name + '.', default)
            cfg[name] = from_dict(type(default), read_record(self, name + '.', default),
                                  name + '.')
        self.period_ns = period_ns(rate)
        self.steps = int(round(duration * rate))
        self.plant = Plant(cfg['model'], cfg['initial_state'], 1.0 / rate, substeps,
                           cfg['disturbance'], cfg['limits'], seed=seed,
                           thrusters=cfg['thrusters'], allocation=cfg['allocation'])
        self.sensor = OdometrySensor(cfg['odometry'], seed)
        self.pub_odom = self.create_publisher(Odometry, TOPIC_ODOM, QOS_DATA)
        self.pub_truth = None
        if cfg['odometry'].active:
            self.pub_truth = self.create_publisher(Odometry, TOPIC_TRUTH, QOS_DATA)
        self.held = (0.0, 0.0)  # the last command: what the actuators keep on a lost sample
        self.pub_clock = self.create_publisher(Clock, TOPIC_CLOCK, QOS_DATA)
        self.pub_status = self.create_publisher(DiagnosticArray, TOPIC_PLANT_STATUS, QOS_DATA)
        self.status_every = max(1, int(round(rate)))  # steps per status: one a second
        # The water's and the air's velocity, once a second, for the disturbances that are on.
        water, air = self.plant.water_and_air()
        self.pub_env = [(self.create_publisher(TwistStamped, topic, QOS_DATA), which)
                        for topic, which, on in ((TOPIC_CURRENT, 0, water is not None),
                                                 (TOPIC_WIND, 1, air is not None)) if on]
        self.env_cdr = TWIST.encoder(WORLD_FRAME)
        self.env_samples = 0
        # The thrusters' setpoints and states, one message each per integrated period.
        self.pub_thrusters = []
        self.angle_entries = cfg['thrusters'].steered  # azimuths and rudders: <name>/angle
        self.thruster_names = cfg['thrusters'].joint_names
        if self.plant.thrusters is not None:
            self.pub_thrusters = [self.create_publisher(JointState, topic, QOS_DATA)
                                  for topic in (TOPIC_THRUSTER_SETPOINTS,
                                                TOPIC_THRUSTER_STATES)]
        self.thruster_samples = 0
        # Odometry and /clock out, commands in, as serialized CDR (ship_ros_common.cdr): the bytes
        # rclpy would make, without its message objects.
        self.sub_cmd = self.create_subscription(WrenchStamped, TOPIC_COMMAND, self.on_command,
                                                QOS_DATA, raw=True)
        self.odom_cdr = OdometryCdr()
        self.latest = None  # realtime: (stamp ns, tau_u, tau_r) of the newest command
        self.counts = {'stale': 0, 'rejected': 0, 'late': 0, 'timeouts': 0}
        self.received = 0  # commands taken from cmd_wrench, whatever became of them
        self.early = 0  # of them, taken before sample 0 (a recorder may not have matched yet)
        self.applied = 0  # steps integrated with a command (lockstep: one per command taken)
        self.statuses = 0  # plant/status messages published
        self.dropped = 0
        self.published = 0
        self.samples = 0  # samples of /clock (and ground truth) published
        self.failure = None  # why the run ended early (the simulated ship diverged)
        self.started = False  # sample 0 is out: commands count from now on
        self.done = False
        self.exit_code = 0

    def start(self) -> None:
        """Wait until every link of the run has matched at both ends, then publish sample 0.

        The plant's writers must count their subscribers (writer side) and its command reader
        the controller's writer; every node at the other end of these links (the controller,
        the planner, the recorder) must have answered the plant's probe (PeerProbe: it has
        matched the plant's endpoints); and every node named in ``ready_nodes`` must have
        said on ``sil/ready`` that its own readers have matched their writers
        (ship_ros_common.startup). Then no sample of the run can be dropped by a reader that
        does not know its writer yet, and the controller, whoever wrote it, is asked for
        nothing but its standard parameter service.
        """
        gates = [(self.pub_odom, self.gates[0]), (self.pub_clock, self.gates[1]),
                 (self.pub_status, self.gates[3])] + [(pub, self.gates[4])
                                                      for pub, _ in self.pub_env] + \
            [(pub, self.gates[5]) for pub in self.pub_thrusters]
        if self.pub_truth is not None:
            gates.append((self.pub_truth, self.gates[2]))
        t0 = time.monotonic()
        wait_for_subscribers(self, gates, self.ready.timeout)
        wait_for_publishers(self.sub_cmd, self.command_publishers, self.ready.timeout)
        probe = PeerProbe(self, [pub for pub, _ in gates] + [self.sub_cmd])
        probed = probe.wait(self.executor, self.ready.timeout)
        own = time.monotonic() - t0
        waited = self.ready.wait(self.executor)
        self.get_logger().info(f'start-up: every reader matched ({own:.2f} s for the links of the '
                               f'plant, {probed:.2f} s of it for the answers of '
                               f'{", ".join(sorted(probe.peers))}, then '
                               f'{waited:.2f} s for the reader nodes)')
        why = self.plant.divergence()
        if why is not None:
            self.fail(why)
            return
        self.started = True
        self.publish_sample()
        if self.mode == 'realtime':
            self.create_timer(self.plant.period, self.on_tick)
        else:
            self.liveness.answered(time.monotonic())
            self.liveness_k = self.plant.k
            self.create_timer(1.0, self.on_liveness,
                              clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def publish_sample(self) -> None:
        """Publish odom, /clock and truth of the current step (lockstep: past lost samples).

        Odometry goes first: it is the only one of the three on the critical path (the
        controller answers it; /clock and truth only go to the planner and the recorder).
        Publishing /clock first would have the controller wait for /clock's sends
        (docs/benchmarks.md). A node on
        sim time may so see odometry stamped t_k while its clock still says t_k-1: the
        realtime controller's watchdog then takes odometry to be one period older than it
        is, which its stale_timeout (25 periods at 50 Hz) does not notice.
        """
        while True:
            ns = stamp_ns(self.plant.k, self.period_ns)
            measured = self.sensor.measure(self.plant.state)
            if measured is not None:
                self.pub_odom.publish(self.odom_cdr.encode(ns, *measured))
                self.published += 1
            self.pub_clock.publish(encode_clock(ns))
            self.samples += 1
            if self.pub_truth is not None:
                self.pub_truth.publish(self.odom_cdr.encode(ns, *self.plant.state))
            if self.plant.k % self.status_every == 0:
                self.publish_status(ns)
                self.publish_environment(ns)
            if measured is not None:
                return
            self.dropped += 1
            if self.mode == 'realtime':
                return  # the timer steps on with the newest command
            if not self.integrate(self.held):  # lockstep: no command will come for this sample
                return
            if self.plant.k >= self.steps:
                self.done = True
                return

    def publish_status(self, ns: int) -> None:
        """Publish the command counts (STATUS_KEYS) on plant/status, stamped ns."""
        counts = {'received': self.received, 'applied': self.applied, **self.counts,
                  'dropped': self.dropped}
        faults = [k for k in FAULTS if counts[k]]
        status = (ord(DiagnosticStatus.WARN if faults else DiagnosticStatus.OK),
                  f'{self.get_fully_qualified_name()}: commands',
                  ', '.join(f'{counts[k]} {k}' for k in faults) or 'every command applied',
                  'simulated plant', [(k, str(counts[k])) for k in STATUS_KEYS])
        # As CDR with zero padding: rclpy's serializer would not give the same bytes each run.
        self.pub_status.publish(encode_diagnostic_array(ns, '', [status]))
        self.statuses += 1

    def publish_environment(self, ns: int) -> None:
        """Publish the current and the wind at this step on environment/* (those that are on)."""
        if not self.pub_env:
            return
        values = self.plant.water_and_air()
        for pub, which in self.pub_env:
            vx, vy = values[which]
            pub.publish(self.env_cdr.encode(ns, vx, vy, 0.0, 0.0, 0.0, 0.0))
        self.env_samples += 1

    def publish_thrusters(self, ns: int) -> None:
        """Publish the thrusters' setpoints and states of the period stamped ns."""
        sim = self.plant.thrusters
        stamp = Time(sec=ns // 10 ** 9, nanosec=ns % 10 ** 9)
        steered = self.angle_entries
        zeros = [0.0] * len(sim.angles)
        for pub, velocity, effort, angles, rates, forces in (
                (self.pub_thrusters[0], sim.targets, sim.setpoints, sim.angle_setpoints, zeros,
                 zeros),
                (self.pub_thrusters[1], sim.inputs, sim.thrusts, sim.angles, sim.angle_rates,
                 sim.normal_forces)):
            msg = JointState(name=self.thruster_names, velocity=[float(v) for v in velocity],
                             effort=[float(e) for e in effort])
            if steered:  # the angles after the thrusters, and a position for every entry
                msg.position = [0.0] * len(velocity) + [float(angles[i]) for i in steered]
                msg.velocity = list(msg.velocity) + [float(rates[i]) for i in steered]
                msg.effort = list(msg.effort) + [float(forces[i]) for i in steered]
            msg.header.stamp = stamp
            msg.header.frame_id = BODY_FRAME
            pub.publish(msg)
        self.thruster_samples += 1

    def integrate(self, tau: tuple) -> bool:
        """Integrate one period with tau; False when the simulated ship diverged (run ended)."""
        try:
            self.plant.step(*tau)
        except Diverged as exc:
            self.fail(str(exc))
            return False
        if self.pub_thrusters:  # the period just integrated, stamped at its start
            self.publish_thrusters(stamp_ns(self.plant.k - 1, self.period_ns))
        why = self.plant.divergence()
        if why is not None:
            self.fail(why)
            return False
        return True

    def fail(self, cause: str) -> None:
        """End the run now: log the cause, publish nothing more, exit 1."""
        self.failure = cause
        self.exit_code = 1
        self.done = True
        self.get_logger().error(f'{cause}; ending the run')

    def _checked(self, tau_u: float, tau_r: float) -> tuple:
        if plausible_command(tau_u, tau_r):
            return tau_u, tau_r
        self.counts['rejected'] += 1
        self.get_logger().error(f'rejected command ({tau_u}, {tau_r}): not finite or beyond '
                                f'{MAX_EFFORT:g}; applied zero thrust '
                                f'({self.counts["rejected"]} so far)', throttle_duration_sec=1.0)
        return 0.0, 0.0

    def on_liveness(self) -> None:
        """Lockstep: end the run when the command of the current sample never comes.

        Checked once a second from the step count, so the lockstep step itself does nothing
        for it.
        """
        now = time.monotonic()
        if self.plant.k != self.liveness_k:
            self.liveness_k = self.plant.k
            self.liveness.answered(now)
        quiet = self.liveness.silence(now)
        if quiet is not None and not self.done:
            self.fail(f'no command for the sample of t = {self.plant.t:.2f} s within '
                      f'{self.liveness.timeout:g} s: the controller, or the planner it waits '
                      f'for, stopped answering')

    def advance(self, tau_u: float, tau_r: float) -> None:
        """Integrate one period with the command; publish the next sample or finish."""
        self.applied += 1
        self.held = self._checked(tau_u, tau_r)
        if not self.integrate(self.held):
            return
        if self.plant.k >= self.steps:
            self.done = True
        else:
            self.publish_sample()

    def on_command(self, raw: bytes) -> None:
        self.received += 1
        try:
            ns, tau = WrenchCdr.decode(raw)
        except ValueError as exc:
            self.counts['rejected'] += 1
            self.get_logger().error(f'rejected a command: {exc} ({self.counts["rejected"]} so '
                                    f'far)', throttle_duration_sec=1.0)
            return
        if not self.started:  # no sample has gone out: this answers nothing
            self.counts['stale'] += 1
            self.early += 1
            self.get_logger().warning(f'ignored a command stamped {ns * 1e-9:.3f} s before '
                                      f'sample 0', throttle_duration_sec=1.0)
            return
        if self.mode == 'realtime':
            if self.latest is not None and ns <= self.latest[0]:  # a second or an old answer
                self.counts['stale'] += 1
                return
            self.latest = (ns, *tau)
            return
        if ns != stamp_ns(self.plant.k, self.period_ns) or self.done:
            self.counts['stale'] += 1
            self.get_logger().warning(f'ignored a command stamped {ns * 1e-9:.3f} s while at '
                                      f'step {self.plant.k}', throttle_duration_sec=1.0)
            return
        self.advance(*tau)

    def on_tick(self) -> None:
        if self.done:
            return
        now_wall = time.perf_counter()
        if self.last_tick is not None:
            self.timing.add(abs(now_wall - self.last_tick - self.plant.period))
        self.last_tick = now_wall
        now = stamp_ns(self.plant.k, self.period_ns)
        tau = (0.0, 0.0)
        if self.latest is None or self.latest[0] < now:
            self.counts['late'] += 1
        if self.latest is not None:
            if (now - self.latest[0]) * 1e-9 > self.command_timeout:
                self.counts['timeouts'] += 1
            else:
                tau = self.latest[1:]
        self.advance(*tau)

    def finish(self) -> None:
        """Wait until the last samples are acknowledged and report the counters."""
        self.publish_status(stamp_ns(self.plant.k, self.period_ns))  # the final counts
        pubs = [p for p in (self.pub_odom, self.pub_clock, self.pub_truth, self.pub_status)
                if p is not None] + [pub for pub, _ in self.pub_env] + self.pub_thrusters
        finish_publishers(pubs)
        truth = f' {self.pub_truth.topic_name}={self.samples}' if self.pub_truth else ''
        truth += ''.join(f' {pub.topic_name}={self.env_samples}' for pub, _ in self.pub_env)
        truth += ''.join(f' {pub.topic_name}={self.thruster_samples}'
                         for pub in self.pub_thrusters)
        self.get_logger().info(f'published {self.pub_odom.topic_name}={self.published} '
                               f'{self.pub_clock.topic_name}={self.samples}{truth} '
                               f'{self.pub_status.topic_name}={self.statuses}')
        # From sample 0 on, every writer of the run has matched the recorder (the start-up
        # gate), so the recorder has every one of these; what came before may be missing.
        self.get_logger().info(f'received {self.sub_cmd.topic_name}='
                               f'{self.received - self.early}')
        if self.early:
            self.get_logger().info(f'commands taken before sample 0 (ignored, counted as stale): '
                                   f'{self.early}')
        self.get_logger().info('faults ' + ' '.join(f'{k}={self.counts[k]}' for k in FAULTS))
        if self.dropped:
            self.get_logger().info(f'{DROPPED_LINE}{self.dropped}')
        self.timing.report(self, 'period_jitter')
        bad = {k: v for k, v in self.counts.items() if v}
        if bad:
            meaning = '; '.join(f'{k}: {FAULT_MEANING[k]}' for k in bad)
            self.get_logger().warning(f'finished with {bad} ({meaning})')
        if self.failure is not None:  # last, so that the tail of the log names it
            self.get_logger().error(f'run ended at step {self.plant.k} of {self.steps}: '
                                    f'{self.failure}')


def main(args=None) -> int:
    """Run the plant node."""
    code = own_arguments(args, 'ship_plant', 'plant', __file__, __doc__.splitlines()[0])
    return run_node(PlantNode, args) if code is None else code


if __name__ == '__main__':
    sys.exit(main(sys.argv))
