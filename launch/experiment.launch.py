"""Launch an experiment: scenario, MTV3 drive emulator and controller from one YAML file.

Usage::

    ros2 launch vfo_avoid_ros experiment.launch.py
    ros2 launch vfo_avoid_ros experiment.launch.py config:=/path/to/experiment5.yaml
    ros2 launch vfo_avoid_ros experiment.launch.py record:=true bag:=/tmp/exp1_bag

Launch arguments (``name:=value``):

``config``
    Experiment parameter file (default: the installed ``config/experiment1.yaml``). Its
    sections name the nodes: ``scenario``, ``mtv3_emulator``, ``vfo_controller`` and
    ``recorder``; the ``experiment`` and ``law`` sections are read by the ``vfo_avoid``
    tools only. The file is checked before any node starts
    (``config.params_file.load_experiment``): an unknown key or a bad value stops the
    launch with the reason.
``record``
    ``true`` also starts the recorder (an MCAP rosbag2 bag of every package topic).
``bag``
    The recorder's bag folder; empty: ``rosbag2_<date>-<time>`` in the working directory.
``namespace``
    Namespace of every node. The topics are relative, so a namespace separates robots;
    the file's sections then apply to the namespaced nodes.
``use_sim_time``
    Run on someone else's ``/clock`` (with ``clock_mode`` ``system``).
``clock_mode``
    The emulator's clock, in place of the file's (default ``system``: the wall clock,
    real time). ``paced`` and ``lockstep`` make the emulator own ``/clock``; the other
    nodes then use simulated time and, in ``lockstep``, the controller runs one step per
    pose (``trigger: pose``).
``lifecycle``
    ``true`` starts the managed controller (``controller_lifecycle``, a launch_ros
    LifecycleNode) in place of ``controller``.
``autostart``
    With ``lifecycle``: ``true`` (default) configures and then activates it through its
    lifecycle services; ``false`` leaves it unconfigured for a lifecycle manager.
``dds_transports``
    ``FASTDDS_BUILTIN_TRANSPORTS`` of every node (default ``UDPv4``; ``''``: Fast DDS's
    default, shared memory and UDPv4). On a busy machine, while other nodes joined the
    graph, the shared-memory transport stopped a process's publications for about 0.3 s
    (docs/robustness.md, "Stalls"). ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` forces
    shared memory whatever this says.

The nodes run until Ctrl-C; on SIGINT the controller sends a last zero command and the
recorder closes its bag.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare
from launch_ros.utilities import make_namespace_absolute, prefix_namespace
from vfo_avoid_ros.app.launch_actions import (
    controller_actions,
    middleware_env,
    TRANSPORTS_ARGUMENT,
)
from vfo_avoid_ros.config.nodes import (
    CLOCK_MODES,
    CONTROLLER_NODE,
    EMULATOR_NODE,
    RECORDER_NODE,
    SCENARIO_NODE,
)
from vfo_avoid_ros.config.params_file import load_experiment, namespaced_params_file

PACKAGE = 'vfo_avoid_ros'
#: launch argument -> (default, description)
ARGUMENTS = {
    'config': (PathJoinSubstitution([FindPackageShare(PACKAGE), 'config', 'experiment1.yaml']),
               'experiment parameter file (sections scenario, mtv3_emulator, vfo_controller, '
               'recorder)'),
    'record': ('false', 'true: also start the recorder (MCAP rosbag2 bag)'),
    'bag': ('', "recorder bag folder; '': rosbag2_<date>-<time> in the working directory"),
    'namespace': ('', 'namespace of every node (the topics are relative)'),
    'use_sim_time': ('false', "run on someone else's /clock (clock_mode system)"),
    'lifecycle': ('false', 'true: the managed controller (controller_lifecycle), configured '
                  'and activated at launch unless autostart is false'),
    'autostart': ('true', 'with lifecycle: configure and activate the controller at launch'),
    'clock_mode': ('system', "emulator clock: 'system' (real time), 'paced' or 'lockstep' "
                   '(the emulator owns /clock; the other nodes use simulated time)'),
    **TRANSPORTS_ARGUMENT,
}


def _flag(name, context):
    """Evaluate a true/false launch argument (true, false, 1 or 0)."""
    return IfCondition(LaunchConfiguration(name)).evaluate(context)


def _nodes(context):
    """Build the nodes from the evaluated arguments (the file is checked first)."""
    config = os.path.abspath(LaunchConfiguration('config').perform(context))
    load_experiment(config)  # ValueError names the first bad key or value
    clock_mode = LaunchConfiguration('clock_mode').perform(context)
    namespace = LaunchConfiguration('namespace').perform(context)
    full_namespace = make_namespace_absolute(prefix_namespace(
        context.launch_configurations.get('ros_namespace'), namespace or None))
    use_sim_time = _flag('use_sim_time', context)
    own_clock = clock_mode != 'system'
    sim = use_sim_time or own_clock
    params = namespaced_params_file(
        config, (SCENARIO_NODE, EMULATOR_NODE, CONTROLLER_NODE, RECORDER_NODE),
        full_namespace)

    env = middleware_env(LaunchConfiguration('dds_transports').perform(context))

    def node(executable, name, **overrides):
        return Node(package=PACKAGE, executable=executable, name=name, namespace=namespace,
                    parameters=[params, overrides], additional_env=env, output='screen')

    controller = {'use_sim_time': sim}
    if clock_mode == 'lockstep':
        controller['trigger'] = 'pose'
    nodes = [
        node('scenario', SCENARIO_NODE, use_sim_time=sim),
        node('drive_emulator', EMULATOR_NODE, use_sim_time=use_sim_time and not own_clock,
             clock_mode=ParameterValue(clock_mode, value_type=str)),
        *controller_actions(_flag('lifecycle', context), _flag('autostart', context),
                            name=CONTROLLER_NODE, namespace=namespace,
                            parameters=[params, controller], additional_env=env,
                            output='screen'),
    ]
    if _flag('record', context):
        recorder = {'use_sim_time': sim}
        bag = LaunchConfiguration('bag').perform(context)
        if bag:
            recorder['output'] = ParameterValue(os.path.abspath(bag), value_type=str)
        nodes.append(node('recorder', RECORDER_NODE, **recorder))
    return nodes


def generate_launch_description():
    """Declare the arguments; the nodes are built once they are known."""
    declared = [DeclareLaunchArgument(name, default_value=default, description=text)
                for name, (default, text) in ARGUMENTS.items() if name != 'clock_mode']
    declared.append(DeclareLaunchArgument(
        'clock_mode', default_value=ARGUMENTS['clock_mode'][0],
        description=ARGUMENTS['clock_mode'][1], choices=list(CLOCK_MODES)))
    return LaunchDescription(declared + [OpaqueFunction(function=_nodes)])
