"""Topic names and QoS profiles of the ship nodes: the one place each is written.

Topics (relative names, resolved in the node's namespace, ``/ship`` in a SIL run):

============================  ================================  ==========  ==================
topic                         type                              publisher   subscribers
============================  ================================  ==========  ==================
``odom``                      nav_msgs/msg/Odometry             plant       controller, rec.
``odom/ground_truth``         nav_msgs/msg/Odometry             plant (*)   recorder
``cmd_wrench``                geometry_msgs/msg/WrenchStamped   controller  plant, recorder
``reference``                 ship_interfaces/ReferenceState    planner     controller, rec.
``controller/diagnostics``    ship_interfaces/ControllerDiag..  controller  recorder
``controller/estimate``       ship_interfaces/ControllerEst..   contr. (+)  recorder
``/clock``                    rosgraph_msgs/msg/Clock           plant       every node
``nmea/status``               diagnostic_msgs/DiagnosticArray   NMEA drv.   recorder
``plant/status``              diagnostic_msgs/DiagnosticArray   plant       recorder
``planner/status``            diagnostic_msgs/DiagnosticArray   planner (r) recorder
``sil/ready``                 std_msgs/msg/String               readers     plant
``reference_path``            nav_msgs/msg/Path (latched)       planner     recorder
``environment/current``       geometry_msgs/msg/TwistStamped    plant (#)   recorder
``environment/wind``          geometry_msgs/msg/TwistStamped    plant (#)   recorder
``travelled_path``            nav_msgs/msg/Path                 recorder    (viewers)
``markers``                   visualization_msgs/MarkerArray    recorder    (viewers)
``trial/phase``               diagnostic_msgs/DiagnosticArray   trial node  recorder
============================  ================================  ==========  ==================

(*) only when the scenario's odometry is imperfect (noise, dropouts): the true state.
(+) only with the robust law (controller.law: robust): its estimator's state.
(r) only on a route (path kinds waypoints, survey): the active leg and the distances to go,
once a second of the reference (docs/missions.md).
(#) only when that disturbance is on: the water's and the air's velocity over ground in the
odom frame (twist.linear), once a second of sim time.
The visual topics (``reference_path``, ``travelled_path``, ``markers``) are in the odom frame
(REP-105); docs/live_view.md describes them.
A vessel driver replaces the plant: it publishes ``odom`` on the wall clock and there is no
``/clock``.

QoS: every data topic is RELIABLE + KEEP_ALL + VOLATILE (:data:`QOS_DATA`). Each sample is a
step of a deterministic run that the controller or the plant depends on and the recorder
must store: RELIABLE so none is dropped, KEEP_ALL so a slow reader (the recorder) applies
back-pressure instead of losing samples, VOLATILE because late joiners are excluded by the
start-up gates (:mod:`ship_ros_common.startup`), not by replaying history. ``/clock`` is
published the same way; its readers that only need the latest time use :data:`QOS_LATEST`.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

TOPIC_ODOM = 'odom'
TOPIC_TRUTH = 'odom/ground_truth'
TOPIC_COMMAND = 'cmd_wrench'
TOPIC_REFERENCE = 'reference'
TOPIC_DIAGNOSTICS = 'controller/diagnostics'
TOPIC_ESTIMATE = 'controller/estimate'
TOPIC_CLOCK = '/clock'
TOPIC_NMEA_STATUS = 'nmea/status'
TOPIC_PLANT_STATUS = 'plant/status'
TOPIC_PLANNER_STATUS = 'planner/status'
TOPIC_READY = 'sil/ready'
TOPIC_REFERENCE_PATH = 'reference_path'
TOPIC_CURRENT = 'environment/current'
TOPIC_WIND = 'environment/wind'
TOPIC_THRUSTER_SETPOINTS = 'thrusters/setpoint'
TOPIC_THRUSTER_STATES = 'thrusters/state'
TOPIC_ACHIEVED_WRENCH = 'thrusters/achieved_wrench'
TOPIC_TRAVELLED_PATH = 'travelled_path'
TOPIC_MARKERS = 'markers'
TOPIC_TRIAL_PHASE = 'trial/phase'

QOS_DATA = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
QOS_LATEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)

#: Latched topics (the reference path, once per run): the last sample kept for late joiners.
QOS_LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: What the visual topics (travelled_path, markers) are published with: a viewer that falls
#: behind loses old samples rather than slowing the recorder down.
QOS_VIEW = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)

#: The start-up handshake: kept for late readers (one sample per writer).
QOS_READY = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
