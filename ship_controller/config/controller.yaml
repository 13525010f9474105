# The controller on a vessel: paired with the vessel driver's odometry on the wall clock
# (mode external), commanding until shut down (duration 0). A SIL run (run_sil.py) sets
# mode, duration and the subscriber counts itself.
#
# Use: lib/ship_controller/controller_node --ros-args -r __ns:=/ship \
#          --params-file share/ship_controller/config/controller.yaml   (paths in the install space)
# Every parameter is read-only; units are in brackets.
/**/controller:
  ros__parameters:
    # subscribers of cmd_wrench to wait for before the first command; >= 0
    command_subscribers: 1
    # control rate [Hz]; > 0 and <= 1000
    control_rate: 50.0
    # subscribers of controller/diagnostics to wait for; >= 0
    diagnostics_subscribers: 0
    # duration of the run; 0 runs until shut down [s]; >= 0
    duration: 0.0
    # rclpy executor that spins the node; one of events, single
    executor: events
    # lockstep, realtime or external (see the module documentation); one of lockstep, realtime, external
    mode: external
    # measurement aid: write a cProfile of the spin loop into this directory; empty: none
    profile_dir: ''
    # log the wall time from odometry arrival to command publication (p50, p99) at the end
    report_timing: false
    # realtime and external: command zero when odometry or reference is older than this [s]; > 0
    stale_timeout: 0.5
    gains:
      # yaw-rate error gain c [1/s]; > 0
      c: 10.0
      # surge error gain c1 [1/s]; > 0
      c1: 10.0
      # cross-term gain c4 of f_u (52) [s/m^2]; >= 0
      c4: 1.0
      # heading gain c_r [1/s]; > 0
      cr: 3.0
      # derivatives of the virtual controls: exact or as printed in the paper; one of exact, printed
      derivative: exact
      # position gain k (K = k I) [1/s]; > 0
      k: 0.03
      # position gain k1 (K1 = k1 I) [1/s]; >= 0
      k1: 0.01
    limits:
      # command delay, a whole number of control periods [s]; >= 0 and <= 10
      delay: 0.0
      # largest yaw moment magnitude (.inf: unlimited) [N m]; > 0
      tau_r_max: .inf
      # fastest change of the yaw moment (.inf: unlimited) [N m/s]; > 0
      tau_r_rate_max: .inf
      # largest surge force magnitude (.inf: unlimited) [N]; > 0
      tau_u_max: .inf
      # fastest change of the surge force (.inf: unlimited) [N/s]; > 0
      tau_u_rate_max: .inf
    model:
      # linear surge damping d11 [kg/s]; > 0
      d11: 70.0
      # linear sway damping d22 [kg/s]; > 0
      d22: 100.0
      # linear yaw damping d33 [kg m^2/s]; > 0
      d33: 50.0
      # surge inertia m11 (mass plus added mass) [kg]; > 0
      m11: 200.0
      # sway inertia m22 (mass plus added mass) [kg]; > 0
      m22: 250.0
      # yaw inertia m33 (moment of inertia plus added) [kg m^2]; > 0
      m33: 80.0
