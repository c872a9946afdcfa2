"""The package's topics: relative names, message types, and which are latched.

One table for the nodes that publish them, the recorder that records them by default and
the replay that publishes them again (``nodes.qos`` turns the flags into QoS profiles;
``conversion.messages.message_class`` imports a type's class).
"""

from __future__ import annotations

from typing import Dict

#: relative topic name -> message type (``pkg/msg/Name``)
PACKAGE_TOPICS: Dict[str, str] = {
    'pose': 'geometry_msgs/msg/PoseStamped',
    'odom': 'nav_msgs/msg/Odometry',
    'ground_truth': 'nav_msgs/msg/Odometry',
    'ground_truth_state': 'std_msgs/msg/Float64MultiArray',
    'cmd_vel': 'geometry_msgs/msg/TwistStamped',
    'reference': 'nav_msgs/msg/Path',
    'obstacles': 'std_msgs/msg/Float64MultiArray',
    'wheel_velocities': 'std_msgs/msg/Float64MultiArray',
    'controller_state': 'std_msgs/msg/Float64MultiArray',
    'joint_states': 'sensor_msgs/msg/JointState',
    'obstacle_markers': 'visualization_msgs/msg/MarkerArray',
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}
#: published once with transient-local durability (late subscribers get them)
LATCHED_TOPICS = frozenset({'reference', 'obstacles', 'obstacle_markers'})
#: published best effort
BEST_EFFORT_TOPICS = frozenset({'/clock'})
