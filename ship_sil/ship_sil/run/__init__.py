"""Running a SIL: the command line, bring-up of the processes, the in-process mode, isolation.

The offline closed loop (``closed_loop``) runs the same cores without ROS.
"""
