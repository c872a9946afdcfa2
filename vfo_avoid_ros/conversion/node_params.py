"""The parameters of each node that belong neither to the law nor to the plant.

With ``control.params.ControllerParams``, ``plant.params.DriveParams`` and
``control.params.ScenarioParams`` these dataclasses are the one list of every node's
parameters: the nodes declare them (``nodes.params.ParameterSet``), the parameter-file
reader accepts exactly them (``conversion.params_file``) and the README's tables are
generated from them (``app.docs``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Tuple, Type

from vfo_avoid_ros.control.params import ControllerParams, ScenarioParams
from vfo_avoid_ros.control.schema import param
from vfo_avoid_ros.conversion.topics import PACKAGE_TOPICS
from vfo_avoid_ros.plant.params import DriveParams

CONTROLLER_NODE = 'vfo_controller'
EMULATOR_NODE = 'mtv3_emulator'
SCENARIO_NODE = 'scenario'
RECORDER_NODE = 'recorder'

TRIGGERS = ('timer', 'pose')
CLOCK_MODES = ('system', 'paced', 'lockstep')
COMPRESSIONS = ('none', 'zstd')
#: parameters rclpy declares on every node itself
ROS_BUILTIN_PARAMETERS = frozenset({'use_sim_time', 'qos_overrides',
                                    'start_type_description_service'})


@dataclass(frozen=True)
class ControllerNodeParams:
    """Parameters of the controller node that are not controller gains."""

    frame_id: str = param('map', 'frame of obstacle_markers (the frame of pose and path)')
    trigger: str = param(
        'timer', "'timer': one control step per 1/control_rate with the latest pose; "
        "'pose': one step per received pose (lockstep simulation)", choices=TRIGGERS)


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
    CONTROLLER_NODE: (ControllerParams, ControllerNodeParams),
    EMULATOR_NODE: (DriveParams, EmulatorNodeParams),
    SCENARIO_NODE: (ScenarioParams, ScenarioNodeParams),
    RECORDER_NODE: (RecorderParams,),
}
