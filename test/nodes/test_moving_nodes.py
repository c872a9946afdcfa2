"""Moving obstacles on the ROS graph: the scenario republishes them, the emulator's truth moves."""

from __future__ import annotations

from geometry_msgs.msg import PoseStamped
from nodes_harness import NO_LOCKSTEP_TIMEOUT
import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.conversion.messages import (
    obstacle_rows_from_msg,
    obstacles_msg,
    truth_state_from_msg,
    wheels_msg,
)
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.drive_emulator import EmulatorNode
from vfo_avoid_ros.nodes.scenario import ScenarioNode


def test_the_scenario_republishes_moving_obstacles_with_positions_and_velocities(h):
    h.add(ScenarioNode, obstacles=[0.5, -0.3, 0.1, 0.3], obstacle_motion='constant',
          obstacle_velocities=[0.2, 0.1], obstacle_rate=20.0, path_horizon=5.0)
    lists = h.collect(Float64MultiArray, 'obstacles', qos.LATCHED)
    h.spin_until(lambda: len(lists) >= 4, what='four obstacle lists')
    rows = np.array([obstacle_rows_from_msg(m)[0] for m in lists])
    assert [d.size for d in lists[-1].layout.dim] == [1, 6]
    assert np.all(rows[:, 2:] == [0.1, 0.3, 0.2, 0.1])          # r, R and the velocity
    moved = rows[:, :2] - [0.5, -0.3]
    assert np.all(np.diff(moved[:, 0]) > 0.0)                    # they move on, as now
    np.testing.assert_allclose(moved[:, 1], 0.5 * moved[:, 0], atol=1e-12)   # along v


def test_a_static_scenario_publishes_four_columns_once(h):
    h.add(ScenarioNode, obstacles=[0.5, -0.3, 0.1, 0.3], path_horizon=5.0)
    lists = h.collect(Float64MultiArray, 'obstacles', qos.LATCHED)
    h.spin_until(lambda: lists, what='the obstacle list')
    h.spin_for(0.3)
    assert len(lists) == 1 and [d.size for d in lists[0].layout.dim] == [1, 4]


def _truth_with(h, rows, done):
    """Run a robot at rest at the origin next to ``rows`` until ``done(truth)``."""
    wheels = h.publisher(Float64MultiArray, 'wheel_velocities')
    h.collect(PoseStamped, 'pose', callback=lambda _m: wheels.publish(wheels_msg(0.0, 0.0)))
    truths = h.collect(Float64MultiArray, 'ground_truth_state')
    obstacles = h.publisher(Float64MultiArray, 'obstacles', qos.LATCHED)
    h.add(EmulatorNode, clock_mode='lockstep', lockstep_timeout=NO_LOCKSTEP_TIMEOUT)
    obstacles.publish(obstacles_msg(rows))
    # the positions are valid when the list arrives, whenever that is on a busy machine
    h.spin_until(lambda: truths and done(truth_state_from_msg(truths[-1])),
                 what='the truth of the obstacles')
    return truth_state_from_msg(truths[-1])


def test_the_emulator_truth_measures_clearance_against_moving_obstacles(h):
    # 1 m away, coming at 1 m/s: it runs over the robot at rest within 1 s of arriving
    truth = _truth_with(h, np.array([[-1.0, 0.0, 0.1, 0.3, 1.0, 0.0]]),
                        lambda t: t['delta_entries'] >= 1)
    assert truth['min_clearance_m'] < 0.0


def test_the_emulator_truth_of_a_static_list_stays_put(h):
    truth = _truth_with(h, np.array([[-1.0, 0.0, 0.1, 0.3]]),
                        lambda t: t['min_clearance_m'] is not None and t['t'] > 3.0)
    assert truth['delta_entries'] == 0
    assert truth['min_clearance_m'] == pytest.approx(0.9)


def test_a_moving_list_that_arrives_before_the_drive_starts_counts_from_drive_time_0(h):
    obstacles = h.publisher(Float64MultiArray, 'obstacles', qos.LATCHED)
    obstacles.publish(obstacles_msg(np.array([[-1.0, 0.0, 0.1, 0.3, 1.0, 0.0]])))
    node = h.add(EmulatorNode, clock_mode='lockstep', lockstep_timeout=NO_LOCKSTEP_TIMEOUT)
    h.spin_for(0.5)
    assert node.drive is None   # lockstep waits for a controller: no drive time yet
    wheels = h.publisher(Float64MultiArray, 'wheel_velocities')
    h.collect(PoseStamped, 'pose', callback=lambda _m: wheels.publish(wheels_msg(0.0, 0.0)))
    truths = h.collect(Float64MultiArray, 'ground_truth_state')
    h.spin_until(lambda: truths and truth_state_from_msg(truths[-1])['t'] > 1.5,
                 what='1.5 s of drive time')
    truth = truth_state_from_msg(truths[-1])
    assert truth['delta_entries'] == 1 and truth['min_clearance_m'] < 0.0
