"""The controller node under test: its Rig (publishers and collectors) and shared inputs.

Used by the node tests (test_nodes_controller, test_controller_inputs, test_standard_robot,
test_launch) and the fuzz engine; a helper module, not a test module.
"""

from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from nodes_harness import Harness
import numpy as np
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.params import ScenarioParams
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.conversion.messages import (
    obstacles_msg,
    pose_msg,
    reference_path_msg,
    state_from_msg,
)
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.controller import ControllerNode

SEC = 1_000_000_000
#: the obstacle of experiment 1 [x, y, r, R]
OBSTACLE = [0.48, -0.3, 0.1, 0.3]


def lissajous_path(start_ns: int, horizon: float = 20.0) -> Path:
    """Experiment 1's Lissajous as a Path whose time 0 is ``start_ns``."""
    params = ScenarioParams(amplitude=(0.3, 0.8), frequency=(0.4, 0.2),
                            phase=(0.0, math.pi / 8))
    return reference_path_msg(make_reference(params), start_ns, horizon, 0.02, 'map')


def stopped(row) -> bool:
    """Tell whether a state row is of a zero command forced by a stop."""
    return row[FIELD_INDEX['stopped']] == 1.0


class Rig:
    """A controller under test with the harness's publishers and collectors."""

    def __init__(self, h: Harness, **params) -> None:
        self.h = h
        params.setdefault('trigger', 'pose')
        # the poses of these tests are stamped when sent: a loaded machine may age them
        params.setdefault('pose_timeout', 0.5)
        self.node: ControllerNode = h.add(ControllerNode, **params)
        self.wheels = h.collect(Float64MultiArray, 'wheel_velocities')
        self.states = h.collect(Float64MultiArray, 'controller_state')
        self.pose_pub = h.publisher(PoseStamped, 'pose')
        self.ref_pub = h.publisher(Path, 'reference', qos.LATCHED)
        self.obs_pub = h.publisher(Float64MultiArray, 'obstacles', qos.LATCHED)
        h.spin_until(lambda: h.matched(self.pose_pub), what='pose subscription')

    def now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def setup(self, start_ns: int, obstacles=OBSTACLE) -> Path:
        """Publish a Lissajous reference starting at start_ns and the obstacles."""
        path = lissajous_path(start_ns)
        self.ref_pub.publish(path)
        self.obs_pub.publish(obstacles_msg(np.array(obstacles, dtype=float).reshape(-1, 4)))
        self.h.spin_until(lambda: self.node.ready, what='reference and obstacles')
        return path

    def step(self, ns: int, x: float, y: float, theta: float) -> tuple:
        """Publish one pose; return (wheel command, state row) of the answer."""
        return self.send(pose_msg(ns, x, y, theta, 'map'))

    def send(self, msg: PoseStamped) -> tuple:
        """Publish a pose message; return (wheel command, state row) of the answer."""
        n = len(self.wheels)
        self.pose_pub.publish(msg)
        self.h.spin_until(lambda: len(self.wheels) > n and len(self.states) > n,
                          what='the answer to a pose')
        return tuple(self.wheels[-1].data), state_from_msg(self.states[-1])
