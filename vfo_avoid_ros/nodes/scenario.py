"""``scenario`` executable, node ``scenario``: the reference trajectory and the obstacles.

Publishes, latched (transient local, reliable, depth 1):

``reference``  nav_msgs/Path of control.references.path_samples over ``path_horizon`` at
               ``path_resolution``; pose k is stamped start + t_k (the time the robot
               must be there), its orientation is theta_d. The start is ``start_time``
               on the node clock, or the node's time at start-up when that is 0.
``obstacles``  std_msgs/Float64MultiArray, rows [x, y, r, R] (layout 'obstacles' x
               'fields').

Parameters: every ScenarioParams field (``obstacles`` is a flat array of 4 values per
obstacle) and ``frame_id``. Changes are validated (the reference must be buildable, the
obstacles well formed) and republish what they affect. Scene checks (A1, A3) are logged.
"""

from __future__ import annotations

import math
from typing import Any, List, Optional

from nav_msgs.msg import Path
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.experiment import obstacle_table
from vfo_avoid_ros.config.nodes import SCENARIO_NODE, ScenarioNodeParams
from vfo_avoid_ros.config.params import ScenarioParams
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.excitation import check_speed
from vfo_avoid_ros.control.references import make_reference, path_samples
from vfo_avoid_ros.control.scene import check_scene, SceneIssue
from vfo_avoid_ros.conversion.messages import obstacles_msg, path_msg, seconds_to_ns
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.params import ParameterSet
from vfo_avoid_ros.nodes.runtime import run_node, SceneLog

NODE_NAME = SCENARIO_NODE
#: a Path longer than this is refused (path_horizon / path_resolution too large)
MAX_PATH_POSES = 200_000
#: fields whose change republishes only the obstacles
OBSTACLE_FIELDS = frozenset({'obstacles'})


def check_scenario(p: ScenarioParams) -> Optional[str]:
    """Why a scenario cannot be published, or None."""
    try:
        make_reference(p)
        Obstacles.from_array(obstacle_table(p))
    except ValueError as err:
        return str(err)
    poses = min(p.duration, p.path_horizon) / p.path_resolution
    if poses > MAX_PATH_POSES:
        return (f'the path would have {math.ceil(poses)} poses (> {MAX_PATH_POSES}): raise '
                'path_resolution or lower path_horizon')
    return None


class ScenarioNode(Node):
    """Publishes the scenario's reference Path and obstacle list, latched."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._scene = SceneLog(self)
        self._startup_ns = self.get_clock().now().nanoseconds
        self.params = ParameterSet(self, ScenarioParams, check=check_scenario,
                                   on_change=self._on_params)
        self.node_params = ParameterSet(self, ScenarioNodeParams,
                                        on_change=lambda _old, _new: self.publish())
        self._reference_pub = self.create_publisher(Path, 'reference', qos.LATCHED)
        self._obstacles_pub = self.create_publisher(Float64MultiArray, 'obstacles',
                                                    qos.LATCHED)
        self._window_end = math.inf   # reference time the published Path reaches [s]
        self.publish()
        # a periodic reference is published as a rolling window: republish before its end
        self.create_timer(1.0, self._roll)

    @property
    def start_ns(self) -> int:
        """Clock time of reference time 0 [ns]."""
        start = self.params.value.start_time
        return seconds_to_ns(start) if start > 0.0 else self._startup_ns

    def _on_params(self, old: ScenarioParams, new: ScenarioParams) -> None:
        changed = {k for k in vars(new) if getattr(old, k) != getattr(new, k)}
        self.publish(reference=bool(changed - OBSTACLE_FIELDS),
                     obstacles=bool(changed & OBSTACLE_FIELDS))

    def _reference_time(self) -> float:
        return (self.get_clock().now().nanoseconds - self.start_ns) * 1e-9

    def _roll(self) -> None:
        """Republish a periodic reference once less than a quarter horizon is left."""
        p = self.params.value
        if math.isinf(p.duration) and \
                self._window_end - self._reference_time() < 0.25 * p.path_horizon:
            self.publish(obstacles=False)

    def publish(self, reference: bool = True, obstacles: bool = True) -> None:
        """(Re)publish the reference and/or the obstacles; log the scene checks.

        A periodic reference goes out as the window [now - horizon/4, now + 3 horizon/4]
        of reference time, renewed by ``_roll``; the controller continues its schedule
        across windows.
        """
        p = self.params.value
        ref = make_reference(p)
        table = obstacle_table(p)
        frame_id = self.node_params.value.frame_id
        if reference:
            window = max(0.0, self._reference_time() - 0.25 * p.path_horizon)
            t, x, y, theta = path_samples(ref, p.path_horizon, p.path_resolution, window)
            self._window_end = float(t[-1]) if math.isinf(p.duration) else math.inf
            start = self.start_ns
            stamps = [start + seconds_to_ns(float(ti)) for ti in t]
            self._reference_pub.publish(path_msg(stamps, x, y, theta, frame_id,
                                                 self.get_clock().now().nanoseconds))
            self.get_logger().info(f'reference: {p.trajectory}, {len(t)} poses over '
                                   f'{t[-1]:.2f} s from t = {start * 1e-9:.3f} s')
        if obstacles:
            self._obstacles_pub.publish(obstacles_msg(table))
            self.get_logger().info(f'obstacles: {len(table)}')
        # each rolling window is checked as it goes out: an endless reference runs past
        # the path_horizon that the parameter check covered
        start = (max(0.0, self._reference_time() - 0.25 * p.path_horizon)
                 if math.isinf(p.duration) else 0.0)
        try:
            speed = check_speed(ref, min(p.duration, p.path_horizon), start)
        except ValueError as err:
            speed = [SceneIssue('error', 'PE', str(err))]
        self._scene.report(check_scene(Obstacles.from_array(table), ref,
                                       horizon=min(p.duration, p.path_horizon)) + speed)


def main(args: Optional[List[str]] = None) -> int:
    """Entry point of the ``scenario`` executable."""
    return run_node(ScenarioNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
