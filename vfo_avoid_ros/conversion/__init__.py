"""Conversion between ROS and plain values: messages, parameter files, node parameters.

``messages`` turns ROS messages into numpy values and back with the checks a trusted node
makes on its inputs; it reads messages by attribute, so the bag tools use the same
functions on decoded bag messages without rclpy. ``params_file`` reads a ROS 2
``--params-file`` YAML into an ``Experiment``; ``node_params`` holds the parameters of each
node that are not part of the law or the plant. No rclpy here: the nodes and the bag tools
both build on this room.
"""
