# The boat-side trial node: open-loop manoeuvres from odometry, with the safety rules of
# ship_core.trials (docs/identification.md).
#
# Use: lib/ship_trials/trial_node --ros-args -r __ns:=/ship \
#          --params-file share/ship_trials/config/trial_node.yaml \
#          -p trial_set:=share/ship_trials/config/trials_paper.yaml   (paths in the install space)
# Every parameter is read-only; units are in brackets.
/**/trial_node:
  ros__parameters:
    # rclpy executor that spins the node; one of events, single
    executor: events
    # time base: lockstep (the SIL steps on the commands: no watchdog) or wall (a vessel: a watchdog on the steady clock ends the trial on stale odometry); one of lockstep, wall
    mode: wall
    # measurement aid: write a cProfile of the spin loop into this directory; empty: none
    profile_dir: ''
    # the trial set: a YAML file of manoeuvres and safety rules (ship_trials.trial_core)
    trial_set: ''
    # wall: how often the watchdog looks at the age of the odometry [s]
    watchdog_period: 0.05
