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

Parameters: every DriveParams field (link and camera fault rates live, the rest fixed at
start-up), ``frame_id``, ``child_frame_id``, ``clock_mode``, ``real_time_factor``,
``publish_clock``, ``lockstep_timeout`` and the fault ``pose_freeze`` (republish the last
pose, stamp included, instead of new ones).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any, List, Optional, Tuple

from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.nodes import EMULATOR_NODE, EmulatorNodeParams
from vfo_avoid_ros.control.wheels import unicycle_to_wheels, wheels_to_unicycle
from vfo_avoid_ros.conversion.messages import (
    InvalidMessageError,
    obstacle_rows_from_msg,
    odometry_msg,
    pose_msg,
    seconds_to_ns,
    stamp_ns,
    time_msg,
    truth_state_msg,
    twist_from_msg,
    wheels_from_msg,
    yaw_from_quaternion,
)
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.params import ParameterSet
from vfo_avoid_ros.nodes.runtime import run_node
from vfo_avoid_ros.plant.diff_drive import DiffDrive
from vfo_avoid_ros.plant.ground_truth import ClearanceMonitor
from vfo_avoid_ros.plant.obstacle_motion import ObstacleMotion
from vfo_avoid_ros.plant.simulator import make_drive
from vfo_avoid_ros.plant.vision import VisionSensor

NODE_NAME = EMULATOR_NODE
JOINT_NAMES = ('wheel_right_joint', 'wheel_left_joint')
#: DriveParams that may change while running (link and camera faults)
LIVE_FIELDS = frozenset({'transport_delay', 'delay_jitter', 'frame_loss', 'pose_noise_xy',
                         'pose_noise_theta', 'pose_drop'})
#: a vision tick this close before a capture slot takes the slot's time [s]
SNAP = 1e-6
#: lockstep: vision events without a released pose handled in one go
MAX_SILENT_EVENTS = 1000
#: wall-clock period of the lockstep start-up check and of the paced-mode timer cap [s]
POLL_PERIOD = 0.02
THROTTLE = 1.0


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
        self.mode = self.node_params.value.clock_mode
        self.drive: Any = None      # plant.drive.Mtv3Drive or plant.diff_drive.DiffDrive
        self.vision: Optional[VisionSensor] = None
        self._epoch_ns = 0          # stamps = epoch + drive time
        self.poses_published = 0
        self.commands_received = 0
        self.commands_refused = 0
        self.lockstep_timeouts = 0
        self._last_pose: Optional[PoseStamped] = None
        self._awaiting = 0
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._pose_pub = self.create_publisher(PoseStamped, 'pose', qos.RELIABLE)
        self._odom_pub = self.create_publisher(Odometry, 'odom', qos.RELIABLE)
        self._joints_pub = self.create_publisher(JointState, 'joint_states', qos.RELIABLE)
        self._truth_pub = self.create_publisher(Odometry, 'ground_truth', qos.RELIABLE)
        self._truth_state_pub = self.create_publisher(Float64MultiArray, 'ground_truth_state',
                                                      qos.RELIABLE)
        self._obstacles = np.zeros((0, 4))
        #: moving obstacles: rows [x, y, r, R, vx, vy] and the clock time they arrived [ns]
        #: (None: before the drive started, so valid at its drive time 0)
        self._moving: Optional[Tuple[np.ndarray, Optional[int]]] = None
        self.create_subscription(Float64MultiArray, 'obstacles', self._on_obstacles,
                                 qos.LATCHED)
        self._clock_pub = None
        if self.mode != 'system' and self.node_params.value.publish_clock:
            self._clock_pub = self.create_publisher(ClockMsg, '/clock', qos.CLOCK)
        self._wheels_sub = self.create_subscription(
            Float64MultiArray, 'wheel_velocities', self._on_wheels, qos.RELIABLE,
            qos_overriding_options=qos.overridable())
        self._twist_sub = self.create_subscription(
            TwistStamped, 'cmd_vel', self._on_twist, qos.RELIABLE,
            qos_overriding_options=qos.overridable())
        period = 1.0 / self.params.value.vision_rate
        if self.mode == 'system':
            self.create_timer(period, self._on_system_tick)
        elif self.mode == 'paced':
            self._start(0)
            self._anchor = (0.0, self._steady.now().nanoseconds)
            rtf = self.node_params.value.real_time_factor
            self.create_timer(min(POLL_PERIOD, period / rtf), self._on_paced_tick,
                              clock=self._steady)
        else:
            self._timeout = self.create_timer(self.node_params.value.lockstep_timeout,
                                              self._on_lockstep_timeout, clock=self._steady)
            self._timeout.cancel()
            self._startup = self.create_timer(POLL_PERIOD, self._on_lockstep_startup,
                                              clock=self._steady)
        self.get_logger().info(f'plant {self.params.value.plant}, clock_mode {self.mode}, '
                               f'pose {1.0 / period:g} Hz, drive '
                               f'{self.params.value.drive_rate:g} Hz, delay '
                               f'{self.params.value.transport_delay:g} s, frame loss '
                               f'{self.params.value.frame_loss:g}')

    # -- state --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Drive time since the epoch [s] (simulated time in paced and lockstep modes)."""
        return -1.0 if self.drive is None else self.drive.time

    @property
    def epoch_ns(self) -> int:
        """Clock time of drive time 0 [ns]."""
        return self._epoch_ns

    def _start(self, epoch_ns: int, pose: Optional[tuple] = None) -> None:
        """Start a new drive and camera at time 0 = ``epoch_ns``."""
        p = self.params.value
        self._epoch_ns = int(epoch_ns)
        monitor = self.drive.monitor if self.drive is not None else None
        self.drive = make_drive(p)
        if pose is not None:
            self.drive.reset(pose=pose)
        # the truth spans restarts of the drive (a clock jump keeps what was seen)
        self.drive.monitor = monitor or ClearanceMonitor(self._obstacles)
        self._truth_obstacles()
        self.vision = VisionSensor(p)

    # -- parameters ---------------------------------------------------------------------
    def _on_drive_params(self, _old: DriveParams, new: DriveParams) -> None:
        if self.drive is not None:
            link = self.drive.link
            link.delay, link.jitter, link.loss = (new.transport_delay, new.delay_jitter,
                                                  new.frame_loss)
            self.drive.params = new
            self.vision.params = new
        self.get_logger().info(f'faults: delay {new.transport_delay:g} s, jitter '
                               f'{new.delay_jitter:g} s, frame loss {new.frame_loss:g}, pose '
                               f'noise {new.pose_noise_xy:g} m / {new.pose_noise_theta:g} rad,'
                               f' pose drop {new.pose_drop:g}')

    def _on_node_params(self, old: EmulatorNodeParams, new: EmulatorNodeParams) -> None:
        if new.real_time_factor != old.real_time_factor and self.mode == 'paced':
            wall = self._steady.now().nanoseconds
            self._anchor = (self._paced_now(old.real_time_factor, wall), wall)
        if new.pose_freeze != old.pose_freeze:
            self.get_logger().warning(f'pose_freeze {new.pose_freeze}')

    # -- one vision event ---------------------------------------------------------------
    def _event(self, t: float) -> int:
        """Advance to t, publish clock, joint states and released poses; their number."""
        drive, vision = self.drive, self.vision
        drive.advance_to(t)
        ns = self._epoch_ns + seconds_to_ns(t)
        if self._clock_pub is not None:
            self._clock_pub.publish(ClockMsg(clock=time_msg(ns)))
        released = vision.poll(t, drive.pose)
        self._publish_joints(ns)
        names = self.node_params.value
        v, w = wheels_to_unicycle(*drive.wheel_speeds, self.params.value.wheel_radius,
                                  self.params.value.wheel_base)
        self._truth_pub.publish(odometry_msg(ns, *drive.pose, v, w, names.frame_id,
                                             names.child_frame_id))
        self._truth_state_pub.publish(truth_state_msg(ns, drive.monitor.summary().as_dict()))
        for m in released:
            msg = self._last_pose
            if msg is None or not names.pose_freeze:
                msg = pose_msg(self._epoch_ns + seconds_to_ns(m.stamp), m.x, m.y, m.theta,
                               names.frame_id)
                self._last_pose = msg
            self._pose_pub.publish(msg)
            yaw = yaw_from_quaternion(msg.pose.orientation)
            p = msg.pose.position
            self._odom_pub.publish(odometry_msg(stamp_ns(msg.header.stamp), p.x, p.y, yaw, v,
                                                w, names.frame_id, names.child_frame_id))
            self.poses_published += 1
        return len(released)

    def _publish_joints(self, ns: int) -> None:
        msg = JointState()
        msg.header.stamp = time_msg(ns)
        msg.name = list(JOINT_NAMES)
        msg.position = [float(v) for v in self.drive.wheel_positions]
        msg.velocity = [float(v) for v in self.drive.wheel_speeds]
        self._joints_pub.publish(msg)

    # -- commands -----------------------------------------------------------------------
    def _on_wheels(self, msg: Float64MultiArray) -> None:
        self.commands_received += 1
        try:
            omega_r, omega_l = wheels_from_msg(msg)
        except InvalidMessageError as err:
            self._refuse('wheel_velocities', str(err))
        else:
            self._command(omega_r, omega_l)
        self._answered()

    def _on_twist(self, msg: TwistStamped) -> None:
        self.commands_received += 1
        try:
            stamp, v, w = twist_from_msg(msg)
        except InvalidMessageError as err:
            self._refuse('cmd_vel', str(err))
        else:
            timeout = self.params.value.command_timeout
            age = self._now_ns() - stamp
            if isinstance(self.drive, DiffDrive):
                self._twist(stamp, v, w)
            elif timeout > 0.0 and age > seconds_to_ns(timeout):
                self._refuse('cmd_vel', f'stamp {age * 1e-9:.3f} s old (command_timeout '
                                        f'{timeout:g} s)')
            else:
                p = self.params.value
                self._command(*unicycle_to_wheels(w, v, p.wheel_radius, p.wheel_base))
        self._answered()

    def _on_obstacles(self, msg: Float64MultiArray) -> None:
        try:
            rows = obstacle_rows_from_msg(msg)
        except InvalidMessageError as err:
            self.get_logger().warning(f'obstacles refused: {err}',
                                      throttle_duration_sec=THROTTLE)
            return
        self._obstacles = rows[:, :4]
        moving = rows.shape[1] > 4 and bool(np.any(rows[:, 4:] != 0.0))
        arrived = None if self.drive is None else self._now_ns()   # no drive time yet
        self._moving = (rows, arrived) if moving else None
        self._truth_obstacles()

    def _truth_obstacles(self) -> None:
        """Give the ground truth the obstacles: moving ones from where they were received.

        Rows with velocities move on at constant velocity from their arrival (drive time;
        a list that came before the drive started counts from drive time 0) until the
        next list comes (plant.obstacle_motion).
        """
        if self.drive is None:
            return
        if self._moving is None:
            self.drive.monitor.set_obstacles(self._obstacles)
            return
        rows, received_ns = self._moving
        t0 = 0.0 if received_ns is None else (received_ns - self._epoch_ns) * 1e-9
        self.drive.monitor.set_motion(ObstacleMotion.from_rows(rows, t0))

    def _refuse(self, topic: str, reason: str) -> None:
        self.commands_refused += 1
        self.get_logger().warning(f'{topic} refused: {reason}', throttle_duration_sec=THROTTLE)

    def _twist(self, stamp_ns: int, v: float, w: float) -> None:
        """Send (v, w) to the diff-drive plant with its stamp in drive time.

        A zero stamp is taken as now, as diff_drive_controller does.
        """
        if stamp_ns == 0:
            stamp_ns = self._now_ns()
        t = max(self._command_time(), self.drive.time)
        self.drive.advance_to(t)
        self.drive.send_twist(t, v, w, (stamp_ns - self._epoch_ns) * 1e-9)

    def _command(self, omega_r: float, omega_l: float) -> None:
        if self.drive is not None:
            t = max(self._command_time(), self.drive.time)
            self.drive.advance_to(t)
            self.drive.send_command(t, omega_r, omega_l)

    def _now_ns(self) -> int:
        """Return the emulator's time now as clock nanoseconds (the stamps' time base)."""
        if self.drive is None:
            return self.get_clock().now().nanoseconds
        return self._epoch_ns + seconds_to_ns(max(self._command_time(), self.drive.time))

    def _answered(self) -> None:
        if self.mode == 'lockstep' and self._awaiting > 0:
            self._awaiting -= 1  # a refused command answers its pose too
            if self._awaiting == 0:
                self._timeout.cancel()
                self._advance()

    def _command_time(self) -> float:
        if self.mode == 'system':
            return (self.get_clock().now().nanoseconds - self._epoch_ns) * 1e-9
        if self.mode == 'paced':
            return self._paced_now()
        return self.drive.time

    # -- system mode --------------------------------------------------------------------
    def _on_system_tick(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        if self.drive is None:
            self._start(now_ns)
        t = (now_ns - self._epoch_ns) * 1e-9
        if t < self.drive.time - SNAP:
            self.get_logger().warning(f'the clock jumped back by {self.drive.time - t:.3f} s:'
                                      ' drive and camera restart from the current pose')
            self._start(now_ns, self.drive.pose)
            t = 0.0
        slot = self.vision.next_event_time()
        if slot - SNAP <= t < slot:
            t = slot
        self._event(t)

    # -- paced mode ---------------------------------------------------------------------
    def _paced_now(self, rtf: Optional[float] = None, wall_ns: Optional[int] = None) -> float:
        rtf = self.node_params.value.real_time_factor if rtf is None else rtf
        wall_ns = self._steady.now().nanoseconds if wall_ns is None else wall_ns
        sim0, wall0 = self._anchor
        return sim0 + (wall_ns - wall0) * 1e-9 * rtf

    def _on_paced_tick(self) -> None:
        target = self._paced_now()
        while self.vision.next_event_time() <= target:
            self._event(self.vision.next_event_time())
        self.drive.advance_to(target)
        if self._clock_pub is not None:
            self._clock_pub.publish(ClockMsg(clock=time_msg(seconds_to_ns(target))))

    # -- lockstep mode ------------------------------------------------------------------
    def _on_lockstep_startup(self) -> None:
        """Start once someone listens to the pose and someone publishes commands."""
        listens = (self._pose_pub.get_subscription_count()
                   + self._odom_pub.get_subscription_count())
        commands = (self._wheels_sub.get_publisher_count()
                    + self._twist_sub.get_publisher_count())
        if listens and commands:
            self.destroy_timer(self._startup)
            self._start(0)
            self.get_logger().info('lockstep: controller found, simulated time starts')
            self._advance()

    def _advance(self) -> None:
        """Run vision events until one releases a pose, then wait for its command."""
        for _ in range(MAX_SILENT_EVENTS):
            released = self._event(self.vision.next_event_time())
            if released:
                self._awaiting = released
                break
        self._timeout.reset()

    def _on_lockstep_timeout(self) -> None:
        self._timeout.cancel()
        if self._awaiting:
            self.lockstep_timeouts += 1
            self.get_logger().warning(
                f'lockstep: no command for the pose at t = {self.drive.time:.3f} s within '
                f'{self.node_params.value.lockstep_timeout:g} s: advancing without it',
                throttle_duration_sec=THROTTLE)
        self._awaiting = 0
        self._advance()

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
