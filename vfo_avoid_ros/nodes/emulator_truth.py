"""The drive emulator's ground truth: the scene it is judged against and its outputs.

``ObstacleTruth`` takes the ``obstacles`` lists and gives them to the plant's clearance
monitor: rows with velocities move on at constant velocity from their arrival (drive
time; a list that came before the drive started counts from drive time 0) until the
next list comes (plant.obstacle_motion). ``TruthOutputs`` publishes ``ground_truth``
(nav_msgs/Odometry, the true pose) and ``ground_truth_state`` (the drive-rate truth so
far: conversion.messages.TRUTH_FIELDS).
"""

from __future__ import annotations

from typing import Any, Callable, Optional, Tuple

from nav_msgs.msg import Odometry
import numpy as np
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.nodes import EmulatorNodeParams
from vfo_avoid_ros.conversion.messages import (
    InvalidMessageError,
    obstacle_rows_from_msg,
    odometry_msg,
    truth_state_msg,
)
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.emulator_plant import EmulatorPlant
from vfo_avoid_ros.plant.ground_truth import ClearanceMonitor
from vfo_avoid_ros.plant.obstacle_motion import ObstacleMotion

THROTTLE = 1.0


def judge_against(monitor: ClearanceMonitor, static: np.ndarray,
                  moving: Optional[Tuple[np.ndarray, float]]) -> None:
    """Give ``monitor`` the scene: ``moving`` if there is one, else ``static``.

    ``moving``: rows with velocities and their drive time of arrival; ``static``: rows
    [x, y, r, R].
    """
    if moving is None:
        monitor.set_obstacles(static)
    else:
        monitor.set_motion(ObstacleMotion.from_rows(*moving))


class ObstacleTruth:
    """The scene of the ground truth, from the ``obstacles`` topic."""

    def __init__(self, node: Node, plant: EmulatorPlant, now_ns: Callable[[], int]) -> None:
        """``now_ns()``: the emulator's clock time now (asked once the plant started)."""
        self._node, self._plant, self._now_ns = node, plant, now_ns
        self.static = np.zeros((0, 4))
        #: moving obstacles: rows [x, y, r, R, vx, vy] and the clock time they arrived [ns]
        #: (None: before the drive started, so valid at its drive time 0)
        self._moving: Optional[Tuple[np.ndarray, Optional[int]]] = None
        node.create_subscription(Float64MultiArray, 'obstacles', self._on_obstacles,
                                 qos.LATCHED)

    def _on_obstacles(self, msg: Float64MultiArray) -> None:
        try:
            rows = obstacle_rows_from_msg(msg)
        except InvalidMessageError as err:
            self._node.get_logger().warning(f'obstacles refused: {err}',
                                            throttle_duration_sec=THROTTLE)
            return
        self.static = rows[:, :4]
        moving = rows.shape[1] > 4 and bool(np.any(rows[:, 4:] != 0.0))
        arrived = self._now_ns() if self._plant.started else None   # no drive time yet
        self._moving = (rows, arrived) if moving else None
        self.apply()

    def apply(self) -> None:
        """Give the running plant's monitor the scene (nothing before the start)."""
        if not self._plant.started:
            return
        moving = None
        if self._moving is not None:
            rows, received_ns = self._moving
            t0 = 0.0 if received_ns is None else self._plant.drive_time(received_ns)
            moving = (rows, t0)
        judge_against(self._plant.drive.monitor, self.static, moving)


class TruthOutputs:
    """The ground_truth and ground_truth_state publishers."""

    def __init__(self, node: Node) -> None:
        self._truth_pub = node.create_publisher(Odometry, 'ground_truth', qos.RELIABLE)
        self._state_pub = node.create_publisher(Float64MultiArray, 'ground_truth_state',
                                                qos.RELIABLE)

    def publish(self, clock_ns: int, drive: Any, v: float, w: float,
                names: EmulatorNodeParams) -> None:
        """Publish the true pose of ``drive`` with the twist (v, w) and its truth so far."""
        self._truth_pub.publish(odometry_msg(clock_ns, *drive.pose, v, w, names.frame_id,
                                             names.child_frame_id))
        self._state_pub.publish(truth_state_msg(clock_ns, drive.monitor.summary().as_dict()))
