"""Helper processes that the ROS benchmarks (benchmarks.ros) start beside the nodes.

- ``echo``: a bare rclpy node, pose in, command out: the floor of pose-to-command latency;
- ``load``: an obstacle list republished, and a listener of the controller's markers;
- ``tick_floor``: a bare loop sleeping to the control ticks: the floor of the jitter;
- ``tuned_controller``: the package's controller with other GC and GIL settings;
- ``contention``: busy processes, a churn of short ones and nodes joining the graph.

Each runs as ``python -m benchmarks.nodes.<name>`` from the repository root.
"""
