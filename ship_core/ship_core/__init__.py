"""Foundation of the ship packages, without ROS: what the simulator and the boat share.

``model`` (eq. (4) of the paper and its inverse), ``config`` (typed, validated records),
``frames`` (REP-103/105 conventions), ``limits`` (actuator limits, plausibility bounds),
``reference`` (the reference sample). Only the standard library is imported.
"""
