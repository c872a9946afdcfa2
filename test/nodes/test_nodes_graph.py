"""Scenario + controller + emulator: lockstep equals the offline simulator; 45 Hz live."""

from __future__ import annotations

from pathlib import Path
import time

from nodes_harness import Harness, NO_LOCKSTEP_TIMEOUT
import numpy as np
import pytest
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.experiment import obstacle_table
from vfo_avoid_ros.config.params_file import load_experiment, section
from vfo_avoid_ros.control.state_row import FIELD_INDEX, trace_to_table
from vfo_avoid_ros.evaluation.metrics import compute_metrics
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.controller import ControllerNode
from vfo_avoid_ros.nodes.drive_emulator import EmulatorNode
from vfo_avoid_ros.nodes.graph import run_lockstep
from vfo_avoid_ros.nodes.params import parameter_overrides
from vfo_avoid_ros.nodes.scenario import ScenarioNode
from vfo_avoid_ros.plant.simulator import simulate
import yaml

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'experiment1.yaml'


def test_lockstep_graph_reproduces_the_offline_simulator(ros_context):
    experiment = load_experiment(CONFIG)
    result = run_lockstep(CONFIG, 30.0, context=ros_context, overrides={
        'mtv3_emulator': {'lockstep_timeout': NO_LOCKSTEP_TIMEOUT}})  # it counts on none
    print(f'lockstep: 30 s of experiment 1 in {result.wall_time:.2f} s wall clock '
          f'(+{result.setup_time:.2f} s set-up)')
    offline = simulate(experiment, 30.0)
    expected = trace_to_table(offline.trace)
    assert result.rows.shape == expected.shape
    assert result.lockstep_timeouts == 0
    # the rows match nearly exactly: the reference is the Path's spline, not the formula
    cols = [FIELD_INDEX[k] for k in ('t', 'x', 'y', 'xd', 'yd', 'ex', 'ey')]
    np.testing.assert_allclose(result.rows[:, cols], expected[:, cols], rtol=0, atol=1e-6)
    flags = [FIELD_INDEX[k] for k in ('in_gamma', 'frozen', 'stopped', 'saddle')]
    np.testing.assert_array_equal(result.rows[:, flags], expected[:, flags])
    np.testing.assert_allclose(result.rows[:, FIELD_INDEX['omega_R_cmd']],
                               expected[:, FIELD_INDEX['omega_R_cmd']], atol=1e-4)
    table = obstacle_table(experiment.scenario)
    ours = compute_metrics(result.trace, table)
    theirs = compute_metrics(offline.trace, table)
    assert ours['min_clearance_m'] == pytest.approx(theirs['min_clearance_m'], abs=0.005)
    assert ours['final_error_m'] == pytest.approx(theirs['final_error_m'], abs=0.005)
    assert ours['collisions'] == theirs['collisions'] == 0
    assert result.rows[:, FIELD_INDEX['in_gamma']].any()  # the avoidance was exercised


def test_lockstep_graph_in_a_namespace_with_an_extra_node(ros_context):
    ticks = []

    def clock_listener(context, namespace) -> Node:
        node = Node('clock_listener', context=context, namespace=namespace)
        node.create_subscription(Clock, '/clock', ticks.append, qos.CLOCK)
        return node

    result = run_lockstep(CONFIG, 2.0, context=ros_context, namespace='/robot2',
                          extra_nodes=[clock_listener],
                          overrides={'vfo_controller': {'k1': 3}})
    assert len(result.rows) == 91  # 2 s at 45 Hz, both ends included
    assert ticks and ticks[-1].clock.sec >= 2
    offline = simulate(load_experiment(CONFIG), 2.0)
    assert not np.allclose(result.rows[:, FIELD_INDEX['u1']],
                           offline.trace['u1'])  # k1 = 3 changed the law


def test_every_pose_is_answered_in_real_time(ros_context):
    """Controller ('pose' trigger) and emulator on the system clock: one command per pose.

    The rate itself is a benchmark (benchmarks.ros); here the behaviour: over 3 s of
    wall clock every pose the emulator published got its command, and they moved the robot.
    """
    h = Harness(ros_context)
    try:
        doc = yaml.safe_load(CONFIG.read_text())
        made = {name: h.add_node(cls(context=ros_context, namespace=h.namespace,
                                     parameter_overrides=parameter_overrides(
                                         section(doc, name))))
                for cls, name in ((ScenarioNode, 'scenario'),
                                  (ControllerNode, 'vfo_controller'),
                                  (EmulatorNode, 'mtv3_emulator'))}
        emulator, controller = made['mtv3_emulator'], made['vfo_controller']
        commands = h.collect(Float64MultiArray, 'wheel_velocities')
        h.spin_until(lambda: controller.ready and emulator.poses_published >= 5,
                     what='first poses')
        start = time.monotonic()
        h.spin_until(lambda: time.monotonic() > start + 3.0, timeout=30.0, what='3 s')
        published = emulator.poses_published
        h.spin_until(lambda: controller.steps - controller.stats.watchdog_steps >= published
                     and len(commands) >= published, what='the answers to every pose')
        assert controller.steps - controller.stats.watchdog_steps == published
        assert len(commands) >= published
        assert any(tuple(m.data) != (0.0, 0.0) for m in commands)
    finally:
        h.close()
