# One sample of the reference trajectory, published by the planner once per control step.
#
# The reference is dynamically feasible for the underactuated ship model (paper eq. (4)):
# it satisfies the unactuated sway equation, and (tau_u, tau_r) is the open-loop feedforward
# that drives the nominal model exactly along it (paper eq. (20), corrected).
#
# Frames (REP-103/105): the pose is in header.frame_id (normally "odom", ENU, yaw about +z,
# counter-clockwise from +x); velocities and accelerations are in the ship's body frame
# base_link (FLU: x forward, y to port, z up).

std_msgs/Header header  # stamp: sim time t_k of this sample; frame_id: frame of the pose
uint64 step             # control step index k, t_k = t_0 + k * control period

# Reference pose in header.frame_id.
float64 x    # x_r: reference position along +x [m]
float64 y    # y_r: reference position along +y [m]
float64 yaw  # psi_r: reference heading, wrapped to (-pi, pi] [rad]

# Reference body-frame velocities.
float64 u  # u_r: surge velocity [m/s]
float64 v  # v_r: sway velocity [m/s]
float64 r  # r_r: yaw rate [rad/s]

# Their time derivatives.
float64 du  # du_r/dt: surge acceleration [m/s^2]
float64 dv  # dv_r/dt: sway acceleration [m/s^2]
float64 dr  # dr_r/dt: yaw acceleration [rad/s^2]

# Open-loop feedforward of the nominal model along the reference.
float64 tau_u  # tau_ur: surge force [N]
float64 tau_r  # tau_rr: yaw moment [N m]
