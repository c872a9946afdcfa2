"""The parameters of each node that belong neither to the law nor to the plant.

With ``config.params.ControllerParams``, ``config.drive.DriveParams`` and
``config.params.ScenarioParams`` these dataclasses are the one list of every node's
parameters: the nodes declare them (``nodes.params.ParameterSet``), the parameter-file
reader accepts exactly them (``config.params_file``) and docs/parameters.md is
generated from them (``app.docs``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Tuple, Type

from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.params import ControllerParams, ScenarioParams
from vfo_avoid_ros.config.schema import param
from vfo_avoid_ros.config.topics import PACKAGE_TOPICS

CONTROLLER_NODE = 'vfo_controller'
EMULATOR_NODE = 'mtv3_emulator'
SCENARIO_NODE = 'scenario'
RECORDER_NODE = 'recorder'

TRIGGERS = ('pose', 'timer')
POSE_SOURCES = ('pose', 'odometry', 'pose_with_covariance')
COMMAND_OUTPUTS = ('wheels', 'twist', 'both')
CLOCK_MODES = ('system', 'paced', 'lockstep')
COMPRESSIONS = ('none', 'zstd')
#: realtime_priority's default: SCHED_FIFO at ros2_control_node's thread_priority. With the
#: robot's other processes keeping the cores busy, the 45 Hz period's jitter p99 is above
#: 1 ms under normal scheduling and below it under SCHED_FIFO (benchmarks/results/ros.json)
REALTIME_PRIORITY = 50
#: command_phase's default [s]: above the 99.9th percentile of tick lateness plus step
#: (2.3 ms at most) measured in the jitter's graph with 10,000 obstacles under SCHED_FIFO
COMMAND_PHASE = 0.0025
#: max_path_poses' default: a Nav2 plan across a 1 km route on a 5 cm grid has 20,000
#: poses, 100 s sampled at 45 Hz 4,500. The input process prepares about 50,000 poses a
#: second with 100 obstacles (measured: 3,401 in 0.06 s, 50,001 in 0.9 s, 111,101 in 2 s;
#: the poses are read from the bytes, conversion.cdr_counts.path_arrays: through rclpy's
#: deserialization they took 10 s), so 50,000 come into force within about a second;
#: the bytes (72 per pose) only pass the executor's thread as one copy and one compare
MAX_PATH_POSES = 50_000
#: max_obstacles' default: the benchmark's perception list (10,000 rows at 10 Hz)
MAX_OBSTACLES = 10_000
#: parameters rclpy declares on every node itself
ROS_BUILTIN_PARAMETERS = frozenset({'use_sim_time', 'qos_overrides',
                                    'start_type_description_service'})


@dataclass(frozen=True)
class ControllerNodeParams:
    """Parameters of the controller node that are not controller gains."""

    frame_id: str = param('map', 'frame of obstacle_markers (the frame of pose and path)')
    trigger: str = param(
        'pose', "'pose': one control step per received pose, with a watchdog at "
        'control_rate that sends exact zeros once the pose is stale (lowest latency; '
        "lockstep simulation); 'timer': one step per 1/control_rate with the latest pose",
        choices=TRIGGERS, read_only=True)
    pose_source: str = param(
        'pose', "'pose': geometry_msgs/PoseStamped on pose (mocap, vision); 'odometry': "
        'nav_msgs/Odometry on odom (diff_drive_controller, robot_localization); '
        "'pose_with_covariance': geometry_msgs/PoseWithCovarianceStamped on pose (AMCL)",
        choices=POSE_SOURCES, read_only=True)
    expected_frame: str = param(
        '', "frame the poses must be in; '': the reference Path's frame. A pose in another "
        'frame is refused (no transform is applied)')
    expected_child_frame: str = param(
        'base_link', 'child_frame_id an Odometry must carry (the robot frame the pose is '
        "of); an Odometry of another child frame is refused; '': not checked")
    obstacles_frame: str = param(
        '', 'frame of the obstacle rows (std_msgs/Float64MultiArray has no header); a list '
        "in a frame the poses are not in is refused (no transform is applied); '': the "
        "reference Path's frame")
    no_pose_warning: float = param(
        3.0, 'no pose accepted this long after start (after configure for '
        'controller_lifecycle): one warning naming the pose topic and its publisher count, '
        'or why the poses that arrive are refused [s]', 0.1, 3600.0, read_only=True)
    log_period: float = param(
        5.0, 'each cause of a log line (a stop reason, a refused pose) is logged at most once '
        'per this period, the next line saying how many were held back [s]', 0.01, 3600.0,
        read_only=True)
    command_output: str = param(
        'wheels', "'wheels': std_msgs/Float64MultiArray [omega_R, omega_L] on "
        'wheel_velocities (ros2_control JointGroupVelocityController, joints [right, '
        "left]); 'twist': geometry_msgs/TwistStamped on cmd_vel (diff_drive_controller), "
        "v = u2 and w = u1 after the scaling of eq. (38-39); 'both'",
        choices=COMMAND_OUTPUTS, read_only=True)
    cmd_vel_frame_id: str = param('base_link', 'header frame of the cmd_vel TwistStamped')
    command_phase: float = param(
        COMMAND_PHASE, "'timer' trigger: each command is sent this long after its tick was "
        'due, not as soon as it is computed, so that the period between two commands does '
        "not vary with the executor's dispatch and the step's time (both vary by a "
        'millisecond); costs that much latency; at most half a period; not kept under '
        'use_sim_time; 0: at once [s]', 0.0, 0.1)
    markers_rate: float = param(
        2.0, 'most obstacle_markers per second [Hz]: markers of a list that comes sooner go '
        'out when the period is over, those of the newest list (as the publish_frequency of '
        "Nav2's costmaps: the markers of 10,000 obstacles cost their process a few ms of "
        'CPU and a viewer about 0.5 MB each)',
        0.01, 100.0)
    progress_monitor: bool = param(
        True, 'watch progress towards the reference as held (control.progress): the '
        "'progress' status on /diagnostics goes WARN, then ERROR with the reason, and the "
        'log says each change once')
    progress_distance: float = param(
        0.5, 'progress monitor: ||p - q_d|| must shrink by this much, or the robot move '
        'this far, ... [m] (Nav2: 0.5 m)',
        1e-3, 100.0)
    progress_timeout: float = param(
        10.0, '... within this time, else no progress: WARN at half of it, ERROR at it, '
        'and a FollowPath goal fails with FAILED_TO_MAKE_PROGRESS [s] (Nav2: 10 s)', 0.01,
        3600.0)
    progress_tracking_tolerance: float = param(
        0.05, 'progress monitor: closer than this to q_d the robot is on its reference and '
        'needs no progress [m]', 1e-4, 10.0)
    max_turn_in_place: float = param(
        6.283185307179586, 'progress monitor: a net turn on the spot (within 5 cm) beyond '
        'this is an ERROR, beyond half of it a WARN [rad]', 1e-3, 1000.0)
    stop_when_stuck: bool = param(
        False, 'progress monitor: send exact zeros while it reports ERROR (stop reason '
        "'stuck'), until a new reference (a new mission)")
    diagnostics_period: float = param(
        1.0, 'period of the DiagnosticArray on /diagnostics [s]', 0.05, 60.0,
        read_only=True)
    max_path_poses: int = param(
        MAX_PATH_POSES, 'most poses of a reference Path: a longer one is refused with an '
        'error before it is parsed (its pose count is read from the serialized header)',
        2, 10_000_000)
    max_obstacles: int = param(
        MAX_OBSTACLES, 'most rows of an obstacle list: a longer one is refused with an '
        'error before it is parsed (its length is read from the serialized header)',
        1, 10_000_000)
    realtime_priority: int = param(
        REALTIME_PRIORITY, 'SCHED_FIFO priority (1-99) of the thread that runs the control '
        'steps in the `controller` executable (50: as thread_priority of ros2_control_node); '
        '0: normal scheduling. Needs CAP_SYS_NICE or an rtprio limit (limits.conf); '
        'refused with one warning otherwise, and the node runs on under normal scheduling. '
        'The input thread runs one level below, the input process two levels below', 0,
        99, read_only=True)
    follow_path_action: str = param(
        'follow_path', 'name of the nav2_msgs/action/FollowPath server (where nav2_msgs is '
        "installed; nodes.follow_path); '': none", read_only=True)
    follow_path_feedback_rate: float = param(
        10.0, 'FollowPath feedback (distance_to_goal, speed) and goal checks per second [Hz]',
        0.1, 100.0, read_only=True)
    follow_path_time_limit: float = param(
        0.0, 'a FollowPath goal fails with CONTROLLER_TIMED_OUT when it is not done this long '
        "after its path's scheduled end, and with PATIENCE_EXCEEDED when the law sends no "
        'command (no pose, a stale pose, no obstacle list, ...) this long in a row [s]; '
        '0: no limit', 0.0, 1e6)


@dataclass(frozen=True)
class LifecycleParams:
    """Parameters of the managed controller (``controller_lifecycle``) only."""

    autostart: bool = param(
        False, 'configure and activate at start, without a lifecycle manager; false: wait '
        'for the lifecycle services (Nav2 lifecycle_manager, launch_ros LifecycleNode, '
        '`ros2 lifecycle set`)', read_only=True)


@dataclass(frozen=True)
class EmulatorNodeParams:
    """Parameters of the emulator node that are not drive parameters."""

    frame_id: str = param('map', 'frame of the published pose, odom and ground_truth')
    child_frame_id: str = param('base_link', 'child frame of odom and ground_truth')
    clock_mode: str = param(
        'system', "'system': node clock; 'paced': own /clock at real_time_factor; "
        "'lockstep': own /clock, advanced when the command for the last pose arrived",
        choices=CLOCK_MODES)
    real_time_factor: float = param(
        1.0, "'paced': simulated seconds per wall-clock second", 1e-3, 1e3)
    publish_clock: bool = param(
        True, "publish rosgraph_msgs/Clock on /clock in 'paced' and 'lockstep' modes")
    lockstep_timeout: float = param(
        1.0, "'lockstep': wall-clock time to wait for the command answering a pose before "
        'advancing without it [s]', 1e-3, 3600.0)
    pose_freeze: bool = param(
        False, 'fault: keep publishing the last pose (values and stamp) instead of new ones')


@dataclass(frozen=True)
class ScenarioNodeParams:
    """Parameters of the scenario node that are not part of the scenario."""

    frame_id: str = param('map', 'frame of the reference path')


@dataclass(frozen=True)
class RecorderParams:
    """Parameters of the recorder node."""

    output: str = param('', "bag folder; '' gives rosbag2's default name (rosbag2_<date>)",
                        read_only=True)
    topics: Tuple[str, ...] = param(
        tuple(PACKAGE_TOPICS), 'topics to record (relative names resolve in the node '
        'namespace)', items=str, read_only=True)
    compression: str = param('none', 'MCAP chunk compression', choices=COMPRESSIONS,
                             read_only=True)
    flush_period: float = param(
        0.5, 'a chunk closes and is fsynced at least this often: what a crash can lose [s]',
        1e-3, 3600.0, read_only=True)


#: node name -> its parameter dataclasses (law or plant first, then the node's own)
NODE_PARAMETERS: Dict[str, Tuple[Type, ...]] = {
    CONTROLLER_NODE: (ControllerParams, ControllerNodeParams, LifecycleParams),
    EMULATOR_NODE: (DriveParams, EmulatorNodeParams),
    SCENARIO_NODE: (ScenarioParams, ScenarioNodeParams),
    RECORDER_NODE: (RecorderParams,),
}
