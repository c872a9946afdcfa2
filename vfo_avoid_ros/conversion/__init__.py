"""Conversion between ROS messages and plain values.

``messages`` turns ROS messages into numpy values and back with the checks a trusted node
makes on its inputs; it reads messages by attribute, so the bag tools use the same
functions on decoded bag messages without rclpy. (The parameter files and every node's
parameters are the ``config`` room's.) No rclpy here: the nodes and the bag tools both
build on this room.
"""
