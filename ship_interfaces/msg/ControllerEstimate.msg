# State of the robust tracking law's estimator at one control step (controller.law: robust).
#
# Published on controller/estimate with the same stamp as the command it belongs to, one
# message per command, so that a bag shows what the law believed about the water when it
# made every command (ship_controller/robust.py: EstimatorState and CrabReference). It is
# the state after that command: when the law did not run for it (a refused odometry sample,
# a law that failed, a watchdog's zero command: see the diagnostics' status of the same
# stamp) the state is the one held from the last command the law made. Vectors are in the
# odom frame (ENU), body-frame quantities in base_link (FLU).

std_msgs/Header header  # stamp: time of the odometry sample it belongs to; frame_id: odom
uint64 step             # control step index k of the reference of the command

# Current estimate V_hat (the water's velocity over ground): what needs a crab angle.
float64 current_x  # along odom +x [m/s]
float64 current_y  # along odom +y [m/s]

# Force and moment estimates b_hat: what the observer has not explained by the current (only
# the sway force becomes current; a surge force stays a force and is answered by thrust).
float64 bias_u  # surge force estimate b_hat_u [N]
float64 bias_v  # sway force estimate b_hat_v [N]
float64 bias_r  # yaw moment estimate b_hat_r [N m]

# Integral term iota of the position error (d iota / dt = k_i X_e, bounded, anti-windup).
float64 integral_x  # along odom +x [m/s]
float64 integral_y  # along odom +y [m/s]

# Offsets of the crab reference from the planner's reference, integrated by the law.
float64 course_offset    # d_theta: crab course minus the path's course, wrapped [rad]
float64 sideslip_offset  # d_gamma: crab sideslip minus the planner's sideslip [rad]

# The state filter: the measured odometry filtered with the model (what the law used).
float64 filter_x    # position along odom +x [m]
float64 filter_y    # position along odom +y [m]
float64 filter_yaw  # heading, wrapped to (-pi, pi] [rad]
float64 filter_u    # surge velocity over ground, base_link +x [m/s]
float64 filter_v    # sway velocity over ground, base_link +y [m/s]
float64 filter_r    # yaw rate [rad/s]

# The water-relative (crab) reference the command tracked; NaN before the law's first
# command.
float64 crab_yaw  # psi_c: crab heading, wrapped to (-pi, pi] [rad]
float64 crab_u    # u_w: surge through the water [m/s] (negative: astern)
float64 crab_v    # v_w: sway through the water [m/s]
float64 crab_r    # r_c: yaw rate [rad/s]
float64 crab_du   # du_w/dt: surge acceleration through the water [m/s^2]
float64 crab_dv   # dv_w/dt: sway acceleration through the water [m/s^2]
float64 crab_r_ff  # r_c without the guidance pull (its rate is the crab's yaw accel.) [rad/s]
float64 water_x   # W: water-relative path velocity along odom +x [m/s]
float64 water_y   # W: water-relative path velocity along odom +y [m/s]
float64 course_offset_rate    # d_theta/dt: rate of course_offset for the next step [rad/s]
float64 sideslip_offset_rate  # d_gamma/dt: rate of sideslip_offset for the next step [rad/s]
float64 course_pull  # the guidance's share of the crab course rate d_theta/dt [rad/s]
bool sector          # the guidance course lay beyond max_crab from the path's course and was
                     # held there (only with max_crab <= pi/2: no turning round)

bool integrating  # true when the integral was integrated at this step (position error below
                  # integral_radius, k_i > 0, the previous command not saturated)
