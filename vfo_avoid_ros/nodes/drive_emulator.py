"""``drive_emulator`` executable, node ``mtv3_emulator``: the robot and its pose sensor.

Runs the plant that ``plant`` names (plant.simulator.make_drive): plant.drive.Mtv3Drive
(radio link with delay and frame loss, 512 Hz PI wheel loops, DC motors, unicycle pose,
the command watchdog ``command_timeout``), or plant.diff_drive.DiffDrive (a generic robot
under diff_drive_controller: body limits, lag, a cmd_vel timeout against the command
stamp), and plant.vision.VisionSensor (the camera, or the odometry at its rate), as a
standard diff-drive robot would appear on ROS:

Subscribes, whichever arrives:
  ``wheel_velocities`` std_msgs/Float64MultiArray [omega_R, omega_L] rad/s (what
                       ros2_control's JointGroupVelocityController takes; other lengths
                       and NaN/inf are refused);
  ``cmd_vel``          geometry_msgs/TwistStamped (v = linear.x, w = angular.z, as
                       diff_drive_controller takes it; ``mtv3``: a stamp older than
                       command_timeout is ignored; ``diff_drive``: the plant judges the
                       stamp's age at every update and brakes to zero past the timeout,
                       as diff_drive_controller does).
  ``obstacles``        the scene, for the ground truth.
Publishes:
  ``pose``             geometry_msgs/PoseStamped, the camera's measurement (stamp = capture
                       time) at the vision rate, with its noise, latency and drops;
  ``odom``             nav_msgs/Odometry, the same measurement with the wheel twist
                       (child frame ``child_frame_id``);
  ``joint_states``     sensor_msgs/JointState of the two wheels;
  ``ground_truth``     nav_msgs/Odometry, the true pose at every vision event;
  ``ground_truth_state`` the drive-rate truth so far (true minimum clearance, Delta
                       entries and steps: conversion.messages.TRUTH_FIELDS).

``clock_mode``:

``system``   the node clock (wall clock, or /clock of someone else under use_sim_time);
             a timer at vision_rate captures and publishes poses.
``paced``    the emulator owns /clock: simulated time starts at 0 and advances at
             ``real_time_factor`` times the wall clock.
``lockstep`` the emulator owns /clock: it publishes the pose(s) of the next vision event
             and advances only when a command answered each of them (a controller with
             trigger 'pose'), or after ``lockstep_timeout`` wall-clock seconds. Each
             command enters the link at the release time of its pose, as in
             plant.simulator.simulate: the runs are deterministic and the same.

The node wires its collaborators: nodes.emulator_plant (the running drive and camera),
nodes.emulator_clock (the clock modes), nodes.emulator_commands (the command input),
nodes.emulator_sensors (pose, odom, joint_states) and nodes.emulator_truth (the scene of
the ground truth, ground_truth, ground_truth_state).

Parameters: every DriveParams field (link and camera fault rates live, the rest fixed at
start-up), ``frame_id``, ``child_frame_id``, ``clock_mode``, ``real_time_factor``,
``publish_clock``, ``lockstep_timeout`` and the fault ``pose_freeze`` (republish the last
pose, stamp included, instead of new ones).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any, List, Optional

from rclpy.node import Node
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.nodes import EMULATOR_NODE, EmulatorNodeParams
from vfo_avoid_ros.control.wheels import wheels_to_unicycle
from vfo_avoid_ros.nodes.emulator_clock import ClockDriver
from vfo_avoid_ros.nodes.emulator_commands import CommandInput
from vfo_avoid_ros.nodes.emulator_plant import EmulatorPlant
from vfo_avoid_ros.nodes.emulator_sensors import JOINT_NAMES, SensorOutputs
from vfo_avoid_ros.nodes.emulator_truth import ObstacleTruth, TruthOutputs
from vfo_avoid_ros.nodes.params import ParameterSet
from vfo_avoid_ros.nodes.runtime import run_node
from vfo_avoid_ros.plant.vision import VisionSensor

__all__ = ['EmulatorNode', 'JOINT_NAMES', 'LIVE_FIELDS', 'NODE_NAME', 'main']

NODE_NAME = EMULATOR_NODE
#: DriveParams that may change while running (link and camera faults)
LIVE_FIELDS = frozenset({'transport_delay', 'delay_jitter', 'frame_loss', 'pose_noise_xy',
                         'pose_noise_theta', 'pose_drop'})


class EmulatorNode(Node):
    """The emulated MTV3 drive level and vision system on ROS topics."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        structural = [f.name for f in fields(DriveParams) if f.name not in LIVE_FIELDS]
        self.params = ParameterSet(self, DriveParams, read_only=structural,
                                   on_change=self._on_drive_params)
        self.node_params = ParameterSet(self, EmulatorNodeParams,
                                        read_only=('clock_mode', 'publish_clock',
                                                   'lockstep_timeout'),
                                        on_change=self._on_node_params)
        settings, p = self.node_params.value, self.params.value
        self.plant = EmulatorPlant()
        self.sensors = SensorOutputs(self)
        self.truth = TruthOutputs(self)
        self.clock = ClockDriver(self, self.plant, settings, self._event, self._start)
        self.mode = self.clock.mode
        self.scene = ObstacleTruth(self, self.plant, self.clock.now_ns)
        self.commands = CommandInput(self, self.plant, self.clock, self.params)
        self.clock.begin(p.vision_rate, settings.lockstep_timeout, self._lockstep_ready)
        self.get_logger().info(f'plant {p.plant}, clock_mode {self.mode.value}, pose '
                               f'{p.vision_rate:g} Hz, drive {p.drive_rate:g} Hz, delay '
                               f'{p.transport_delay:g} s, frame loss {p.frame_loss:g}')

    # -- state --------------------------------------------------------------------------
    @property
    def drive(self) -> Any:
        """The plant: plant.drive.Mtv3Drive or plant.diff_drive.DiffDrive (None at first)."""
        return self.plant.drive

    @drive.setter
    def drive(self, drive: Any) -> None:
        self.plant.drive = drive

    @property
    def vision(self) -> Optional[VisionSensor]:
        """The camera (None before the start)."""
        return self.plant.vision

    @vision.setter
    def vision(self, vision: Optional[VisionSensor]) -> None:
        self.plant.vision = vision

    @property
    def time(self) -> float:
        """Drive time since the epoch [s] (simulated time in paced and lockstep modes)."""
        return self.plant.time

    @property
    def epoch_ns(self) -> int:
        """Clock time of drive time 0 [ns]."""
        return self.plant.epoch_ns

    @property
    def poses_published(self) -> int:
        """Poses published so far."""
        return self.sensors.poses_published

    @property
    def commands_received(self) -> int:
        """Commands received so far, refused ones included."""
        return self.commands.received

    @property
    def commands_refused(self) -> int:
        """Commands refused so far."""
        return self.commands.refused

    @property
    def lockstep_timeouts(self) -> int:
        """Lockstep advances without the command answering the pose."""
        return self.clock.lockstep_timeouts

    def _start(self, epoch_ns: int, pose: Optional[tuple] = None) -> None:
        """Start a new drive and camera at time 0 = ``epoch_ns``."""
        self.plant.start(self.params.value, epoch_ns, self.scene.static, pose)
        self.scene.apply()

    def _lockstep_ready(self) -> bool:
        """Someone listens to the pose and someone publishes commands."""
        return bool(self.sensors.listeners() and self.commands.publishers())

    # -- parameters ---------------------------------------------------------------------
    def _on_drive_params(self, _old: DriveParams, new: DriveParams) -> None:
        self.plant.set_faults(new)
        self.get_logger().info(f'faults: delay {new.transport_delay:g} s, jitter '
                               f'{new.delay_jitter:g} s, frame loss {new.frame_loss:g}, pose '
                               f'noise {new.pose_noise_xy:g} m / {new.pose_noise_theta:g} rad,'
                               f' pose drop {new.pose_drop:g}')

    def _on_node_params(self, old: EmulatorNodeParams, new: EmulatorNodeParams) -> None:
        if new.real_time_factor != old.real_time_factor:
            self.clock.set_real_time_factor(new.real_time_factor)
        if new.pose_freeze != old.pose_freeze:
            self.get_logger().warning(f'pose_freeze {new.pose_freeze}')

    # -- one vision event ---------------------------------------------------------------
    def _event(self, t: float) -> int:
        """Advance to t, publish clock, joint states and released poses; their number."""
        drive, vision, p = self.plant.drive, self.plant.vision, self.params.value
        drive.advance_to(t)
        ns = self.plant.clock_ns(t)
        self.clock.publish(ns)
        released = vision.poll(t, drive.pose)
        self.sensors.publish_joints(ns, drive)
        names = self.node_params.value
        v, w = wheels_to_unicycle(*drive.wheel_speeds, p.wheel_radius, p.wheel_base)
        self.truth.publish(ns, drive, v, w, names)
        self.sensors.publish_poses(released, self.plant.epoch_ns, v, w, names)
        return len(released)

    def on_exit(self) -> None:
        """Log the link statistics; called by main() before the node is destroyed."""
        if self.drive is not None:
            link = self.drive.link
            self.get_logger().info(f'link: {link.sent} frames sent, {link.lost} lost; '
                                   f'{self.poses_published} poses published')


def main(args: Optional[List[str]] = None) -> int:
    """Entry point of the ``drive_emulator`` executable."""
    return run_node(EmulatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
