# The twin hull's parameters (twin_hull_plant/hull.py, HullParams). Use:
#   lib/twin_hull_plant/twin_hull_plant --ros-args -r __ns:=/ship \
#       --params-file share/twin_hull_plant/config/twin_hull_plant.yaml -p scenario:=FILE
/**/twin_hull_plant:
  ros__parameters:
    # surge, sway, yaw inertia with added mass [kg], [kg], [kg m^2]
    m11: 200.0
    m22: 250.0
    m33: 80.0
    # linear damping [kg/s], [kg/s], [kg m^2/s]
    d11: 70.0
    d22: 100.0
    d33: 50.0
    # quadratic damping [kg/m], [kg/m], [kg m^2]
    d11q: 20.0
    d22q: 40.0
    d33q: 10.0
    # lateral offset of each propeller from the centre line [m]
    half_spacing: 0.5
    # largest thrust of one propeller ahead and astern [N]
    ahead_max: 100.0
    astern_max: 70.0
    # RK4 steps per control period
    substeps: 4
    # lockstep or realtime
    mode: lockstep
    # subscribers of odom and /clock, publishers of cmd_wrench to wait for before sample 0
    odom_subscribers: 1
    clock_subscribers: 1
    command_publishers: 1
    # how long the start-up may take [s]
    startup_timeout: 30.0
    # realtime: zero thrust once the newest command is older than this [s]
    command_timeout: 0.5
    # break the contract on purpose (tests): none, double, skip, stop, off_grid, no_clock,
    # exit, no_clock_publisher; at sample fault_at
    fault: none
    fault_at: 100
