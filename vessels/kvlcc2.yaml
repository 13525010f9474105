# KVLCC2 (KRISO very large crude carrier 2), the 7 m model of the MMG standard method: one
# propeller with a rudder behind it.
name: kvlcc2
description: KVLCC2 tanker, 1:45.7 model, 7.0 m x 1.27 m, 3352 kg, one propeller and a rudder
length: 7.0
typical_speed: 1.179
hull:
  m11: 3605.89
  m22: 5927.79
  m33: 16700.61
  m23: 837.94
  d11: 0.0
  d22: 612.88
  d33: 4671.49
  d23: -1130.42
  d32: -871.65
  x_uu: 36.3055
nominal:
  speed: 1.179
limits:
  tau_u_max: 81.6
  tau_r_max: 212.0
thrusters:
  names: main
  kinds: rudder
  x: [-3.5]
  y: [0.0]
  angle: [0.0]
  k_ahead: [0.010889]
  k_astern: [0.010889]
  n_max: [98.02]
  n_min: [-98.02]
  deadband: [0.0]
  time_constant: [0.0]
  rate_max: [0.0]
  input_unit: rad/s
  angle_min: [-0.61087]
  angle_max: [0.61087]
  slew_rate: [0.27576]
  rudder_area: [0.0539]
  rudder_span: [0.345]
  rudder_lift_slope: [2.747]
  propeller_diameter: [0.216]
  wake_fraction: [0.40]
  thrust_deduction: [0.220]
  rudder_wake_ratio: [1.09]
  race_factor: [0.50]
  rudder_drag_deduction: [0.387]
  rudder_hull_factor: [0.312]
  rudder_hull_x: [-3.248]
  straightening: [0.5175]
  rudder_inflow_lever: [-4.97]
  water_density: 1025.0
allocation:
  priority: yaw_first
robust_gains:
  c: 2.0
  cr: 0.5
  guidance_gain: 0.02
  observer_gain: 0.5
  observer_gain_r: 0.3
  current_gain: 0.05
  yaw_rate_max: 0.04
source:
  reference: >-
    H. Yasukawa and Y. Yoshimura, Introduction of MMG standard method for ship maneuvering
    predictions, Journal of Marine Science and Technology 20:37-52, 2015: the KVLCC2 model
    (scale 1/45.7) of its tables of principal particulars, hull derivatives and propeller
    and rudder coefficients. Model: L_pp = 7.00 m, B = 1.27 m, d = 0.46 m, displacement
    3.27 m^3, x_G = 0.25 m ahead of midship, D_P = 0.216 m, H_R = 0.345 m,
    A_R = 0.0539 m^2; m'_x = 0.022, m'_y = 0.223, J'_z = 0.011; R'_0 = 0.022,
    Y'_v = -0.315, Y'_R = 0.083, N'_v = -0.137, N'_R = -0.049 (and the nonlinear
    X'_vv, X'_vr, X'_rr, X'_vvvv, Y'_vvv, Y'_vvr, Y'_vrr, Y'_rrr, N'_vvv, N'_vvr, N'_vrr,
    N'_rrr); t_P = 0.220, w_P0 = 0.40, K_T = 0.2931 - 0.2753 J - 0.1385 J^2; t_R = 0.387,
    a_H = 0.312, x'_H = -0.464, x'_R = -0.5, epsilon = 1.09, kappa = 0.50,
    l'_R = -0.710, gamma_R = 0.395 (beta_R < 0) and 0.640 (beta_R > 0),
    f_alpha = 2.747; approach speed U_0 = 1.179 m/s (15.5 kn at full scale), propeller
    10.4 rps, rudder rate 15.8 deg/s, turning tests at 35 deg. The rudder's force is the
    paper's (ship_core.rudder), as in Fossen, Handbook of Marine Craft Hydrodynamics and
    Motion Control, 2nd ed., 2021, section 9.5.1.
  url: https://doi.org/10.1007/s00773-014-0293-y
  notes: >-
    Non-dimensional values are made dimensional with rho = 1025 kg/m^3, L = 7 m,
    d = 0.46 m (forces by rho/2 L d U^2, moments by rho/2 L^2 d U^2, v' = v / U,
    r' = r L / U, m' and J' by rho/2 L^2 d and rho/2 L^4 d). Mass m = rho 3.27 = 3351.75 kg,
    m_x = 254.14 kg, m_y = 2576.04 kg, J_z = 6226.39 kg m^2, I_zG = m (0.25 L)^2 =
    10264.73 kg m^2 (the paper's radius of gyration), about midship: m11 = m + m_x,
    m22 = m + m_y, m23 = m x_G (the paper has no Y_rdot), m33 = I_zG + m x_G^2 + J_z.
    The MMG hull force is quadratic in U (derivatives times U v and U r), which this
    model class cannot hold: the linear derivatives are taken at U_0 = 1.179 m/s,
    d22 = -rho/2 L d U_0 Y'_v = 612.88 kg/s, d23 = -rho/2 L^2 d U_0 Y'_R = -1130.42,
    d33 = -rho/2 L^3 d U_0 N'_R = 4671.49; the paper's yaw equation has no Munk moment
    (it is in N'_v), this class has (m22 - m11) u v, so d32 = (-rho/2 L^2 d N'_v -
    (m22 - m11)) U_0 = -871.65 keeps the yaw moment per sway of the paper at U_0; surge
    x_uu = rho/2 L d R'_0 = 36.31 kg/m (exact on a straight course). The nonlinear hull
    terms, the speed dependence of the linear ones and the wake's change with the drift
    angle are dropped, so the file's turning circles are not the paper's and no test claims
    them. Propeller: T = k n|n|, n in rad/s, k = rho D_P^4 K_T(J_0) / (2 pi)^2 = 0.010889
    at the approach condition J_0 = U_0 (1 - w_P0) / (n D_P) = 0.3149 (K_T = 0.1927);
    the paper's point makes T = 46.50 N. n_max = 1.5 x 10.4 rps = 98.02 rad/s is this
    file's assumption (the paper gives the operating point, not the motor's limit), and so
    is k_astern = k_ahead (no astern curve is published); no lag (the paper holds n
    constant). Rudder at x_R = x'_R L = -3.5 m, x_H = -3.248 m, l_R = -4.97 m,
    gamma_R = 0.5175 the mean of the paper's two values (this model takes one), range
    +-35 deg = 0.61087 rad, slew 15.8 deg/s = 0.27576 rad/s. Limits: tau_u_max = (1 - t_P)
    k n_max^2 = 81.6 N, tau_r_max = 212 N m, the rudder's moment at 35 deg in the approach
    condition (ship_core.rudder: F_N = 57.6 N). The paper's operating point does not
    balance in this model: R_0 = rho/2 L d U_0^2 R'_0 = 50.5 N against (1 - t_P) T =
    36.3 N (a model tested at the ship's self-propulsion point is towed by the difference),
    so at 10.4 rps the file's ship sails at 1.00 m/s, not 1.179 m/s. Signs: the paper's
    axes are y to starboard and z down; in REP-103 the 3-DOF coefficients keep their sign
    and the rudder angle > 0 turns the ship to port.
