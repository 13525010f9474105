# The faulty controller's parameters (faulty_controller/node.py); 0 or -1 turns a fault off.
/**/faulty_controller:
  ros__parameters:
    # control rate [Hz]: the step index of a sample is its stamp times this
    control_rate: 50.0
    # answer every N-th sample with NaN thrust
    nan_every: 100
    # answer every N-th sample twice
    twice_every: 150
    # send every N-th answer late ...
    late_every: 0
    # ... by this much wall time [s]
    delay: 0.2
    # never answer this sample
    skip_at: -1
    # exit with code 3 on this sample
    exit_at: -1
    # publish zero commands on a timer of its own (10 Hz) until the first odometry
    early: false
    # also publish the newest command again at this rate [Hz], all run long (0: not)
    timer_rate: 0.0
    # reliability of the cmd_wrench publisher: reliable or best_effort
    command_reliability: reliable
    # KEEP_LAST depth of the reference subscription (0: KEEP_ALL)
    reference_depth: 0
    # seconds of wall time to wait before creating the node (read from -p on the command line)
    start_delay: 0.0
    # create the node with its standard parameter services (read from -p on the command line)
    parameter_services: true
