"""``scenario`` executable, node ``scenario``: the reference trajectory and the obstacles.

Publishes, latched (transient local, reliable, depth 1):

``reference``  nav_msgs/Path of control.references.path_samples over ``path_horizon`` at
               ``path_resolution``; pose k is stamped start + t_k (the time the robot
               must be there), its orientation is theta_d. The start is ``start_time``
               on the node clock, or the node's time at start-up when that is 0.
``obstacles``  std_msgs/Float64MultiArray, rows [x, y, r, R] (layout 'obstacles' x
               'fields'). Moving obstacles (``obstacle_motion`` not 'static', see
               plant.obstacle_motion) go out as rows [x, y, r, R, vx, vy] ('fields' 6)
               with their current positions and velocities, republished at
               ``obstacle_rate``.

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
from vfo_avoid_ros.plant.obstacle_motion import ObstacleMotion, scene_motion

NODE_NAME = SCENARIO_NODE
#: a Path longer than this is refused (path_horizon / path_resolution too large)
MAX_PATH_POSES = 200_000
#: fields whose change republishes only the obstacles
OBSTACLE_FIELDS = frozenset({'obstacles', 'obstacle_motion', 'obstacle_velocities',
                             'obstacle_speed', 'obstacle_box', 'obstacle_rate'})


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
        self._motion: Optional[ObstacleMotion] = None
        self._obstacle_timer = None   # republishes moving obstacles at obstacle_rate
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
            self._start_motion(p)
            self._publish_obstacles()
            self.get_logger().info(f'obstacles: {len(table)}'
                                   + ('' if self._motion is None else f', {p.obstacle_motion}'))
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

    def _start_motion(self, p: ScenarioParams) -> None:
        """Set up the obstacles' motion and the timer that republishes them (moving only)."""
        self._motion = scene_motion(p)
        if self._obstacle_timer is not None:
            self.destroy_timer(self._obstacle_timer)
            self._obstacle_timer = None
        if self._motion is not None:
            self._obstacle_timer = self.create_timer(1.0 / p.obstacle_rate,
                                                     self._publish_obstacles)

    def _publish_obstacles(self) -> None:
        """Publish the obstacles: as given, or moving ones where they are now."""
        if self._motion is None:
            self._obstacles_pub.publish(obstacles_msg(obstacle_table(self.params.value)))
            return
        t = self._reference_time() + self.params.value.start_time   # the motion's clock
        self._obstacles_pub.publish(obstacles_msg(self._motion.rows(t)))


def main(args: Optional[List[str]] = None) -> int:
    """Entry point of the ``scenario`` executable."""
    return run_node(ScenarioNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
