"""The ROS 2 nodes of the package and their shared plumbing.

``controller`` (node ``vfo_controller``), ``drive_emulator`` (node ``mtv3_emulator``),
``scenario`` (node ``scenario``), ``recorder`` (MCAP bags through ``bag.writer``) and
``replay`` (a bag played back, or re-fed to a fresh controller) wrap the law, the plant and
the bag tools; ``params`` declares the parameter dataclasses as ROS parameters, ``qos``
holds the QoS profiles, ``runtime`` the main loop and ``graph`` runs the nodes in one
process in lockstep simulated time.
"""
