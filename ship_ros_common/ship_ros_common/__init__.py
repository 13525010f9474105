"""ROS plumbing shared by the ship nodes, one module per concern.

``topics`` (names and QoS), ``stamps`` (sample stamps in integer nanoseconds),
``conversions`` and ``reference_messages`` (standard messages to and from the planar state,
the command and the reference), ``cdr`` (their serialized byte layouts), ``parameters``
(typed parameters with descriptors from the configuration records), ``startup`` (the
start-up handshake), ``runner`` (the common main() of every node), ``timing`` (wall-clock
reports). No module here makes a Node of its own.
"""
