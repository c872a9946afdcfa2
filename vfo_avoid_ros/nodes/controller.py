"""``controller`` executable, node ``vfo_controller``: the VFO+APF law on ROS topics.

Inputs (QoS in ``nodes.qos``):
  pose source (``pose_source``, read-only): ``pose`` geometry_msgs/PoseStamped (mocap,
      vision), ``odom`` nav_msgs/Odometry (diff_drive_controller, robot_localization) or
      ``pose`` geometry_msgs/PoseWithCovarianceStamped (AMCL); best effort, so it matches
      any publisher. Its frame must be ``expected_frame`` (default: the Path's frame).
  ``reference`` nav_msgs/Path, time-parameterised: each pose's stamp is when the robot
      must be there. A Path that agrees with the current one where their times overlap
      continues the mission (the freezing's schedule carries over); any other is a new
      mission (control.missions).
  ``obstacles`` std_msgs/Float64MultiArray, rows [x, y, r, R].
Outputs (``command_output``, read-only): ``wheel_velocities`` Float64MultiArray
  [omega_R, omega_L] rad/s, scaled by eq. (38-39) (ros2_control's
  JointGroupVelocityController with joints [right, left] takes it), and/or ``cmd_vel``
  geometry_msgs/TwistStamped (v = u2, w = u1 after the scaling; diff_drive_controller).
  Also ``controller_state`` (one labelled row of control.state_row.STATE_FIELDS per
  step), the latched ``obstacle_markers``, and diagnostic_msgs/DiagnosticArray on
  ``/diagnostics``.

Triggers (``trigger``, read-only): 'pose' (default) runs one step per received pose, the
lowest latency, with a watchdog at control_rate that sends exact zeros while the pose is
stale; 'timer' runs one step per 1/control_rate with the latest pose, taken at the tick
(nodes.polled: poses do not wake the executor), and sends each command ``command_phase``
after its tick was due (nodes.command_phase).

Nothing slow runs on the control path: obstacle lists and Paths are taken serialized,
then parsed, checked (A1, A3, margins) and turned into markers in a child process
(nodes.input_prep), fed by one input thread (nodes.input_worker: latest wins), and swapped
in right after a control step, with the markers (serialized in the child): the swap, the
rebuild of the screening's short list and the publication of a large message then use
the slack after a command, not the moments before a tick (rclpy holds the interpreter
lock while DDS writes a message: from the input thread that would delay a step). While no
step runs they are applied at once. Until then the controller keeps running with the
previous inputs, and a refused input changes nothing.

Safety: no pose yet, a pose older than the pose timeout (``pose_timeout``, or 3 periods
of ``pose_rate``; also a stamp that far ahead of the node clock), a pose in the wrong
frame, no reference, no obstacle list yet, the robot inside Delta: exact zeros, logged
once per episode. Refused inputs (NaN, bad lengths, bad radii, empty or non-increasing
paths) are dropped with a throttled warning. Right before publishing, a command that is
not finite is replaced by zeros and one above omega_wheel_max is scaled down (both are
reported as errors: that guard must never be what keeps the output clean). On SIGINT or
SIGTERM a last zero command is published.
"""

from __future__ import annotations

from collections import Counter, deque
import math
import sys
import time
from typing import Any, Deque, Dict, List, Optional, Tuple

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.timer import Timer
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.nodes import CONTROLLER_NODE, ControllerNodeParams
from vfo_avoid_ros.config.params import ControllerParams, effective_pose_timeout
from vfo_avoid_ros.control.controller import ControlOutput, VfoController
from vfo_avoid_ros.control.references import SampledReference
from vfo_avoid_ros.control.scene import SceneIssue
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.control.wheels import scale_wheels, wheels_to_unicycle
from vfo_avoid_ros.conversion.messages import (
    diagnostic_array,
    InvalidMessageError,
    pose_from_covariance_msg,
    pose_from_msg,
    pose_from_odometry,
    stamp_seconds,
    state_msg,
    twist_msg,
    wheels_msg,
)
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.command_phase import CommandPhase
from vfo_avoid_ros.nodes.controller_status import controller_statuses, flags, state_name
from vfo_avoid_ros.nodes.input_prep import InForce, PreparerProcess, Situation
from vfo_avoid_ros.nodes.input_worker import InputWorker
from vfo_avoid_ros.nodes.params import ParameterSet
from vfo_avoid_ros.nodes.polled import monotonic_of, PolledGroup, take_all
from vfo_avoid_ros.nodes.runtime import realtime_priority, run_node, SceneLog
from visualization_msgs.msg import MarkerArray

NODE_NAME = CONTROLLER_NODE
#: throttle period of refused-input warnings [s]
THROTTLE = 1.0
NAN = float('nan')
IN_DELTA = FIELD_INDEX['in_delta']
#: how often the controller looks for a first listener of obstacle_markers [s]
MARKER_CHECK_PERIOD = 0.5
#: prepared inputs and markers wait for the end of the next control step unless none has
#: run for this many control periods (no pose yet, poses stopped): then they go at once
STEP_WAIT = 1.5
#: the pose topic and message type of each pose_source
POSE_TOPICS = {'pose': ('pose', PoseStamped, pose_from_msg),
               'odometry': ('odom', Odometry, pose_from_odometry),
               'pose_with_covariance': ('pose', PoseWithCovarianceStamped,
                                        pose_from_covariance_msg)}
#: steps kept for the rate and gap statistics of the diagnostics
STATS_WINDOW = 512


def period_ns(seconds: float) -> int:
    """Return a timer period of ``seconds`` in ns (at least 1)."""
    return max(1, int(round(seconds * 1e9)))


def arm_once(timer: Timer, seconds: float) -> None:
    """Make a one-shot timer (its callback cancels it) fire ``seconds`` from now."""
    timer.timer_period_ns = period_ns(seconds)
    timer.reset()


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
        self.node_params = ParameterSet(self, ControllerNodeParams,
                                        on_change=self._on_node_params)
        self.controller = VfoController(self.params.value)
        self.reference: Optional[SampledReference] = None
        self._reference_start = 0.0
        self._reference_samples: Optional[Tuple[np.ndarray, ...]] = None
        self.reference_frame = ''
        self.obstacles_received = False
        self.steps = 0
        self.watchdog_steps = 0      # steps the stale-pose watchdog ran ('pose' trigger)
        #: refused messages per input topic; applied references and obstacle lists;
        #: commands the last guard had to change (never expected)
        self.refused: Counter = Counter()
        self.applied: Counter = Counter()
        self.unchanged: Counter = Counter()   # inputs equal to the one in force: skipped
        self._in_force_bytes: Dict[str, bytes] = {}
        self.guard_interventions = 0
        self.new_missions = 0
        self._mission_running = False   # a fresh command sent since the mission began
        self._pose: Optional[Tuple[float, float, float, float]] = None
        self._pose_wall: Optional[float] = None     # steady time the pose arrived [s]
        self._stale_since: Optional[float] = None   # steady time of the watchdog's 1st zero
        self._pose_arrivals: Deque[float] = deque(maxlen=STATS_WINDOW)
        self._fresh_steps: Deque[float] = deque(maxlen=STATS_WINDOW)   # steady times
        self._last_out: Optional[ControlOutput] = None
        self._stop_reason: Optional[str] = 'not started'  # logs the first running step
        self._scene_issues: List[SceneIssue] = []
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._clock_now = self.get_clock().handle.get_now   # the node clock, read at once
        self._pose_timeout = effective_pose_timeout(self.params.value)
        # one message per output, built at the first step and refilled at each next one
        # (rclpy serializes a message as it publishes it)
        self._wheels_out: Optional[Float64MultiArray] = None
        self._state_out: Optional[Float64MultiArray] = None
        out = self.node_params.value.command_output
        self._on_each_pose = self.trigger == 'pose'   # read-only
        self._wheels_pub = None
        self._twist_pub = None
        if out in ('wheels', 'both'):
            self._wheels_pub = self.create_publisher(
                Float64MultiArray, 'wheel_velocities', qos.RELIABLE,
                qos_overriding_options=qos.overridable(), event_callbacks=qos.no_events())
        if out in ('twist', 'both'):
            self._twist_pub = self.create_publisher(
                TwistStamped, 'cmd_vel', qos.RELIABLE, qos_overriding_options=qos.overridable(),
                event_callbacks=qos.no_events())
        self._state_pub = self.create_publisher(
            Float64MultiArray, 'controller_state', qos.RELIABLE,
            qos_overriding_options=qos.overridable(), event_callbacks=qos.no_events())
        self._markers_pub = self.create_publisher(MarkerArray, 'obstacle_markers', qos.LATCHED,
                                                  event_callbacks=qos.no_events())
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics',
                                                      qos.RELIABLE,
                                                      event_callbacks=qos.no_events())
        self._markers_wanted = False   # the list in force has no markers out yet
        self._markers_asked = -math.inf   # steady time markers were last asked for
        #: prepared inputs (kind, (message, result)) waiting for the end of a step, in order
        self._after_step: List[Tuple[str, Tuple[Any, Any]]] = []
        self._last_control: Optional[float] = None    # steady time of the last _control
        # fires once, STEP_WAIT periods after an input was prepared while steps ran
        self._overdue_timer = self.create_timer(1.0, self._end_of_step_overdue,
                                                clock=self._steady, autostart=False)
        self._inputs = PreparerProcess(f'{self.get_name()}-inputs', self._in_force)
        self._worker = InputWorker(self, self._prepare, self._apply, self._refuse_input,
                                   interrupt=self._inputs.stop)
        self.create_timer(MARKER_CHECK_PERIOD, self._markers_if_due, clock=self._steady)
        # fires once, when markers_rate allows the markers of a list that came too soon
        self._markers_timer = self.create_timer(1.0, self._markers_if_due, clock=self._steady,
                                                autostart=False)
        topic, msg_type, self._parse_pose = POSE_TOPICS[self.node_params.value.pose_source]
        self.pose_topic = topic
        # 'timer': the tick takes the poses (no executor wake per pose, nodes.polled)
        self._pose_sub = self.create_subscription(
            msg_type, topic, self._on_pose, qos.SENSOR,
            callback_group=None if self._on_each_pose else PolledGroup(),
            qos_overriding_options=qos.overridable(),
            event_callbacks=qos.no_events(subscription=True))
        self._reference_sub = qos.LatchedSubscription(
            self, Path, 'reference', lambda data: self._submit('reference', data), raw=True)
        self._obstacles_sub = qos.LatchedSubscription(
            self, Float64MultiArray, 'obstacles', lambda data: self._submit('obstacles', data),
            raw=True)
        self._timer = None
        self._command_phase: Optional[CommandPhase] = None   # the timer trigger's
        self._start_timer()
        self.create_timer(self.node_params.value.diagnostics_period, self._publish_diagnostics,
                          clock=self._steady)
        p = self.params.value
        self.get_logger().info(
            f'trigger {self.trigger}, pose from {topic} ({self.node_params.value.pose_source}),'
            f' commands on {out}, control_rate {p.control_rate:g} Hz, k1 {p.k1:g}, '
            f'kp {p.kp:g}, omega_wheel_max {p.omega_wheel_max:g} rad/s, pose timeout '
            f'{self._pose_timeout:.3f} s')

    # -- properties ---------------------------------------------------------------------
    @property
    def trigger(self) -> str:
        """Return the trigger: 'pose' or 'timer'."""
        return self.node_params.value.trigger

    @property
    def ready(self) -> bool:
        """Tell whether a reference and an obstacle list are in force."""
        return self.reference is not None and self.obstacles_received

    @property
    def inputs_idle(self) -> bool:
        """Tell whether every received reference and obstacle list has been handled."""
        return self._worker.idle and not self._after_step

    # -- parameters ---------------------------------------------------------------------
    def _on_params(self, old: ControllerParams, new: ControllerParams) -> None:
        self.controller.set_params(new)
        self._pose_timeout = effective_pose_timeout(new)
        changed = [f'{k} {getattr(old, k)!r} -> {getattr(new, k)!r}'
                   for k in vars(new) if getattr(old, k) != getattr(new, k)]
        self.get_logger().info('parameters changed: ' + ', '.join(changed))
        if new.control_rate != old.control_rate:
            self.destroy_timer(self._timer)
            self._start_timer()
        self._submit('check', None)   # the scene checks depend on the parameters

    def _on_node_params(self, _old: ControllerNodeParams, new: ControllerNodeParams) -> None:
        if self._command_phase is not None:
            self._command_phase.phase = new.command_phase
        if self.obstacles_received:
            self._request_markers()

    def _start_timer(self) -> None:
        """Start the control timer ('timer') or the stale-pose watchdog ('pose')."""
        period = 1.0 / self.params.value.control_rate
        if self.trigger == 'timer':
            self._timer = self.create_timer(period, self._control)
            self._command_phase = CommandPhase(
                self._timer, lambda: self._clock_now().nanoseconds,
                self.node_params.value.command_phase)
        else:
            self._timer = self.create_timer(period, self._watchdog, clock=self._steady)
        self._timer_period_ns = self._timer.timer_period_ns

    def _set_timer_period(self, seconds: float) -> None:
        period = period_ns(seconds)
        if period != self._timer_period_ns:
            self._timer.timer_period_ns = period
            self._timer_period_ns = period

    def _arm_watchdog(self) -> None:
        """Make the watchdog fire one pose timeout after this pose ('pose' trigger).

        Not one control period: poses from a 45 Hz camera come a little late about every
        other period, and a watchdog woken just before each of them would delay it.
        """
        self._set_timer_period(self._pose_timeout)
        self._timer.reset()

    # -- slow inputs: prepared by the child process, applied between steps -------------
    def _submit(self, kind: str, data: Any) -> None:
        """Hand an input (serialized) to the input thread, with the situation it meets.

        A message byte for byte the one in force (a perception node republishing an
        unchanged list every frame) changes nothing and is not prepared again.
        """
        if data is not None and data == self._in_force_bytes.get(kind):
            self.unchanged[kind] += 1
            return
        self._worker.submit(kind, (data, self._situation()))

    def _situation(self) -> Situation:
        schedule = self.controller.schedule
        pose = self._pose
        return Situation(self.params.value, None if pose is None else pose[1:3],
                         self._mission_running,
                         None if schedule is None else schedule.reached_time)

    def _in_force(self) -> InForce:
        return InForce(self.controller.obstacles, self.reference, self._reference_start,
                       self._reference_samples)

    def _prepare(self, kind: str, item: Tuple[Any, Situation]) -> Tuple[Any, Any]:
        """Prepare one input in the child (on the input thread; raises to refuse it).

        Return (the serialized message, the prepared result).
        """
        data = item[0]
        return data, self._inputs.call(kind, *item)

    def _refuse_input(self, kind: str, err: BaseException) -> None:
        self.refused[kind] += 1
        if not isinstance(err, InvalidMessageError):
            self.get_logger().error(f'{kind} could not be prepared ({err!r}): ignored',
                                    throttle_duration_sec=THROTTLE)
            return
        self.get_logger().warning(f'{kind} refused: {err}', throttle_duration_sec=THROTTLE)

    def _apply(self, kind: str, prepared: Tuple[Any, Any]) -> None:
        """Take a prepared input (executor's thread): in force at the end of the next step."""
        self._after_step.append((kind, prepared))
        if self._steps_stopped():
            self._end_of_step()   # no step to wait for
            return
        arm_once(self._overdue_timer, self._step_wait())   # should no step come

    def _end_of_step_overdue(self) -> None:
        self._overdue_timer.cancel()
        if self._after_step:   # no step came since
            self._end_of_step()

    def _end_of_step(self) -> None:
        """Put the prepared inputs in force, in order; publish the markers prepared."""
        waiting, self._after_step = self._after_step, []
        for kind, prepared in waiting:
            self._put_in_force(kind, prepared)

    def _step_wait(self) -> float:
        """Return STEP_WAIT control periods [s]."""
        return STEP_WAIT / self.params.value.control_rate

    def _steps_stopped(self) -> bool:
        """Tell whether no control step ran for STEP_WAIT control periods."""
        last = self._last_control
        return last is None or time.monotonic() - last > self._step_wait()

    def _put_in_force(self, kind: str, prepared: Tuple[Any, Any]) -> None:
        data, result = prepared
        if kind in ('obstacles', 'reference'):
            self._in_force_bytes[kind] = data
        if kind == 'obstacles':
            changed = len(result.obstacles) != len(self.controller.obstacles)
            self.controller.set_obstacles(result.obstacles)
            self.applied['obstacles'] += 1
            # a perception node republishes every frame: a line per change in the count
            if changed or not self.obstacles_received:
                self.get_logger().info(f'obstacles: {len(result.obstacles)}')
            self.obstacles_received = True
            self._request_markers()
            self._report_scene(result.issues)
        elif kind == 'reference':
            reference = result.reference
            self.controller.set_reference(reference, result.start, result.new_mission)
            self.reference, self._reference_start = reference, result.start
            self._reference_samples, self.reference_frame = result.samples, result.frame_id
            self.applied['reference'] += 1
            self.new_missions += int(result.new_mission)
            self._mission_running &= not result.new_mission
            self.get_logger().info(
                f'reference ({"new mission" if result.new_mission else "continued"}): '
                f'{result.poses} poses, {reference.duration:.2f} s from t = '
                f'{result.start:.3f} s, frame {result.frame_id!r}')
            self._report_scene(result.issues)
        elif kind == 'check':
            self._report_scene(result)
        elif kind == 'markers':
            self._markers_pub.publish(result)   # serialized already

    def _report_scene(self, issues: List[SceneIssue]) -> None:
        self._scene_issues = list(issues)
        self._scene.report(issues)

    # -- markers: built off the control path, once someone listens ---------------------
    def _request_markers(self) -> None:
        """Ask for the markers of the list in force (once someone listens, at markers_rate)."""
        self._markers_wanted = True
        self._markers_if_due()

    def _markers_if_due(self) -> None:
        self._markers_timer.cancel()
        if not self._markers_wanted or self._markers_pub.get_subscription_count() == 0:
            return   # nothing new, or nobody listens: the periodic check looks again
        now = time.monotonic()
        wait = self._markers_asked + 1.0 / self.node_params.value.markers_rate - now
        if wait > 0.0:
            arm_once(self._markers_timer, wait)
            return
        self._markers_wanted, self._markers_asked = False, now
        self._submit('markers', self.node_params.value.frame_id)

    # -- the pose -----------------------------------------------------------------------
    def _on_pose(self, msg: Any) -> None:
        self._take_pose(msg, time.monotonic())

    def _take_polled_poses(self) -> None:
        """'timer' trigger: take the poses that came since the last tick (the newest counts)."""
        for msg, received_ns in take_all(self._pose_sub):
            self._take_pose(msg, monotonic_of(received_ns))

    def _take_pose(self, msg: Any, arrived: float) -> None:
        """Check a pose that arrived at steady time ``arrived``; on 'pose', step on it."""
        try:
            pose = self._parse_pose(msg)
            reason = self._frame_problem(msg.header.frame_id)
            if reason:
                raise InvalidMessageError(reason)
        except InvalidMessageError as err:
            self.refused['pose'] += 1
            self.get_logger().error(f'{self.pose_topic} refused: {err}',
                                    throttle_duration_sec=THROTTLE)
            if self._on_each_pose:  # still answer, with zeros
                self._publish(self.controller.zero(stamp_seconds(msg.header.stamp),
                                                   (NAN, NAN, NAN), 'pose refused'), str(err))
            return
        self._pose, self._pose_wall, self._stale_since = pose, arrived, None
        if self._on_each_pose:
            self._control()
            self._arm_watchdog()   # after the command: nothing to wait for before it
        self._pose_arrivals.append(arrived)

    def _frame_problem(self, frame_id: str) -> Optional[str]:
        """Say why a pose in ``frame_id`` cannot be used (None: it can)."""
        configured = self.node_params.value.expected_frame
        expected = configured or self.reference_frame
        if expected and frame_id != expected:
            source = 'expected_frame' if configured else 'the reference Path frame'
            return (f'pose in frame {frame_id!r}, expected {expected!r} ({source}): no '
                    'transform is applied')
        return None

    # -- the control step ---------------------------------------------------------------
    def _now(self) -> float:
        return self._clock_now().nanoseconds * 1e-9

    def _simulated_time(self) -> bool:
        return self.get_clock().ros_time_is_active

    def _watchdog(self) -> None:
        """Send zeros at control_rate while the pose is stale ('pose' trigger; steady clock).

        Stale means older than the pose timeout on the node clock and no pose received
        for that long on the steady clock, so that a simulation slower or faster than
        real time (or in lockstep) is judged by its own time only when poses really stop.
        """
        self._set_timer_period(1.0 / self.params.value.control_rate)
        if self._pose is None or self._pose_wall is None:
            return
        timeout = self._pose_timeout
        now_wall = time.monotonic()
        if now_wall - self._pose_wall > timeout and self._now() - self._pose[0] > timeout:
            if self._stale_since is None:
                self._stale_since = now_wall
            self.watchdog_steps += 1
            self._control()

    def _control(self) -> None:
        """Run one control step, then what waits for a step's end (prepared inputs)."""
        if self._command_phase is not None and not self._simulated_time():
            self._command_phase.tick()
        if not self._on_each_pose:
            self._take_polled_poses()
        self._command()
        self._end_of_step()   # the command is out; the next step is a period away
        self._last_control = time.monotonic()

    def _command(self) -> None:
        """Send the command of the latest pose (or a zero command saying why)."""
        now = self._now()
        timeout = self._pose_timeout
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
                          f'the pose is {age:.3f} s old (pose timeout {timeout:g} s; check '
                          'use_sim_time if this persists)')
        elif age < -timeout:
            self._publish(self.controller.zero(now, (x, y, theta), 'pose from the future'),
                          f'the pose stamp is {-age:.3f} s ahead of the node clock (check '
                          'use_sim_time)')
        else:
            out = self._step(t, x, y, theta, now)
            self._publish(out)
            self.controller.between_steps()
            if out.reason is None or out.reason.startswith('reference finished'):
                self._fresh_steps.append(time.monotonic())
                self._mission_running = True

    def _step(self, t: float, x: float, y: float, theta: float, now: float) -> ControlOutput:
        """Run the controller's step; should it ever raise, the robot stops, not the node."""
        try:
            return self.controller.step(t, x, y, theta, now)
        except (ArithmeticError, ValueError) as err:
            self.get_logger().error(f'control step failed ({err!r}): zero command',
                                    throttle_duration_sec=THROTTLE)
            return self.controller.zero(now, (x, y, theta), f'control step failed: {err}')

    def _publish(self, out: ControlOutput, detail: str = '') -> None:
        """Guard and publish the commands, then controller_state and the log of one step."""
        p = self.params.value
        omega_r, omega_l = limit_command(out.omega_R, out.omega_L, p.omega_wheel_max)
        if (omega_r, omega_l) != (out.omega_R, out.omega_L):
            self.guard_interventions += 1
            self.get_logger().error(
                f'command ({out.omega_R!r}, {out.omega_L!r}) rad/s outside the limit '
                f'{p.omega_wheel_max:g}: sent ({omega_r:g}, {omega_l:g})',
                throttle_duration_sec=THROTTLE)
        if self._command_phase is not None:
            self._command_phase.wait()   # the tick's phase (nothing noted: at once)
        if self._wheels_pub is not None:
            self._wheels_out = wheels_msg(omega_r, omega_l, self._wheels_out)
            self._wheels_pub.publish(self._wheels_out)
        if self._twist_pub is not None:
            w, v = wheels_to_unicycle(omega_r, omega_l, p.wheel_radius, p.wheel_base)
            self._twist_pub.publish(twist_msg(self._clock_now().nanoseconds, v, w,
                                              self.node_params.value.cmd_vel_frame_id))
        self._state_out = state_msg(out.row, self._state_out)
        self._state_pub.publish(self._state_out)
        self._last_out = out
        self.steps += 1
        self._report(out, detail)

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

    # -- diagnostics --------------------------------------------------------------------
    def status(self) -> Dict[str, Any]:
        """Return the node's state as the diagnostics report it (plain values)."""
        now_wall = time.monotonic()
        period = self.node_params.value.diagnostics_period
        fresh = [t for t in self._fresh_steps if t > now_wall - period]
        poses = [t for t in self._pose_arrivals if t > now_wall - period]
        steps = list(self._fresh_steps)
        gaps = np.diff(steps) if len(steps) > 1 else []   # the deque keeps STATS_WINDOW
        return {
            'state': state_name(self._last_out),
            'stop_reason': '' if self._last_out is None else (self._last_out.reason or ''),
            **flags(self._last_out),
            'pose_age_s': (math.nan if self._pose is None else self._now() - self._pose[0]),
            'pose_rate_hz': len(poses) / period,
            'control_rate_hz': len(fresh) / period,
            'largest_gap_s': float(np.max(gaps)) if len(gaps) else math.nan,
            'pose_timeout_s': self._pose_timeout,
            'obstacles': len(self.controller.obstacles), 'reference_s': (
                math.nan if self.reference is None else self.reference.duration),
            'refused': dict(self.refused), 'guard_interventions': self.guard_interventions,
            'scene_issues': len(self._scene_issues),
        }

    def _publish_diagnostics(self) -> None:
        statuses = controller_statuses(self.get_fully_qualified_name(), self.status(),
                                       self.pose_topic, self._scene_issues)
        self._diagnostics_pub.publish(diagnostic_array(self.get_clock().now().nanoseconds,
                                                       statuses))

    # -- scheduling ---------------------------------------------------------------------
    def take_realtime_priority(self) -> bool:
        """Run the calling thread (the one that spins this node) at realtime_priority.

        Called by main() once the input thread and process run (they keep normal
        scheduling). Return whether the thread now runs under SCHED_FIFO.
        """
        priority = self.node_params.value.realtime_priority
        if priority == 0:
            return False
        refused = realtime_priority(priority)
        if refused:
            self.get_logger().warning(
                f'realtime_priority {priority} refused ({refused}): normal scheduling. Grant '
                'CAP_SYS_NICE or an rtprio limit (limits.conf), or set realtime_priority 0')
            return False
        self.get_logger().info(f'control steps under SCHED_FIFO, priority {priority}')
        return True

    # -- shutdown -----------------------------------------------------------------------
    def stop(self) -> None:
        """Publish an exact zero command and wait (briefly) until it is acknowledged."""
        if self._wheels_pub is not None:
            self._wheels_pub.publish(wheels_msg(0.0, 0.0))
            self._wheels_pub.wait_for_all_acked(Duration(seconds=0.5))
        if self._twist_pub is not None:
            self._twist_pub.publish(twist_msg(self.get_clock().now().nanoseconds, 0.0, 0.0,
                                              self.node_params.value.cmd_vel_frame_id))
            self._twist_pub.wait_for_all_acked(Duration(seconds=0.5))

    def on_exit(self) -> None:
        """Stop the robot; called by main() before the node is destroyed."""
        try:
            self.stop()
        except Exception as err:  # the context may be gone already
            self.get_logger().error(f'could not publish the final zero command: {err}')

    def destroy_node(self) -> None:
        """Stop the input thread and process, then destroy the node."""
        self._worker.stop()
        super().destroy_node()


#: GIL switch interval of the controller process [s]: while the input worker runs, the
#: control thread waits at most about this long for the interpreter (Python's default 5 ms
#: would be a quarter of a 45 Hz period)
SWITCH_INTERVAL = 5e-4


def main(args: Optional[List[str]] = None) -> int:
    """Entry point of the ``controller`` executable."""
    sys.setswitchinterval(SWITCH_INTERVAL)
    return run_node(ControllerNode, args, before_spin=ControllerNode.take_realtime_priority)


if __name__ == '__main__':
    raise SystemExit(main())
