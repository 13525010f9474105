# Internal state of the backstepping tracking controller at one control step.
#
# Published with the same stamp as the command it explains, so that a bag shows why every
# command was what it was. Error coordinates follow the paper (eqs. (21), (32), (46));
# position errors are expressed in the odom frame, velocity errors in the body frame.

std_msgs/Header header  # stamp: time of the odometry it answers (see status); frame_id: odom
uint64 step             # control step index k of the reference that was tracked

float64 x_e    # x - x_r: position error along odom +x [m]
float64 y_e    # y - y_r: position error along odom +y [m]
float64 psi_e  # psi - psi_r, wrapped to (-pi, pi] [rad]
float64 z_u    # u_e - alpha_u: surge backstepping error [m/s]
float64 z_v    # v_e - alpha_v: sway backstepping error [m/s]
float64 z_r    # r_e - alpha_r: yaw-rate backstepping error [rad/s]
float64 v4     # Lyapunov function V4 of the error system [m^2, mixed units as in the paper]

float64 tau_u  # surge force asked for by the control law, before any limit [N]
float64 tau_r  # yaw moment asked for by the control law, before any limit [N m]
bool saturated  # true when a configured actuator limit clipped the published command

# Why the command is what it is. Every status but OK is zero thrust. A watchdog command
# (STALE_*) is stamped with the controller's clock when it was sent, and its error fields are
# NaN. REFUSED_ODOMETRY answers the odometry sample of its stamp, error fields NaN. LAW_FAILED
# is stamped like OK; its error fields are what the law computed (NaN when it raised).
uint8 STATUS_OK=0                # the law's command for this odometry/reference pair
uint8 STATUS_STALE_ODOMETRY=1    # watchdog: no odometry for longer than stale_timeout
uint8 STATUS_STALE_REFERENCE=2   # watchdog: no usable reference for longer than stale_timeout
uint8 STATUS_REFUSED_ODOMETRY=3  # lockstep: this odometry sample was refused (not finite or
                                 # not physically possible); answered at once, unpaired
uint8 STATUS_LAW_FAILED=4        # the law gave no usable command for this pair (an arithmetic
                                 # error, or a command not finite or beyond 1e9)
uint8 status  # one of the STATUS_* values above
