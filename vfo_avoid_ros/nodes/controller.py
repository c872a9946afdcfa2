"""``controller`` executable, node ``vfo_controller``: the VFO+APF law on ROS topics.

Subscribes ``pose`` (geometry_msgs/PoseStamped, best effort: matches any publisher),
``reference`` (nav_msgs/Path, time-parameterised: each pose's stamp is when the robot
must be there) and ``obstacles`` (std_msgs/Float64MultiArray, rows [x, y, r, R]); both
latched inputs accept latched and volatile publishers (see ``qos``). Publishes
``wheel_velocities`` ([omega_R, omega_L] rad/s, scaled by eq. 38-39),
``controller_state`` (one labelled row of ``control.state_row.STATE_FIELDS`` per control step)
and the latched ``obstacle_markers``.

Parameters: every ``ControllerParams`` field, live-tunable, plus ``frame_id`` and
``trigger`` ('timer': a step at control_rate with the latest pose; 'pose': one step per
received pose, as lockstep simulation needs). The law's time is the pose's stamp.

Safety: no pose yet, a pose older than ``pose_timeout`` (or stamped that far ahead of
the node clock), no reference, the robot inside Delta: exact zeros, logged once per
episode. Refused inputs (NaN, bad lengths, bad radii, empty or non-increasing paths)
are dropped with a throttled warning. Right before publishing, a command that is not
finite is replaced by zeros and one above omega_wheel_max is scaled down. On SIGINT or
SIGTERM a last zero command is published.
"""

from __future__ import annotations

from collections import Counter
import math
from typing import Any, List, Optional, Tuple

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.duration import Duration
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.control.controller import ControlOutput, VfoController
from vfo_avoid_ros.control.params import ControllerParams
from vfo_avoid_ros.control.reference_types import Reference
from vfo_avoid_ros.control.scene import check_scene
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.control.wheels import scale_wheels
from vfo_avoid_ros.conversion.messages import (
    InvalidMessageError,
    obstacle_markers,
    obstacles_from_msg,
    pose_from_msg,
    reference_from_msg,
    stamp_seconds,
    state_msg,
    wheels_msg,
)
from vfo_avoid_ros.conversion.node_params import CONTROLLER_NODE, ControllerNodeParams
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.params import ParameterSet
from vfo_avoid_ros.nodes.runtime import run_node, SceneLog
from visualization_msgs.msg import MarkerArray

NODE_NAME = CONTROLLER_NODE
#: longest stretch of a reference checked against A1 at start-up [s]
SCENE_HORIZON = 3600.0
#: throttle period of refused-input warnings [s]
THROTTLE = 1.0
NAN = float('nan')
IN_DELTA = FIELD_INDEX['in_delta']


#: how often the controller looks for a first listener of obstacle_markers [s]
MARKER_CHECK_PERIOD = 0.5


def limit_command(omega_r: float, omega_l: float, limit: float) -> Tuple[float, float]:
    """Apply the last guard before publishing: zeros if not finite, else eq. (38-39) again."""
    if not (math.isfinite(omega_r) and math.isfinite(omega_l)):
        return 0.0, 0.0
    omega_r, omega_l, _ = scale_wheels(omega_r, omega_l, limit)
    return omega_r, omega_l


class ControllerNode(Node):
    """Runs control.controller.VfoController on the pose, reference and obstacle topics."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._scene = SceneLog(self)
        self.params = ParameterSet(self, ControllerParams, on_change=self._on_params)
        self.node_params = ParameterSet(self, ControllerNodeParams, read_only=('trigger',),
                                        on_change=self._on_node_params)
        self.controller = VfoController(self.params.value)
        self.reference: Optional[Reference] = None
        self.obstacles_received = False
        self.steps = 0
        #: refused messages per input topic; accepted references and obstacle lists
        self.refused: Counter = Counter()
        self.applied: Counter = Counter()
        self._pose: Optional[Tuple[float, float, float, float]] = None
        self._stop_reason: Optional[str] = 'not started'  # logs the first running step
        self._wheels_pub = self.create_publisher(
            Float64MultiArray, 'wheel_velocities', qos.RELIABLE,
            qos_overriding_options=qos.overridable())
        self._state_pub = self.create_publisher(
            Float64MultiArray, 'controller_state', qos.RELIABLE,
            qos_overriding_options=qos.overridable())
        self._markers_pub = self.create_publisher(MarkerArray, 'obstacle_markers', qos.LATCHED)
        self._markers_due = False
        # markers are built only once someone listens (10,000 obstacles cost ~0.7 s)
        self.create_timer(MARKER_CHECK_PERIOD, self._markers_if_due)
        self.create_subscription(PoseStamped, 'pose', self._on_pose, qos.SENSOR,
                                 qos_overriding_options=qos.overridable())
        self._reference_sub = qos.LatchedSubscription(self, Path, 'reference',
                                                      self._on_reference)
        self._obstacles_sub = qos.LatchedSubscription(self, Float64MultiArray, 'obstacles',
                                                      self._on_obstacles)
        self._timer = None
        if self.trigger == 'timer':
            self._start_timer()
        self.get_logger().info(
            f'trigger {self.trigger}, control_rate {self.params.value.control_rate:g} Hz, '
            f'k1 {self.params.value.k1:g}, kp {self.params.value.kp:g}, '
            f'omega_wheel_max {self.params.value.omega_wheel_max:g} rad/s')

    # -- properties ---------------------------------------------------------------------
    @property
    def trigger(self) -> str:
        """'timer' or 'pose'."""
        return self.node_params.value.trigger

    @property
    def ready(self) -> bool:
        """True once a reference and an obstacle list were received."""
        return self.reference is not None and self.obstacles_received

    # -- parameters ---------------------------------------------------------------------
    def _on_params(self, old: ControllerParams, new: ControllerParams) -> None:
        self.controller.set_params(new)
        changed = [f'{k} {getattr(old, k)!r} -> {getattr(new, k)!r}'
                   for k in vars(new) if getattr(old, k) != getattr(new, k)]
        self.get_logger().info('parameters changed: ' + ', '.join(changed))
        if new.control_rate != old.control_rate and self._timer is not None:
            self.destroy_timer(self._timer)
            self._start_timer()
        self._check_scene()

    def _on_node_params(self, _old: ControllerNodeParams, _new: ControllerNodeParams) -> None:
        if self.obstacles_received:
            self._publish_markers()

    def _start_timer(self) -> None:
        self._timer = self.create_timer(1.0 / self.params.value.control_rate, self._on_timer)

    # -- inputs -------------------------------------------------------------------------
    def _on_pose(self, msg: PoseStamped) -> None:
        try:
            self._pose = pose_from_msg(msg)
        except InvalidMessageError as err:
            self.refused['pose'] += 1
            self.get_logger().warning(f'pose refused: {err}', throttle_duration_sec=THROTTLE)
            if self.trigger == 'pose':  # still answer, with zeros
                self._publish(self.controller.zero(stamp_seconds(msg.header.stamp),
                                                   (NAN, NAN, NAN), 'pose refused'), str(err))
            return
        if self.trigger == 'pose':
            self._control()

    def _on_reference(self, msg: Path) -> None:
        try:
            reference, start = reference_from_msg(msg)
        except InvalidMessageError as err:
            self.refused['reference'] += 1
            self.get_logger().warning(f'reference refused: {err}',
                                      throttle_duration_sec=THROTTLE)
            return
        self.controller.set_reference(reference, start)
        self.reference = reference
        self.applied['reference'] += 1
        self.get_logger().info(f'reference: {len(msg.poses)} poses, {reference.duration:.2f} s'
                               f' from t = {start:.3f} s')
        self._check_scene()

    def _on_obstacles(self, msg: Float64MultiArray) -> None:
        try:
            table = obstacles_from_msg(msg)
        except InvalidMessageError as err:
            self.refused['obstacles'] += 1
            self.get_logger().warning(f'obstacles refused: {err}',
                                      throttle_duration_sec=THROTTLE)
            return
        self.controller.set_obstacles(table)
        self.obstacles_received = True
        self.applied['obstacles'] += 1
        self.get_logger().info(f'obstacles: {len(table)}')
        self._publish_markers()
        self._check_scene()

    def _markers_if_due(self) -> None:
        if self._markers_due:
            self._publish_markers()

    def _publish_markers(self) -> None:
        self._markers_due = self._markers_pub.get_subscription_count() == 0
        if self._markers_due:
            return
        self._markers_pub.publish(obstacle_markers(self.controller.obstacles.as_array(),
                                                   self.node_params.value.frame_id))

    def _check_scene(self) -> None:
        p = self.params.value
        horizon = SCENE_HORIZON
        if self.reference is not None:
            horizon = min(self.reference.duration, SCENE_HORIZON)
        start = None if self._pose is None else self._pose[1:3]
        self._scene.report(check_scene(
            self.controller.obstacles, self.reference, start, p.omega_wheel_max,
            p.wheel_radius, p.control_rate, p.expected_delay, horizon))

    # -- the control step ---------------------------------------------------------------
    def _on_timer(self) -> None:
        self._control()

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _control(self) -> None:
        """One control step with the latest pose (or a zero command saying why)."""
        now = self._now()
        timeout = self.params.value.pose_timeout
        if self._pose is None:
            self._publish(self.controller.zero(now, (NAN, NAN, NAN), 'no pose yet'))
            return
        if not self.obstacles_received:  # never drive blind: an empty list is a list
            self._publish(self.controller.zero(now, self._pose[1:], 'no obstacle list yet'))
            return
        t, x, y, theta = self._pose
        age = now - t
        if age > timeout:
            self._publish(self.controller.zero(now, (x, y, theta), 'stale pose'),
                          f'the pose is {age:.3f} s old (pose_timeout {timeout:g} s; check '
                          'use_sim_time if this persists)')
        elif age < -timeout:
            self._publish(self.controller.zero(now, (x, y, theta), 'pose from the future'),
                          f'the pose stamp is {-age:.3f} s ahead of the node clock (check '
                          'use_sim_time)')
        else:
            self._publish(self._step(t, x, y, theta, now))

    def _step(self, t: float, x: float, y: float, theta: float, now: float) -> ControlOutput:
        """Run the controller's step; should it ever raise, the robot stops instead of the node."""
        try:
            return self.controller.step(t, x, y, theta, now)
        except (ArithmeticError, ValueError) as err:
            self.get_logger().error(f'control step failed ({err!r}): zero command',
                                    throttle_duration_sec=THROTTLE)
            return self.controller.zero(now, (x, y, theta), f'control step failed: {err}')

    def _publish(self, out: ControlOutput, detail: str = '') -> None:
        """Guard, publish wheel_velocities and controller_state of one step."""
        self._report(out, detail)
        p = self.params.value
        omega_r, omega_l = limit_command(out.omega_R, out.omega_L, p.omega_wheel_max)
        if (omega_r, omega_l) != (out.omega_R, out.omega_L):
            self.get_logger().error(
                f'command ({out.omega_R!r}, {out.omega_L!r}) rad/s outside the limit '
                f'{p.omega_wheel_max:g}: sent ({omega_r:g}, {omega_l:g})',
                throttle_duration_sec=THROTTLE)
        self._wheels_pub.publish(wheels_msg(omega_r, omega_l))
        self._state_pub.publish(state_msg(out.row))
        self.steps += 1

    def _report(self, out: ControlOutput, detail: str) -> None:
        """Log once when the robot is stopped (and why), and when it runs again."""
        reason = out.reason
        if reason == self._stop_reason:
            return
        self._stop_reason = reason
        text = f'zero command: {reason}' + (f': {detail}' if detail else '')
        if reason is None:
            self.get_logger().info('control running')
        elif out.row[IN_DELTA] == 1.0 or reason.startswith('non-finite'):
            self.get_logger().error(text)
        elif reason.startswith('reference finished'):
            self.get_logger().info(reason)
        else:
            self.get_logger().warning(text)

    # -- shutdown -----------------------------------------------------------------------
    def stop(self) -> None:
        """Publish an exact zero command and wait (briefly) until it is acknowledged."""
        self._wheels_pub.publish(wheels_msg(0.0, 0.0))
        self._wheels_pub.wait_for_all_acked(Duration(seconds=0.5))

    def on_exit(self) -> None:
        """Stop the robot; called by main() before the node is destroyed."""
        try:
            self.stop()
        except Exception as err:  # the context may be gone already
            self.get_logger().error(f'could not publish the final zero command: {err}')


def main(args: Optional[List[str]] = None) -> int:
    """Entry point of the ``controller`` executable."""
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
