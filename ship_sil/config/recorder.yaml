# The recorder of a vessel run (the topics of docs/vessel_interface.md) into an MCAP
# bag; give the bag directory with -p output:=DIR. run_sil.py writes the parameters
# of every SIL run itself.
#
# Use: lib/ship_sil/recorder --ros-args -r __ns:=/ship \
#          --params-file share/ship_sil/config/recorder.yaml   (paths in the install space)
# Every parameter is read-only; units are in brackets.
/**/recorder:
  ros__parameters:
    # say on sil/ready when every subscription has matched its publisher and each publishing node has answered the probe (see check_ready)
    announce_ready: false
    # judge the plant's odom and /clock stamps (a plant of another project)
    check_plant: false
    # JSON object stored in the bag (scenario, revision, ...)
    custom_data: '{}'
    # rclpy executor that spins the node; one of events, single
    executor: events
    # beam of the drawn hull [m]; > 0
    hull_beam: 1.2
    # length of the drawn hull [m]; > 0
    hull_length: 3.0
    # serve every recorded topic to Foxglove clients on HOST:PORT (empty: no server)
    live_address: ''
    # messages per wall-clock second per topic that a Foxglove client gets [Hz]; > 0 and <= 1000
    live_rate: 20.0
    # bag directory to create (required)
    output: ''
    # measurement aid: write a cProfile of the spin loop into this directory; empty: none
    profile_dir: ''
    # topics to record, each as 'name|package/msg/Type', or 'name|package/msg/Type|optional' for a topic whose publisher is not waited for, or '...|latched' for a transient-local topic (relative names resolve in the node's namespace)
    topics:
    - odom|nav_msgs/msg/Odometry
    - reference|ship_interfaces/msg/ReferenceState
    - cmd_wrench|geometry_msgs/msg/WrenchStamped
    - controller/diagnostics|ship_interfaces/msg/ControllerDiagnostics
    - nmea/status|diagnostic_msgs/msg/DiagnosticArray
    - reference_path|nav_msgs/msg/Path|latched
    # end condition: TOPIC:KEY=VALUE[,VALUE...], a recorded DiagnosticArray topic (empty: none)
    until: ''
    # how long the run goes on after the end condition was met [s]; >= 0
    until_grace: 2.0
    # make, publish and record travelled_path and markers from the recorded odometry, reference and environment
    visuals: true
