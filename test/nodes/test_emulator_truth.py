"""nodes.emulator_truth: the ground truth judged against the scene the emulator received."""

from __future__ import annotations

import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.conversion.messages import obstacles_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.emulator_plant import EmulatorPlant
from vfo_avoid_ros.nodes.emulator_truth import judge_against, ObstacleTruth
from vfo_avoid_ros.plant.ground_truth import ClearanceMonitor

#: one obstacle at the origin (r = 0.1) moving at 1 m/s along x
MOVING = np.array([[0.0, 0.0, 0.1, 0.5, 1.0, 0.0]])


def _clearance_at(monitor: ClearanceMonitor, t: float, x: float) -> float:
    """Observe the robot at (x, 0) at time t; the smallest clearance seen so far."""
    monitor.observe(t - 1e-6, 1e-6, [x], [0.0])
    return monitor.summary().min_clearance


def test_judge_against_moves_the_obstacles_from_their_arrival():
    monitor = ClearanceMonitor(np.zeros((0, 4)))
    judge_against(monitor, MOVING[:, :4], (MOVING, 2.0))   # at x = 0 at t = 2
    assert _clearance_at(monitor, 2.0, 1.0) == pytest.approx(0.9, abs=1e-6)


def test_judge_against_static_rows_without_motion():
    monitor = ClearanceMonitor(np.zeros((0, 4)))
    judge_against(monitor, MOVING[:, :4], None)
    assert _clearance_at(monitor, 2.0, 1.0) == pytest.approx(0.9, abs=1e-9)
    assert _clearance_at(monitor, 5.0, 0.5) == pytest.approx(0.4, abs=1e-9)


def _send(h, truth: ObstacleTruth, rows: np.ndarray) -> None:
    pub = h.publisher(Float64MultiArray, 'obstacles', qos.LATCHED)
    before = truth.static
    h.spin_until(lambda: h.matched(pub), what='the obstacles subscription')
    pub.publish(obstacles_msg(rows))
    h.spin_until(lambda: truth.static is not before, what='the obstacles')


def test_a_list_before_the_start_counts_from_drive_time_zero(h):
    plant = EmulatorPlant()
    truth = ObstacleTruth(h.node, plant, lambda: pytest.fail('no clock before the start'))
    _send(h, truth, MOVING)
    assert truth.static.tolist() == MOVING[:, :4].tolist()
    plant.start(DriveParams(), 7 * 10**9, truth.static)
    truth.apply()
    # the obstacle moved from x = 0 at drive time 0: at t = 1 it is at x = 1
    assert _clearance_at(plant.drive.monitor, 1.0, 1.0) < 0.0


def test_a_list_while_running_moves_from_its_arrival(h):
    plant = EmulatorPlant()
    plant.start(DriveParams(), 10**9, np.zeros((0, 4)))
    truth = ObstacleTruth(h.node, plant, lambda: 4 * 10**9)   # arrives at drive time 3
    _send(h, truth, MOVING)
    monitor = plant.drive.monitor
    assert _clearance_at(monitor, 3.0, 1.0) == pytest.approx(0.9, abs=1e-6)
    assert _clearance_at(monitor, 4.0, 1.0) == pytest.approx(-0.1, abs=1e-6)  # it came
