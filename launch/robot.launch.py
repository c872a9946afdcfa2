"""Launch the controller alone, on a real robot: odometry in, TwistStamped out.

Usage::

    ros2 launch vfo_avoid_ros robot.launch.py
    ros2 launch vfo_avoid_ros robot.launch.py params_file:=/path/to/my_robot.yaml
    ros2 launch vfo_avoid_ros robot.launch.py odom_topic:=/odometry/filtered
    ros2 launch vfo_avoid_ros robot.launch.py lifecycle:=true autostart:=false  # Nav2

The default ``params_file`` is the installed ``config/robot.yaml``: ``pose_source:
odometry``, ``command_output: twist`` and ``trigger: pose`` (one step per odometry
message), with a TurtleBot-class wheel radius, track and wheel speed limit as example
values: replace them with your robot's. Its ``vfo_controller`` section is checked before
the node starts. The reference (nav_msgs/Path, time-stamped) and the obstacles
(std_msgs/Float64MultiArray rows [x, y, r, R]) come from a planner, or from the
``scenario`` node, in the frame of the odometry.

Arguments (topic remaps; a relative name resolves in ``namespace``):

``params_file``             controller parameters (section ``vfo_controller``)
``odom_topic``              odom:=..., nav_msgs/Odometry (default
                            ``/diff_drive_controller/odom``, ros2_controllers'
                            diff_drive_controller; a TurtleBot 4 or Create 3: ``/odom``,
                            robot_localization: ``/odometry/filtered``)
``cmd_vel_topic``           cmd_vel:=..., geometry_msgs/TwistStamped (default
                            ``/diff_drive_controller/cmd_vel``, ros2_controllers'
                            diff_drive_controller)
``pose_topic``              pose:=..., for ``pose_source`` ``pose`` or
                            ``pose_with_covariance`` (mocap, AMCL)
``wheel_velocities_topic``  wheel_velocities:=..., for ``command_output`` ``wheels``
``reference_topic``         reference:=... (nav_msgs/Path)
``obstacles_topic``         obstacles:=... (std_msgs/Float64MultiArray)
``namespace``               the node's namespace
``use_sim_time``            run on /clock
``lifecycle``               true: the managed node (``controller_lifecycle``), a launch_ros
                            LifecycleNode (default false: ``controller``)
``autostart``               with ``lifecycle``: configure and activate it through its
                            lifecycle services (default true); false leaves it
                            unconfigured for Nav2's lifecycle_manager
``dds_transports``          FASTDDS_BUILTIN_TRANSPORTS of the node (default ``UDPv4``:
                            Fast DDS's shared-memory transport stalled publishing for
                            about 0.3 s when nodes joined a busy machine's graph,
                            docs/robustness.md; ``''``: Fast DDS's default)

The odometry's ``child_frame_id`` must be ``expected_child_frame`` (``base_link``), and
the Path and the obstacles must be in the odometry's frame (``odom``): no transform is
applied (docs/interfaces.md, "Frames").

Wheel velocities straight to ros2_control: ``config/ros2_control_wheels.yaml`` sets up a
``velocity_controllers/JointGroupVelocityController`` with joints
``[right_wheel_joint, left_wheel_joint]``, the order of ``wheel_velocities``
([omega_R, omega_L]). Give the controller ``command_output: wheels`` (and a pose source)
and remap ``wheel_velocities_topic:=/wheel_velocity_controller/commands``. That
controller has no command timeout: this node's watchdog sends zeros when the pose is
stale and on Ctrl-C, but a killed node leaves the wheels at the last command.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare
from launch_ros.utilities import make_namespace_absolute, prefix_namespace
from vfo_avoid_ros.app.launch_actions import (
    controller_actions,
    middleware_env,
    TRANSPORTS_ARGUMENT,
)
from vfo_avoid_ros.config.nodes import CONTROLLER_NODE
from vfo_avoid_ros.config.params_file import namespaced_params_file, node_values
import yaml

PACKAGE = 'vfo_avoid_ros'
#: the controller's topic -> the launch argument that remaps it, and its default
REMAPS = {
    'odom': ('odom_topic', '/diff_drive_controller/odom'),
    'cmd_vel': ('cmd_vel_topic', '/diff_drive_controller/cmd_vel'),
    'pose': ('pose_topic', 'pose'),
    'wheel_velocities': ('wheel_velocities_topic', 'wheel_velocities'),
    'reference': ('reference_topic', 'reference'),
    'obstacles': ('obstacles_topic', 'obstacles'),
}
#: launch argument -> (default, description)
ARGUMENTS = {
    'params_file': (PathJoinSubstitution([FindPackageShare(PACKAGE), 'config', 'robot.yaml']),
                    'controller parameters (section vfo_controller)'),
    **{arg: (default, f'remap {topic}:=...') for topic, (arg, default) in REMAPS.items()},
    'namespace': ('', 'namespace of the controller'),
    'use_sim_time': ('false', 'run on /clock'),
    'lifecycle': ('false', 'true: the managed controller (controller_lifecycle)'),
    'autostart': ('true', 'with lifecycle: configure and activate it at launch (false: '
                  'leave it to a lifecycle manager)'),
    **TRANSPORTS_ARGUMENT,
}


def _nodes(context):
    """Build the controller node from the evaluated arguments (its section checked first)."""
    params_file = os.path.abspath(LaunchConfiguration('params_file').perform(context))
    with open(params_file, encoding='utf-8') as f:
        node_values(yaml.safe_load(f) or {}, CONTROLLER_NODE)  # ValueError names the key
    namespace = LaunchConfiguration('namespace').perform(context)
    full_namespace = make_namespace_absolute(prefix_namespace(
        context.launch_configurations.get('ros_namespace'), namespace or None))
    use_sim_time, lifecycle, autostart = (
        IfCondition(LaunchConfiguration(flag)).evaluate(context)
        for flag in ('use_sim_time', 'lifecycle', 'autostart'))
    return controller_actions(
        lifecycle, autostart, name=CONTROLLER_NODE, namespace=namespace,
        parameters=[namespaced_params_file(params_file, (CONTROLLER_NODE,), full_namespace),
                    {'use_sim_time': use_sim_time}],
        remappings=[(topic, LaunchConfiguration(arg)) for topic, (arg, _) in REMAPS.items()],
        additional_env=middleware_env(LaunchConfiguration('dds_transports').perform(context)),
        output='screen')


def generate_launch_description():
    """Declare the arguments; the node is built once they are known."""
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=text)
         for name, (default, text) in ARGUMENTS.items()] + [OpaqueFunction(function=_nodes)])
