"""The ROS 2 nodes of the package and their shared plumbing.

``controller`` (node ``vfo_controller``), ``drive_emulator`` (node ``mtv3_emulator``) and
``scenario`` (node ``scenario``) wrap the pure-numpy core; ``params`` turns the core's
parameter dataclasses into declared ROS parameters, ``convert`` maps messages to numpy,
``qos`` holds the QoS profiles and ``graph`` runs all three nodes in one process in
lockstep simulated time.
"""
