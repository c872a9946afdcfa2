"""``controller`` executable, node ``vfo_controller``: the VFO+APF law on ROS topics.

Inputs (QoS in ``nodes.qos``):
  pose source (``pose_source``, read-only): ``pose`` geometry_msgs/PoseStamped (mocap,
      vision), ``odom`` nav_msgs/Odometry (diff_drive_controller, robot_localization) or
      ``pose`` geometry_msgs/PoseWithCovarianceStamped (AMCL); best effort, so it matches
      any publisher. Its frame must be ``expected_frame`` (default: the Path's frame), an
      Odometry's child frame ``expected_child_frame`` (docs/interfaces.md, "Frames").
  ``reference`` nav_msgs/Path, time-parameterised: each pose's stamp is when the robot
      must be there. A Path that agrees with the current one where their times overlap
      continues the mission (the freezing's schedule carries over); any other is a new
      mission (control.missions).
  ``obstacles`` std_msgs/Float64MultiArray, rows [x, y, r, R] or [x, y, r, R, vx, vy], in
      ``obstacles_frame`` (default: the Path's); a list in a frame the poses are not in is
      refused.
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

The node composes its collaborators and keeps the wiring, the parameters and the step; a
pose travels as an argument from its message to the command:
  nodes.pose_intake     the pose source, the frame check, the stale-pose rule
  nodes.pose_trigger    the pose subscription and what starts a step: a pose or the tick,
                        on the newest pose waiting (nodes.control_timer: the control tick
                        ('timer') or the stale-pose watchdog ('pose'))
  nodes.safety_gate     whether the law may run on a pose, else the stop reason and why
  nodes.slow_inputs     references and obstacle lists prepared in a child and swapped in
                        after a step (nodes.markers: the obstacle markers)
  nodes.command_outputs the last guard and the command and state publishers
  nodes.loop_stats      counts, rates and gaps for the diagnostics
  nodes.controller_diagnostics  the diagnostics' values and /diagnostics
                        (nodes.controller_status: the statuses)
  nodes.command_spacing no two commands closer than half a period
  nodes.stall_report    a gap between fresh commands logged with what the node did
                        meanwhile (nodes.activity)
  nodes.stop_log        one log line per stop episode (control.stop_reason)
  nodes.follow_path     the FollowPath action server (where nav2_msgs is installed)

Never late (issue 25): a step uses the newest pose waiting (the 'pose' callback takes
every pose queued behind its own, the tick takes all since the last one; the older are
dropped and counted), the input process is warm before the node spins, a Path or list
above its cap is refused from its header, and the input thread and the middleware's (DDS)
threads run one SCHED_FIFO level below the control thread.

Safety: no pose yet, a pose older than the pose timeout (``pose_timeout``, or 3 periods
of ``pose_rate``; also a stamp that far ahead of the node clock), a pose in the wrong
frame, no reference, no obstacle list yet, the robot inside Delta: exact zeros, logged
once per episode (control.stop_reason: each reason's text and severity). Refused inputs
(NaN, bad lengths, bad radii, empty or non-increasing paths) are dropped with a
throttled warning. Right before publishing, a command that is
not finite is replaced by zeros and one above omega_wheel_max is scaled down (both are
reported as errors: that guard must never be what keeps the output clean). On SIGINT or
SIGTERM a last zero command is published.
"""

from __future__ import annotations

from collections import Counter
import sys
import time
from typing import Any, Dict, List, Optional

from nav_msgs.msg import Path
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.nodes import CONTROLLER_NODE, ControllerNodeParams
from vfo_avoid_ros.config.params import ControllerParams, effective_pose_timeout
from vfo_avoid_ros.control.controller import ControlOutput, VfoController
from vfo_avoid_ros.control.stop_reason import law_ran, StopReason
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.activity import Activity, ActivityLog
from vfo_avoid_ros.nodes.command_outputs import CommandOutputs
from vfo_avoid_ros.nodes.command_spacing import CommandSpacing
from vfo_avoid_ros.nodes.controller_diagnostics import (
    ControllerDiagnostics,
    refused_counts,
    status_values,
)
from vfo_avoid_ros.nodes.follow_path import follow_path_server
from vfo_avoid_ros.nodes.input_caps import InputCaps
from vfo_avoid_ros.nodes.log_throttle import ReasonThrottle
from vfo_avoid_ros.nodes.loop_stats import LoopStatistics
from vfo_avoid_ros.nodes.params import changes, ParameterSet
from vfo_avoid_ros.nodes.pose_intake import (
    obstacles_frame_problem,
    POSE_TOPICS,
    PoseIntake,
    ReceivedPose,
)
from vfo_avoid_ros.nodes.pose_trigger import PoseTrigger
from vfo_avoid_ros.nodes.pose_watch import NoPoseWarning, pose_problem
from vfo_avoid_ros.nodes.progress_watch import ProgressWatch
from vfo_avoid_ros.nodes.runtime import run_node, take_realtime_priority
from vfo_avoid_ros.nodes.safety_gate import safety_gate
from vfo_avoid_ros.nodes.slow_inputs import SlowInputs
from vfo_avoid_ros.nodes.stall_report import StallReport
from vfo_avoid_ros.nodes.stop_log import StopLog
from vfo_avoid_ros.nodes.timers import OneShots

NODE_NAME = CONTROLLER_NODE
#: throttle period of failed-step errors [s]
THROTTLE = 1.0
NAN = float('nan')
NO_POSE = (NAN, NAN, NAN)


class ControllerNode(Node):
    """Runs control.controller.VfoController on the pose, reference and obstacle topics.

    Collaborators (public): ``intake`` (PoseIntake), ``inputs`` (SlowInputs),
    ``outputs`` (CommandOutputs), ``pose_trigger`` (PoseTrigger) with its
    ``control_timer`` (ControlTimer), ``stats`` (LoopStatistics), ``diagnostics``
    (ControllerDiagnostics), ``shots`` (nodes.timers.OneShots: the one steady timer of
    the spacing's, the inputs' and the markers' deadlines); the law is ``controller``. A
    lifecycle variant switches ``outputs.enabled``; an action server or a progress monitor
    reads ``inputs.reference``, ``controller.schedule``, ``outputs.last`` and ``stats``;
    the pose policy of the 'timer' tick and of the 'pose' callback is
    ``intake.take_newest``.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        qos.quiet_parameter_events(self)
        self.wire()

    def wire(self) -> None:
        """Declare the parameters; create the collaborators, topics and timers.

        The constructor calls it; a lifecycle variant (nodes.lifecycle) in on_configure.
        """
        self.params = ParameterSet(self, ControllerParams, on_change=self._on_params)
        self.node_params = ParameterSet(self, ControllerNodeParams,
                                        on_change=self._on_node_params)
        self.controller = VfoController(self.params.value)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._clock_now = self.get_clock().handle.get_now   # the node clock, read at once
        self._pose_timeout = effective_pose_timeout(self.params.value)
        n = self.node_params.value
        on_each_pose = n.trigger == 'pose'   # read-only
        self.stats = LoopStatistics()
        self.activity = ActivityLog()   # what the node did between two commands
        self.activity.watch_gc()
        self._stall = StallReport(self.get_logger(), self.stats, self.activity,
                                  lambda: self.get_clock().ros_time_is_active)
        # the one-shot deadlines of the spacing, the inputs and the markers share one
        # steady timer (nodes.timers), made first as ever; anew at each wiring (configure)
        self.shots = OneShots(self, steady)
        # the step the spacing puts off is the trigger's (below)
        self.spacing = CommandSpacing(self.shots, lambda: self.pose_trigger.deferred_step())
        self.outputs = CommandOutputs(self, n.command_output, self._now_ns)
        self._stop_log = StopLog(self.get_logger(), ReasonThrottle(n.log_period))
        self.progress = ProgressWatch(self.get_logger())
        self.intake = PoseIntake(POSE_TOPICS[n.pose_source][2])
        self.inputs = SlowInputs(self, self.controller, self.shots, lambda: self.params.value,
                                 lambda: self.node_params.value.markers_rate,
                                 lambda: self.node_params.value.frame_id, self._position,
                                 n.log_period, caps=self._input_caps,
                                 activity=self.activity)
        self.pose_topic, msg_type, _ = POSE_TOPICS[n.pose_source]
        self.pose_trigger = PoseTrigger(
            self, on_each_pose, self.pose_topic, msg_type, steady, self.intake, self.stats,
            self.spacing, self._control, self._pose_refused, params=lambda: self.params.value,
            node_params=lambda: self.node_params.value,
            reference_frame=lambda: self.inputs.reference_frame,
            pose_timeout=lambda: self._pose_timeout, now_ns=self._now_ns)
        for kind, msg_type in (('reference', Path), ('obstacles', Float64MultiArray)):
            qos.LatchedSubscription(self, msg_type, kind,
                                    lambda data, kind=kind: self._submit(kind, data),
                                    raw=True)
        self.no_pose_warning = NoPoseWarning(
            self, self.intake, self.pose_trigger.subscription.topic_name, n.no_pose_warning,
            steady)
        self.control_timer = self.pose_trigger.control_timer
        self.control_timer.start(self.params.value.control_rate, n.command_phase)
        self.diagnostics = ControllerDiagnostics(
            self, n.diagnostics_period, steady, self.activity, self.status, self.pose_topic,
            lambda: self.inputs.scene_issues)
        self.follow_path = follow_path_server(self)   # None: no nav2_msgs, or disabled
        p = self.params.value
        self.get_logger().info(
            f'trigger {self.trigger}, pose from {self.pose_topic} ({n.pose_source}),'
            f' commands on {n.command_output}, control_rate {p.control_rate:g} Hz, k1 '
            f'{p.k1:g}, kp {p.kp:g}, omega_wheel_max {p.omega_wheel_max:g} rad/s, pose '
            f'timeout {self._pose_timeout:.3f} s')

    # -- properties ---------------------------------------------------------------------
    @property
    def trigger(self) -> str:
        """Return the trigger: 'pose' or 'timer' (read-only)."""
        return self.node_params.value.trigger

    @property
    def ready(self) -> bool:
        """Tell whether a reference and an obstacle list are in force."""
        return self.inputs.ready

    @property
    def steps(self) -> int:
        """Return the number of commands sent."""
        return self.stats.steps

    @property
    def refused(self) -> Counter:
        """Return the refused messages per input topic ('pose', 'reference', 'obstacles')."""
        return refused_counts(self.inputs, self.intake)

    def _input_caps(self) -> InputCaps:
        n = self.node_params.value
        return InputCaps(n.max_path_poses, n.max_obstacles)

    # -- parameters ---------------------------------------------------------------------
    def _on_params(self, old: ControllerParams, new: ControllerParams) -> None:
        self.controller.set_params(new)
        self._pose_timeout = effective_pose_timeout(new)
        self.get_logger().info('parameters changed: ' + ', '.join(changes(old, new)))
        if new.control_rate != old.control_rate:
            self.control_timer.start(new.control_rate, self.node_params.value.command_phase)
        self.inputs.submit('check', None)   # the scene checks depend on the parameters

    def _on_node_params(self, _old: ControllerNodeParams, new: ControllerNodeParams) -> None:
        if self.control_timer.command_phase is not None:
            self.control_timer.command_phase.phase = new.command_phase
        if self.inputs.obstacles_received:
            self.inputs.markers.request()

    # -- the inputs ---------------------------------------------------------------------
    def _position(self) -> Optional[tuple]:
        """Return the latest pose's (x, y) (None: no pose yet); what inputs are checked at."""
        pose = self.intake.latest
        return None if pose is None else (pose.x, pose.y)

    def _pose_refused(self, stamp: float, detail: str) -> None:
        """Answer a refused pose stamped ``stamp`` [s] with zeros (``detail``: why)."""
        self._send(self.controller.zero(stamp, NO_POSE, StopReason.POSE_REFUSED), detail)

    def _submit(self, kind: str, data: bytes) -> None:
        """Hand an input to the slow inputs; an obstacle list in another frame is refused."""
        n = self.node_params.value
        problem = kind == 'obstacles' and obstacles_frame_problem(
            n.obstacles_frame, self.intake.pose_frame(n.expected_frame,
                                                      self.inputs.reference_frame))
        if problem:
            self.inputs.refuse(kind, problem)
        else:
            self.inputs.submit(kind, data)

    # -- the control step ---------------------------------------------------------------
    def _now_ns(self) -> int:
        return self._clock_now().nanoseconds

    def _now(self) -> float:
        return self._clock_now().nanoseconds * 1e-9

    def _control(self, pose: Optional[ReceivedPose]) -> None:
        """Run one control step on ``pose``, then what waits for a step's end (inputs)."""
        self._command(pose)
        self.inputs.end_of_step()   # the command is out; the next step is a period away

    def _command(self, pose: Optional[ReceivedPose]) -> None:
        """Send the command of ``pose`` (or a zero command saying why)."""
        now = self._now()
        timeout = self._pose_timeout
        refusal = safety_gate(pose, now, timeout, self.inputs.obstacles_received,
                              lambda: pose_problem(self.intake, time.monotonic(), timeout)
                              or '')
        if refusal is not None:
            self._send(self.controller.zero(now, NO_POSE if pose is None else pose.xytheta,
                                            refusal.reason), refusal.detail)
            return
        start = time.monotonic()
        step, reference, n = self._step(pose, now), self.inputs.reference, self.node_params.value
        out = self.progress.before_command(step, reference, n)
        self.activity.add(Activity.STEP, time.monotonic() - start)
        self._send(out)
        self.progress.after_command(step, reference, n)
        self.controller.between_steps()
        if law_ran(out.reason):
            self._stall.fresh_step(time.monotonic(), self.params.value.control_rate)
            self.inputs.mission_running = True

    def _step(self, pose: ReceivedPose, now: float) -> ControlOutput:
        """Run the controller's step; should it ever raise, the robot stops, not the node."""
        try:
            return self.controller.step(pose.t, pose.x, pose.y, pose.theta, now)
        except (ArithmeticError, ValueError) as err:
            self.get_logger().error(f'control step failed ({err!r}): zero command',
                                    throttle_duration_sec=THROTTLE)
            return self.controller.zero(now, pose.xytheta, StopReason.STEP_FAILED, str(err))

    def _send(self, out: ControlOutput, detail: str = '') -> None:
        """Guard and send ``out`` at the tick's phase, then log a stop (``detail``: why)."""
        p = self.params.value
        command = self.outputs.guard(out, p.omega_wheel_max)
        self.control_timer.wait_phase()
        self.outputs.send(command, out, p, self.node_params.value.cmd_vel_frame_id)
        self.spacing.sent(self._now())
        self.stats.command_sent()
        self._stop_log.report(out, detail)

    # -- diagnostics --------------------------------------------------------------------
    def status(self) -> Dict[str, Any]:
        """Return the node's state as the diagnostics report it (plain values)."""
        return status_values(self._now(), self._pose_timeout,
                             self.node_params.value.diagnostics_period, outputs=self.outputs,
                             inputs=self.inputs, intake=self.intake, stats=self.stats,
                             controller=self.controller, progress=self.progress,
                             spacing=self.spacing)

    # -- scheduling ---------------------------------------------------------------------
    def take_realtime_priority(self) -> bool:
        """Run the calling thread (the one that spins this node) at realtime_priority.

        Called by main() once the input threads and process run; the input and obstacle
        threads (they take the interpreter lock) and the DDS threads (they deliver the
        poses) run one level below, the input process two levels below. Return whether
        the thread now runs under SCHED_FIFO.
        """
        granted = take_realtime_priority(self.get_logger(),
                                         self.node_params.value.realtime_priority,
                                         gil_threads=self.inputs.thread_ids)
        refused = (self.inputs.process_below(self.node_params.value.realtime_priority)
                   if granted else None)
        if refused:
            self.get_logger().warning(f'the input process stays at normal scheduling '
                                      f'({refused})')
        return granted

    # -- shutdown -----------------------------------------------------------------------
    def stop(self) -> None:
        """Publish an exact zero command and wait (briefly) until it is acknowledged."""
        self.outputs.stop(self.node_params.value.cmd_vel_frame_id)

    def on_exit(self) -> None:
        """Stop the robot; called by main() before the node is destroyed."""
        try:
            self.stop()
        except Exception as err:  # the context may be gone already
            self.get_logger().error(f'could not publish the final zero command: {err}')

    def destroy_node(self) -> None:
        """Stop the input thread and process, then destroy the node."""
        self.inputs.stop()
        if self.follow_path is not None:
            self.follow_path.destroy()
        self.activity.unwatch_gc()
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
