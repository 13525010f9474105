"""Foundation of the ship packages, without ROS: what the simulator and the boat share.

``model`` (eq. (4) of the paper and its inverse), ``config`` (typed, validated records),
``frames`` (REP-103/105 conventions), ``limits`` (actuator limits, plausibility bounds),
``reference`` (the reference sample), and the vessel's records: ``manoeuvring`` (the hull),
``thrusters``, ``rudder`` and ``allocation`` (its actuators and their allocation), ``vessel``.
Only the standard library is imported.
"""
