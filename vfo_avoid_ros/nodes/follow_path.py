"""nav2_msgs/action/FollowPath served by the controller node: where Nav2 puts a controller.

Exists where nav2_msgs is importable (apt Nav2, or the Jazzy nav2_msgs wheel) and
``follow_path_action`` is not empty; the Quickstart needs neither.

A goal's Path goes the way of a Path on ``reference`` (nodes.slow_inputs: timed per
``path_timing``, checked, in force after a control step) and is tracked with the
obstacles of the ``obstacles`` topic. A timer at ``follow_path_feedback_rate`` (the node
clock) publishes the feedback and finishes goals (control.goal_watch); nothing waits on
the executor's thread: the execute callback is a coroutine that awaits the goal's end.

- feedback: ``distance_to_goal`` along the remaining path (control.remaining_path),
  ``speed`` the body speed v of the last command sent [m/s];
- SUCCEEDED (error_code NONE): the reference has ended, the robot within
  ``goal_tolerance_xy`` / ``goal_tolerance_yaw`` of its final pose;
- INVALID_PATH: the Path was refused (error_msg: why); FAILED_TO_MAKE_PROGRESS: the
  progress monitor (``progress_timeout``, ``progress_distance``); PATIENCE_EXCEEDED and
  CONTROLLER_TIMED_OUT: ``follow_path_time_limit``; NO_VALID_CONTROL: at the final
  point with the heading off; UNKNOWN: preempted by a new goal, or replaced by a Path on
  ``reference``;
- a new goal preempts the one being followed (aborted); a cancel sends zeros at once and
  withdraws the reference (the law then sends zeros), as does every failure;
- a managed node (nodes.lifecycle) that is deactivated aborts the goal being followed
  (UNKNOWN: nav2_msgs has no code for an inactive controller; error_msg says so) and
  withdraws its path, as Nav2's controller_server does; while inactive, goals are
  rejected;
- the goal's controller_id, goal_checker_id and progress_checker_id are logged, and
  ignored.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
import enum
from typing import Any, Callable, Dict, Optional

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.node import Node
from rclpy.serialization import serialize_message
from rclpy.task import Future
from vfo_avoid_ros.config.nodes import ControllerNodeParams
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.controller import ControlOutput, VfoController
from vfo_avoid_ros.control.goal_watch import GoalLimits, GoalWatch, Outcome
from vfo_avoid_ros.control.progress import ProgressParams
from vfo_avoid_ros.control.remaining_path import RemainingPath
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.control.stop_reason import law_ran, StopReason
from vfo_avoid_ros.control.wheels import wheels_to_unicycle
from vfo_avoid_ros.nodes.pose_intake import ReceivedPose
from vfo_avoid_ros.nodes.slow_inputs import SlowInputs

try:
    from nav2_msgs.action import FollowPath
except ImportError:  # no Nav2: no server
    FollowPath = None

NAN = float('nan')


class Ending(enum.Enum):
    """How a goal ends: (the Result's error code name, the goal's terminal state, text)."""

    SUCCEEDED = ('NONE', 'succeed', 'succeeded')
    CANCELED = ('NONE', 'canceled', 'canceled')
    INVALID_PATH = ('INVALID_PATH', 'abort', 'path refused')
    PREEMPTED = ('UNKNOWN', 'abort', 'preempted by a new goal')
    REPLACED = ('UNKNOWN', 'abort', "a Path on reference replaced the goal's path")
    DEACTIVATED = ('UNKNOWN', 'abort', 'the controller was deactivated (inactive)')
    HEADING_OFF = ('NO_VALID_CONTROL', 'abort', Outcome.HEADING_OFF.value)
    NO_PROGRESS = ('FAILED_TO_MAKE_PROGRESS', 'abort', Outcome.NO_PROGRESS.value)
    PATIENCE_EXCEEDED = ('PATIENCE_EXCEEDED', 'abort', Outcome.PATIENCE_EXCEEDED.value)
    TIMED_OUT = ('CONTROLLER_TIMED_OUT', 'abort', Outcome.TIMED_OUT.value)

    def __init__(self, code: str, state: str, text: str) -> None:
        self.code = code
        self.state = state
        self.text = text

    @property
    def error_code(self) -> int:
        """Return the FollowPath Result constant of this ending."""
        return getattr(FollowPath.Result, self.code)

    @property
    def stops(self) -> bool:
        """Tell whether the robot stops: a failure, not a success or another path's turn."""
        return self.state == 'abort' and self not in (Ending.PREEMPTED, Ending.REPLACED)


#: the watch's verdicts that end a goal
ENDINGS = {Outcome.SUCCEEDED: Ending.SUCCEEDED, Outcome.HEADING_OFF: Ending.HEADING_OFF,
           Outcome.NO_PROGRESS: Ending.NO_PROGRESS,
           Outcome.PATIENCE_EXCEEDED: Ending.PATIENCE_EXCEEDED,
           Outcome.TIMED_OUT: Ending.TIMED_OUT}


@dataclass
class ActiveGoal:
    """The goal being followed: its handle, its serialized path, how far it got."""

    handle: ServerGoalHandle
    data: bytes                    # the serialized Path handed to the slow inputs
    path: RemainingPath
    done: Future                   # its Result, awaited by the execute coroutine
    applied: int                   # references put in force before it was submitted
    #: the path of the goal it preempted while that was still prepared: it may come in
    #: force first (it was being prepared), and does not replace this one
    before: Optional[bytes] = None
    watch: Optional[GoalWatch] = None   # None while the path is prepared
    canceled: bool = False


def goal_limits(p: ControllerParams, n: ControllerNodeParams) -> GoalLimits:
    """Return a goal's tolerance, progress thresholds and time limit from the parameters."""
    return GoalLimits(p.goal_tolerance_xy, p.goal_tolerance_yaw, n.follow_path_time_limit,
                      ProgressParams(progress_distance=n.progress_distance,
                                     progress_timeout=n.progress_timeout))


def reference_ended(controller: VfoController) -> bool:
    """Tell whether the reference's schedule has reached its end at the last step."""
    schedule = controller.schedule
    if schedule is None or schedule.last_time is None:
        return False
    return schedule.reference_time(schedule.last_time) >= schedule.reference.duration


class FollowPathServer:
    """The FollowPath action server of the controller node (one goal at a time)."""

    def __init__(self, node: Node, name: str, rate: float, inputs: SlowInputs,
                 controller: VfoController, pose: Callable[[], Optional[ReceivedPose]],
                 last_output: Callable[[], Optional[ControlOutput]],
                 stop: Callable[[], None], params: Callable[[], ControllerParams],
                 node_params: Callable[[], ControllerNodeParams],
                 active: Callable[[], bool]) -> None:
        """Serve ``name``; check goals ``rate`` times a second.

        ``pose``: the latest pose; ``last_output``: the last command sent; ``stop``: send
        zeros at once; ``params`` / ``node_params``: the parameters in force; ``active``:
        whether the node commands the robot (goals are rejected while it does not).
        """
        self._node, self._inputs, self._controller = node, inputs, controller
        self._pose, self._last_output, self._stop = pose, last_output, stop
        self._active = active
        self._params, self._node_params = params, node_params
        self._goal: Optional[ActiveGoal] = None
        self._results: Dict[bytes, Future] = {}   # goal id -> its Result, until it is sent
        self.finished: Counter = Counter()   # goals ended, per Ending
        self._server = ActionServer(
            node, FollowPath, name, execute_callback=self._execute,
            goal_callback=self._on_goal, handle_accepted_callback=self._on_accepted,
            cancel_callback=self._on_cancel)
        # runs only while a goal is followed: an idle timer would wake the control
        # thread's executor ``rate`` times a second (twice each: rclpy's guard condition)
        self._timer = node.create_timer(1.0 / rate, self._tick, autostart=False)
        node.get_logger().info(f'FollowPath server on {name} ({rate:g} Hz feedback)')

    # -- goals in -----------------------------------------------------------------------
    def _on_goal(self, goal: Any) -> GoalResponse:
        if not self._active():
            self._node.get_logger().warning('FollowPath goal rejected: the controller is '
                                            'inactive')
            return GoalResponse.REJECT
        names = ('controller_id', 'goal_checker_id', 'progress_checker_id')
        ids = {k: getattr(goal, k) for k in names if getattr(goal, k)}
        if ids:
            self._node.get_logger().info(
                'FollowPath goal: ' + ', '.join(f'{k} {v!r}' for k, v in ids.items())
                + ' ignored (this server has one controller, goal and progress checker)')
        return GoalResponse.ACCEPT

    def _on_accepted(self, handle: ServerGoalHandle) -> None:
        old = self._goal
        if old is not None:
            self._end(old, Ending.CANCELED if old.canceled else Ending.PREEMPTED, '')
        path = handle.request.path
        data = serialize_message(path)
        done = Future(executor=self._node.executor)
        self._results[bytes(handle.goal_id.uuid)] = done
        goal = ActiveGoal(handle, data,
                          RemainingPath([p.pose.position.x for p in path.poses],
                                        [p.pose.position.y for p in path.poses]),
                          done, self._inputs.applied['reference'],
                          old.data if old is not None and old.watch is None else None)
        self._goal = goal
        self._timer.reset()
        handle.execute()
        if data == self._inputs.in_force('reference'):
            self._track(goal)   # the path in force: it continues
        else:
            self._inputs.submit('reference', data)

    async def _execute(self, handle: ServerGoalHandle) -> Any:
        """Await the goal's end (the timer, a preemption or a cancel sets it)."""
        return await self._results.pop(bytes(handle.goal_id.uuid))

    def _on_cancel(self, handle: ServerGoalHandle) -> CancelResponse:
        goal = self._goal
        if goal is None or goal.handle is not handle:
            return CancelResponse.REJECT
        goal.canceled = True
        self._halt(goal)   # zeros at once; the timer reports the goal canceled
        return CancelResponse.ACCEPT

    # -- the timer ----------------------------------------------------------------------
    def _tick(self) -> None:
        goal = self._goal
        if goal is None:
            return
        if goal.canceled:
            if goal.handle.is_cancel_requested:
                self._end(goal, Ending.CANCELED, '')
            return
        if goal.watch is None and not self._prepared(goal):
            return
        if self._inputs.in_force('reference') is not goal.data:
            self._end(goal, Ending.REPLACED, '')
            return
        pose = self._pose()
        now = self._node.get_clock().now().nanoseconds * 1e-9
        xytheta = (NAN, NAN, NAN) if pose is None else pose.xytheta
        if pose is not None:
            goal.handle.publish_feedback(self._feedback(goal, pose))
        out = self._last_output()
        held = (NAN, NAN) if out is None else (out.row[FIELD_INDEX['xd']],
                                               out.row[FIELD_INDEX['yd']])
        verdict = goal.watch.update(now, xytheta, held, reference_ended(self._controller),
                                    out is not None and law_ran(out.reason),
                                    out is not None and out.reason is StopReason.GOAL_REACHED)
        if verdict.outcome is not Outcome.RUNNING:
            self._end(goal, ENDINGS[verdict.outcome], verdict.message)

    def _prepared(self, goal: ActiveGoal) -> bool:
        """Tell whether the goal's path is in force (else end the goal if it never will be)."""
        in_force = self._inputs.in_force('reference')
        if in_force is goal.data:
            self._track(goal)
            return True
        refused = self._inputs.last_refused.get('reference')
        if refused is not None and refused[0] is goal.data:
            self._end(goal, Ending.INVALID_PATH, str(refused[1]))
        elif self._inputs.applied['reference'] > goal.applied and not (
                goal.before is not None and in_force is goal.before):
            self._end(goal, Ending.REPLACED, '')   # another Path came first
        return False

    def _track(self, goal: ActiveGoal) -> None:
        """Start watching the goal: its path is the reference in force."""
        goal.data = self._inputs.in_force('reference')
        schedule = self._controller.schedule
        reference = schedule.reference
        final = reference.sample(reference.duration)
        goal.watch = GoalWatch(goal_limits(self._params(), self._node_params()),
                               (final.x, final.y, final.theta),
                               schedule.start_time + reference.duration)

    def _feedback(self, goal: ActiveGoal, pose: ReceivedPose) -> Any:
        feedback = FollowPath.Feedback()
        feedback.distance_to_goal = goal.path.distance(pose.x, pose.y)
        out, p = self._last_output(), self._params()
        feedback.speed = 0.0 if out is None else wheels_to_unicycle(
            out.omega_R, out.omega_L, p.wheel_radius, p.wheel_base)[1]
        return feedback

    # -- the end ------------------------------------------------------------------------
    def _halt(self, goal: ActiveGoal) -> None:
        """Withdraw the goal's path (prepared or in force) and send zeros at once."""
        self._inputs.withdraw_reference(goal.data)
        self._stop()

    def _end(self, goal: ActiveGoal, ending: Ending, detail: str) -> None:
        """End ``goal``: the robot stops on a failure; the result goes to the client."""
        self._goal = None if self._goal is goal else self._goal
        if self._goal is None:
            self._timer.cancel()
        if ending.stops:
            self._halt(goal)
        message = f'{ending.text}: {detail}' if detail else ending.text
        getattr(goal.handle, ending.state)()
        self.finished[ending] += 1
        line = f'FollowPath goal {ending.name}: {message}'
        if ending in (Ending.SUCCEEDED, Ending.CANCELED):   # one severity per call site
            self._node.get_logger().info(line)
        else:
            self._node.get_logger().warning(line)
        goal.done.set_result(FollowPath.Result(error_code=ending.error_code,
                                               error_msg=message))

    def deactivate(self) -> None:
        """Abort the goal being followed (the node no longer commands the robot)."""
        goal = self._goal
        if goal is not None:
            self._end(goal, Ending.CANCELED if goal.canceled else Ending.DEACTIVATED, '')

    @property
    def active(self) -> bool:
        """Tell whether a goal is being followed."""
        return self._goal is not None

    @property
    def feedback_running(self) -> bool:
        """Tell whether the feedback timer runs (only while a goal is followed)."""
        return not self._timer.is_canceled()

    def destroy(self) -> None:
        """Destroy the action server and the timer."""
        self._timer.destroy()
        self._server.destroy()


def follow_path_server(node: Any) -> Optional[FollowPathServer]:
    """Serve FollowPath for a ControllerNode (None: nav2_msgs missing, or the name empty)."""
    n = node.node_params.value
    if FollowPath is None or not n.follow_path_action:
        if n.follow_path_action:
            node.get_logger().info('nav2_msgs is not installed: no FollowPath server')
        return None
    return FollowPathServer(
        node, n.follow_path_action, n.follow_path_feedback_rate, node.inputs,
        node.controller, lambda: node.intake.latest, lambda: node.outputs.last, node.stop,
        lambda: node.params.value, lambda: node.node_params.value,
        lambda: node.outputs.enabled)
