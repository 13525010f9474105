# The planner on a vessel: the reference starts at the vessel's first odometry and
# follows the node clock (mode external). A SIL run (run_sil.py) sets mode, ready_nodes
# and the subscriber counts itself.
#
# Use: lib/ship_planner/planner_node --ros-args -r __ns:=/ship \
#          --params-file share/ship_planner/config/planner.yaml   (paths in the install space)
# Every parameter is read-only; units are in brackets.
#
# A route instead of the sinusoid (docs/missions.md): path.kind waypoints (or survey) declares
# its own keys, e.g.
#     duration: 400.0              # at most the route's arrival plus 10 s (it stops there)
#     path:
#       kind: waypoints
#       frame: local               # or geodetic, with datum_lat, datum_lon
#       points: [0.0, 0.0, 200.0, 0.0, 200.0, 150.0]
#       speed: 1.0                 # [m/s]
#       turn_radius: 10.0          # [m] smallest radius of curvature in a turn
#       waypoint_tolerance: 5.0    # [m] how near the route must pass every waypoint
#       turn: fly_by               # or fly_over: through each waypoint, then the turn
#       fly_over: [2.0]            # waypoints (from 1) flown over whatever turn says
#       fly_by: []                 # waypoints (from 1) flown by whatever turn says
#       stop_rate: 0.2             # [1/s] speed decay of the stop; below d22 / m22
#     reference_initial:
#       equilibrium: true
/**/planner:
  ros__parameters:
    # reference rate [Hz]; > 0 and <= 1000
    control_rate: 50.0
    # duration of the reference [s]; > 0
    duration: 450.0
    # rclpy executor that spins the node; one of events, single
    executor: events
    # steps published ahead of /clock; >= 1 and <= 100000
    lookahead: 50
    # lockstep or realtime (follow /clock), external (start at the first odometry, follow the node clock); one of lockstep, realtime, external
    mode: external
    # external: how long to wait for the first odometry [s]; > 0
    odom_timeout: 30.0
    # time between the poses of reference_path (published once per run) [s]; > 0
    path_spacing: 0.5
    # measurement aid: write a cProfile of the spin loop into this directory; empty: none
    profile_dir: ''
    # subscribers of reference to wait for before the first sample; >= 0
    reference_subscribers: 1
    # subscribers of planner/status (routes only) to wait for before the first sample; >= 0
    status_subscribers: 0
    # RK4 steps per control period; >= 1 and <= 1000
    substeps: 1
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
    path:
      # amplitude of the sine along +y [m]; >= 0
      amplitude: 10.0
      # kind of path; one of sinusoid, line, circle, waypoints, survey
      kind: sinusoid
      # angular frequency of the sine [rad/s]; >= 0
      omega: 0.03
      # speed along +x [m/s]; > 0
      speed_x: 0.03
      # x at t = 0 [m]
      x0: 0.0
      # y at t = 0 [m]
      y0: 0.0
    reference_initial:
      # start in sway equilibrium (gamma rate 0); ignores u_r, v_r
      equilibrium: false
      # initial reference surge velocity u_r(0) [m/s]; > 0
      u_r: 0.3
      # initial reference sway velocity v_r(0); u_r^2 + v_r^2 must equal v_p(0)^2, eq. (11) [m/s]
      v_r: 0.03
