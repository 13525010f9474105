# The simulated plant, lockstep, with the planner and the controller as its reader
# nodes (no recorder). run_sil.py writes the parameters of every run itself.
#
# Use: lib/ship_plant/plant_node --ros-args -r __ns:=/ship \
#          --params-file share/ship_plant/config/plant.yaml   (paths in the install space)
# Every parameter is read-only; units are in brackets.
/**/plant:
  ros__parameters:
    # subscribers of /clock to wait for before the first sample; >= 0
    clock_subscribers: 0
    # publishers of cmd_wrench to wait for (reader side); >= 0
    command_publishers: 1
    # realtime: zero thrust when the newest command is older than this [s]; > 0
    command_timeout: 0.5
    # control (odometry) rate [Hz]; > 0 and <= 1000
    control_rate: 50.0
    # simulated duration [s]; > 0
    duration: 450.0
    # subscribers of each environment/* topic to wait for; >= 0
    environment_subscribers: 0
    # rclpy executor that spins the node; one of events, single
    executor: events
    # lockstep or realtime; one of lockstep, realtime
    mode: lockstep
    # subscribers of odom to wait for before the first sample; >= 0
    odom_subscribers: 1
    # measurement aid: write a cProfile of the spin loop into this directory; empty: none
    profile_dir: ''
    # comma-separated names of the reader nodes whose word on sil/ready (their readers have matched) sample 0 waits for; empty: none
    ready_nodes: planner
    # realtime: log the jitter of the step period (|wall interval - period|, p50, p99) at the end
    report_timing: false
    # seed of the disturbances and the odometry noise; >= 0 and <= 2.14748e+09
    seed: 0
    # lockstep: end the run (exit 1) when no command has come for this long after a sample (wall time; start-up has startup_timeout) [s]; > 0
    stall_timeout: 30.0
    # how long the start-up gates may take [s]; > 0
    startup_timeout: 20.0
    # subscribers of plant/status to wait for; >= 0
    status_subscribers: 0
    # RK4 steps per control period; >= 1 and <= 1000
    substeps: 1
    # subscribers of thrusters/setpoint and thrusters/state to wait for; >= 0
    thruster_subscribers: 0
    # subscribers of odom/ground_truth to wait for; >= 0
    truth_subscribers: 0
    allocation:
      # what is kept when a thrust saturates; one of yaw_first, surge_first, weighted
      priority: yaw_first
      # weighted: weight of the surge force error [1/N]; > 0
      surge_weight: 1.0
      # weighted: weight of the yaw moment error [1/(N m)]; > 0
      yaw_weight: 1.0
    disturbance:
      # extra linear surge drag (the paper's drag test: 0.05) [kg/s]; >= 0
      drag_u: 0.0
      # extra linear sway drag (the paper's drag test: 0.05) [kg/s]; >= 0
      drag_v: 0.0
      # constant body-frame surge force [N]
      force_x: 0.0
      # constant body-frame sway force [N]
      force_y: 0.0
      # constant yaw moment [N m]
      moment_z: 0.0
      current:
        # amplitude of the slow sinusoidal speed variation [m/s]; >= 0 and <= 10
        amplitude: 0.0
        # direction the current flows towards, from +x to +y [rad]; >= -6.28319 and <= 6.28319
        direction: 0.0
        # period of the speed variation [s]; > 0
        period: 600.0
        # mean current speed [m/s]; >= 0 and <= 10
        speed: 0.0
        variation:
          # stationary standard deviation (0: off), in the unit of the quantity it varies; >= 0
          sigma: 0.0
          # correlation time [s]; > 0
          tau: 60.0
      wave_drift:
        # direction the force pushes towards, from +x to +y [rad]; >= -6.28319 and <= 6.28319
        direction: 0.0
        # mean drift force [N]; >= 0
        force: 0.0
        variation:
          # stationary standard deviation (0: off), in the unit of the quantity it varies; >= 0
          sigma: 0.0
          # correlation time [s]; > 0
          tau: 30.0
      wind:
        # yaw load coefficient N = 2 c_n u_w v_w [N s^2/m]; >= -10 and <= 10
        c_n: 0.01
        # surge load coefficient X = c_x V u_w [N s^2/m^2]; >= 0
        c_x: 0.04
        # sway load coefficient Y = c_y V v_w [N s^2/m^2]; >= 0
        c_y: 0.08
        # direction the wind blows towards, from +x to +y [rad]; >= -6.28319 and <= 6.28319
        direction: 0.0
        # mean wind speed [m/s]; >= 0 and <= 100
        speed: 0.0
        gust:
          # stationary standard deviation (0: off), in the unit of the quantity it varies; >= 0
          sigma: 0.0
          # correlation time [s]; > 0
          tau: 5.0
    initial_state:
      # heading (yaw), counter-clockwise from +x [rad]
      psi: 0.0
      # yaw rate [rad/s]
      r: 0.0
      # surge velocity [m/s]
      u: 0.0
      # sway velocity [m/s]
      v: 0.0
      # position along odom +x [m]
      x: 0.0
      # position along odom +y [m]
      y: 0.0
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
      # linear surge damping -X_u [kg/s]; >= 0
      d11: 70.0
      # linear sway damping -Y_v [kg/s]; >= 0
      d22: 100.0
      # linear sway damping by the yaw rate -Y_r [kg m/s]
      d23: 0.0
      # linear yaw damping by the sway -N_v [kg m/s]
      d32: 0.0
      # linear yaw damping -N_r [kg m^2/s]; >= 0
      d33: 50.0
      # surge inertia m11 = m - X_udot [kg]; > 0
      m11: 200.0
      # sway inertia m22 = m - Y_vdot [kg]; > 0
      m22: 250.0
      # sway-yaw inertia m23 = m32 = m x_g - Y_rdot [kg m]
      m23: 0.0
      # yaw inertia m33 = I_z - N_rdot [kg m^2]; > 0
      m33: 80.0
      # quadratic yaw damping -N_|r|r [kg m^2]; >= 0
      n_rr: 0.0
      # yaw damping -N_|r|v [kg m]
      n_rv: 0.0
      # yaw damping -N_|v|r [kg m]
      n_vr: 0.0
      # yaw damping -N_|v|v [kg]
      n_vv: 0.0
      # quadratic surge damping -X_|u|u [kg/m]; >= 0
      x_uu: 0.0
      # cubic surge damping -X_uuu [kg s/m^2]; >= 0
      x_uuu: 0.0
      # sway damping -Y_|r|r [kg m]
      y_rr: 0.0
      # sway damping -Y_|r|v (force per |r| v) [kg]
      y_rv: 0.0
      # sway damping -Y_|v|r (force per |v| r) [kg]
      y_vr: 0.0
      # quadratic sway damping -Y_|v|v [kg/m]; >= 0
      y_vv: 0.0
      cross_flow:
        # 2-D drag coefficient of the hull cross section (Hoerner; 0: off); >= 0 and <= 10
        cd: 0.0
        # density of the water [kg/m^3]; > 0
        density: 1025.0
        # draft of the hull [m]; > 0
        draft: 0.1
        # length of the hull between perpendiculars [m]; > 0
        length: 1.0
        # strips of the integral (midpoint rule); >= 1 and <= 200
        strips: 10
    odometry:
      # probability that a sample is lost; >= 0 and < 1
      dropout: 0.0
      # standard deviation of the heading [rad]; >= 0
      heading_sigma: 0.0
      # standard deviation of x and y [m]; >= 0
      position_sigma: 0.0
      # standard deviation of u and v [m/s]; >= 0
      velocity_sigma: 0.0
      # standard deviation of r [rad/s]; >= 0
      yaw_rate_sigma: 0.0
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
