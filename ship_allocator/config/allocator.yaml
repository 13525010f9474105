# The boat-side thrust allocator with the Otter USV's two propellers (vessels/otter.yaml).
# For another boat, copy this file and set its thrusters (one value per thruster).
#
# Use: lib/ship_allocator/allocator_node --ros-args -r __ns:=/ship \
#          --params-file share/ship_allocator/config/allocator.yaml   (paths in the install space)
# Every parameter is read-only; units are in brackets.
/**/allocator:
  ros__parameters:
    # rclpy executor that spins the node; one of events, single
    executor: events
    # what each thruster is sent: its thrust [N] on thrusters/<name>/thrust, or a normalised command in [-1, 1] on thrusters/<name>/command; one of thrust, normalised
    output: thrust
    # measurement aid: write a cProfile of the spin loop into this directory; empty: none
    profile_dir: ''
    allocation:
      # what is kept when a thrust saturates; one of yaw_first, surge_first, weighted
      priority: yaw_first
      # weighted: weight of the surge force error [1/N]; > 0
      surge_weight: 1.0
      # weighted: weight of the yaw moment error [1/(N m)]; > 0
      yaw_weight: 1.0
    thrusters:
      # direction of each thrust, from +x towards +y [rad]
      angle: [0.0, 0.0]
      # azimuth: largest direction of the thrust; rudder: largest rudder angle (0 for fixed; empty: no azimuth nor rudder) [rad]
      angle_max: []
      # azimuth: smallest direction of the thrust; rudder: smallest rudder angle (0 for fixed; empty: no azimuth nor rudder) [rad]
      angle_min: []
      # an input below this magnitude makes no thrust [input]
      deadband: [0.0, 0.0]
      # unit of the input n (a propeller speed, or 1 for a normalised command); one of rad/s, rpm, 1
      input_unit: rad/s
      # thrust coefficient ahead, T = k n|n| for n >= 0 [N per input^2]
      k_ahead: [0.01108, 0.01108]
      # thrust coefficient astern, T = k n|n| for n < 0 [N per input^2]
      k_astern: [0.006445, 0.006445]
      # comma-separated kind of each thruster: fixed, azimuth (its direction is steered) or rudder (a propeller with a rudder behind it); empty: all fixed
      kinds: ''
      # largest input (ahead) [input]
      n_max: [103.9, 103.9]
      # smallest input (astern, <= 0) [input]
      n_min: [-101.7, -101.7]
      # comma-separated names of the thrusters (empty: none, the wrench acts as commanded)
      names: port,starboard
      # rudder: diameter D_P of the propeller ahead of it [m]
      propeller_diameter: []
      # rudder: kappa, how far the propeller race has sped up at the rudder (0: not at all, 1: fully) [1]
      race_factor: []
      # fastest change of the input (0: no limit) [input/s]
      rate_max: [0.0, 0.0]
      # rudder: its lateral area A_R (0 for the other kinds) [m^2]
      rudder_area: []
      # rudder: steering resistance deduction t_R, X_R = -(1 - t_R) F_N sin(delta) [1]
      rudder_drag_deduction: []
      # rudder: a_H, the lateral force the rudder induces on the hull over its own [1]
      rudder_hull_factor: []
      # rudder: x_H, where that induced hull force acts [m]
      rudder_hull_x: []
      # rudder: l_R, the effective x of the rudder in the lateral inflow [m]
      rudder_inflow_lever: []
      # rudder: slope f_alpha of its normal force coefficient, F_N = rho/2 A_R U_R^2 f_alpha sin(alpha_R) [1/rad]
      rudder_lift_slope: []
      # rudder: its span H_R (the propeller covers D / H_R of it) [m]
      rudder_span: []
      # rudder: epsilon = (1 - w_R) / (1 - w_P), the wake at the rudder over the wake at the propeller [1]
      rudder_wake_ratio: []
      # azimuth and rudder: fastest turn of the angle (0: no limit) [rad/s]
      slew_rate: []
      # rudder: flow straightening gamma_R of the lateral inflow, v_R = -gamma_R (v + l_R r) [1]
      straightening: []
      # rudder: thrust deduction t_P of the propeller, surge force (1 - t_P) T [1]
      thrust_deduction: []
      # first-order lag of the propeller (0: none) [s]
      time_constant: [0.1, 0.1]
      # rudder: wake fraction w_P at the propeller, u_P = (1 - w_P) u [1]
      wake_fraction: []
      # rudder: density of the water [kg/m^3]; > 0
      water_density: 1025.0
      # position of each thruster ahead of the origin [m]
      x: [0.0, 0.0]
      # position of each thruster to port of the origin [m]
      y: [0.395, -0.395]
