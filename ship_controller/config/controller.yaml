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
    # subscribers of controller/estimate to wait for (robust law only); >= 0
    estimate_subscribers: 0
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
    allocation:
      # what is kept when a thrust saturates; one of yaw_first, surge_first, weighted
      priority: yaw_first
      # weighted: weight of the surge force error [1/N]; > 0
      surge_weight: 1.0
      # weighted: weight of the yaw moment error [1/(N m)]; > 0
      yaw_weight: 1.0
    controller:
      # tracking law: paper (eq. (21)-(52)) or robust (current and force estimate, crab-angle reference); one of paper, robust
      law: paper
      robust:
        # with a yaw-moment limit, the surge correction counts as far as the bow points along the heading reference, cos(psi_e)^2 (false: fully, as the paper law); one of True, False
        align_surge: true
        # lead of the crab course where the water-relative path velocity turns faster than the ship can, in half-times of a pi turn within the yaw bounds (0: none); >= 0
        anticipation: 1.0
        # the approach speed as a multiple of the path speed (the larger of this and approach_speed); >= 0
        approach_ratio: 1.0
        # smallest speed at which a large position error is closed (guidance and surge) [m/s]; > 0
        approach_speed: 0.3
        # fastest surge astern through the water the law asks for [m/s]; >= 0
        astern_speed: 0.1
        # yaw-rate error gain c [1/s]; > 0
        c: 10.0
        # surge error gain c1 [1/s]; > 0
        c1: 10.0
        # cross-term gain c4 of f_u (52) [s/m^2]; >= 0
        c4: 1.0
        # pull k_theta of the crab course towards the guidance course [1/s]; >= 0
        course_gain: 1.0
        # largest course rate of the crab reference (keeps its sideslip below GAMMA_MAX) [rad/s]; > 0
        course_rate_max: 0.5
        # heading gain c_r [1/s]; > 0
        cr: 3.0
        # rate L_V at which the sway force estimate becomes the current estimate [1/s]; >= 0
        current_gain: 0.5
        # largest magnitude of the current estimate [m/s]; >= 0
        current_max: 2.0
        # kappa_g: the cross-track convergence rate of the guidance near the path [1/s]; >= 0
        guidance_gain: 0.05
        # largest magnitude I of the integral term iota [m/s]; >= 0
        integral_max: 0.2
        # integrate only while the position error is below [m]; > 0
        integral_radius: 0.5
        # position gain k (K = k I) [1/s]; > 0
        k: 0.03
        # position gain k1 (K1 = k1 I) [1/s]; >= 0
        k1: 0.01
        # integral gain k_i of the cross-track error (iota = I n on the path's left normal n, dI / dt = k_i X_e . n) [1/s^2]; >= 0
        ki: 0.0
        # weight q of z_v in V3 = V2 + (q z_v^2 + psi_e^2) / 2 (the paper: 1); the heading answers a sway error by q mu u z_v; > 0
        kv: 1.0
        # largest angle between the crab course and the path course; above pi/2 a current faster than the path is stemmed bow first, at or below pi/2 the ship never turns round and goes astern instead [rad]; > 0 and <= 3.14159
        max_crab: 3.141592653589793
        # eps: below this water-relative path speed the crab course rate is limited [m/s]; > 0
        min_water_speed: 0.02
        # bandwidth L of the surge and sway force observer [1/s]; >= 0
        observer_gain: 3.0
        # bandwidth L of the yaw moment observer [1/s]; >= 0
        observer_gain_r: 1.0
        # bandwidth of the state filter on the measured position and heading (.inf: none) [1/s]; > 0
        pose_filter: 2.0
        # largest rate at which the crab course turns towards the guidance course [rad/s]; > 0
        pull_max: 1.0
        # weight w_v of the position error in the sway virtual control, alpha_v = -w_v kappa s (R^T X_e)_2 (1: the paper; 0: the cross-track error is left to the guidance, whose convergence does not fade with speed); >= 0 and <= 1
        sway_position_weight: 0.0
        # bandwidth of the state filter on the measured velocities (.inf: none) [1/s]; > 0
        velocity_filter: 5.0
        # bound of the yaw acceleration the law asks for (0: 0.9 x the yaw moment limit over m33, or 30 rad/s^2 without a limit) [rad/s^2]; >= 0
        yaw_accel_max: 0.0
        # bound of the yaw rate the law asks for, used as given (0: the yaw moment limit over d33 and over the steady-turn damping N(u), or 3 rad/s without a limit) [rad/s]; >= 0
        yaw_rate_max: 0.0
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
    thrusters:
      # direction of each thrust, from +x towards +y [rad]
      angle: []
      # azimuth: largest direction of the thrust; rudder: largest rudder angle (0 for fixed; empty: no azimuth nor rudder) [rad]
      angle_max: []
      # azimuth: smallest direction of the thrust; rudder: smallest rudder angle (0 for fixed; empty: no azimuth nor rudder) [rad]
      angle_min: []
      # an input below this magnitude makes no thrust [input]
      deadband: []
      # unit of the input n (a propeller speed, or 1 for a normalised command); one of rad/s, rpm, 1
      input_unit: rad/s
      # thrust coefficient ahead, T = k n|n| for n >= 0 [N per input^2]
      k_ahead: []
      # thrust coefficient astern, T = k n|n| for n < 0 [N per input^2]
      k_astern: []
      # comma-separated kind of each thruster: fixed, azimuth (its direction is steered) or rudder (a propeller with a rudder behind it); empty: all fixed
      kinds: ''
      # largest input (ahead) [input]
      n_max: []
      # smallest input (astern, <= 0) [input]
      n_min: []
      # comma-separated names of the thrusters (empty: none, the wrench acts as commanded)
      names: ''
      # rudder: diameter D_P of the propeller ahead of it [m]
      propeller_diameter: []
      # rudder: kappa, how far the propeller race has sped up at the rudder (0: not at all, 1: fully) [1]
      race_factor: []
      # fastest change of the input (0: no limit) [input/s]
      rate_max: []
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
      time_constant: []
      # rudder: wake fraction w_P at the propeller, u_P = (1 - w_P) u [1]
      wake_fraction: []
      # rudder: density of the water [kg/m^3]; > 0
      water_density: 1025.0
      # position of each thruster ahead of the origin [m]
      x: []
      # position of each thruster to port of the origin [m]
      y: []
