"""The controller's slow inputs: references and obstacle lists, prepared off the control path.

Obstacle lists and Paths are taken serialized (``submit``). A Path is handed to the
input thread (nodes.input_worker: latest wins) that has it parsed and checked (A1,
margins) in a child process (nodes.input_prep; the markers in another, at normal
scheduling: nodes.marker_pipeline). An obstacle list is parsed by a thread of its own
(nodes.obstacle_intake), and once in force the child takes it as its mirror and checks
it (A1, A3, margins, moving zones): the report follows the list. Both are put in
force in the slack after a control step (nodes.after_step: at once within half a period
of a step's end, else at the end of the next step): the swap, the rebuild of the
screening's short list and the publication of a large message then use the slack after
a command, not the moments before a tick. While no step runs they go in at once; a
one-shot timer puts them in should the next step not come. A message that is the one in
force (``unchanged``) is not prepared again, unless one of its kind is on its way to in
force (the latest wins); a refused one changes nothing.

Issue 25: the child is started and warmed before the node spins (nodes.input_prep,
``warm``), so the first inputs come into force as fast as later ones; the time from an
input's arrival to its being in force is kept per kind (``timing``, reported in
/diagnostics). A Path or obstacle list above its cap (nodes.input_caps) is refused with
an error from its serialized header, before anything proportional to its size runs.

What is in force is public: ``reference`` (with its frame), ``obstacles_received``, the
counts ``applied``, ``refused``, ``unchanged``, ``new_missions``, the scene checks'
``scene_issues``, the message in force of a kind (``in_force``) and the last refused one
(``last_refused``). ``withdraw_reference`` stops tracking (a FollowPath goal canceled or
failed, nodes.follow_path).
"""

from __future__ import annotations

from collections import Counter
import time
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np
from rclpy.node import Node
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.references import SampledReference
from vfo_avoid_ros.control.scene import SceneIssue
from vfo_avoid_ros.conversion.cdr_counts import same_float64_array
from vfo_avoid_ros.conversion.messages import InvalidMessageError
from vfo_avoid_ros.nodes.activity import Activity, ActivityLog
from vfo_avoid_ros.nodes.after_step import AfterStep
from vfo_avoid_ros.nodes.in_force_times import InForceTimes
from vfo_avoid_ros.nodes.input_caps import InputCaps, too_large
from vfo_avoid_ros.nodes.input_prep import (
    InForce,
    moving_obstacles,
    PreparerProcess,
    Situation,
    Stages,
)
from vfo_avoid_ros.nodes.input_refusals import InputRefusals
from vfo_avoid_ros.nodes.input_worker import InputWorker
from vfo_avoid_ros.nodes.log_throttle import LOG_PERIOD
from vfo_avoid_ros.nodes.marker_pipeline import MarkerPipeline
from vfo_avoid_ros.nodes.obstacle_intake import ObstacleIntake
from vfo_avoid_ros.nodes.runtime import SceneLog
from vfo_avoid_ros.nodes.timers import OneShots

#: no caps (a SlowInputs built without them)
UNCAPPED = InputCaps(path_poses=2 ** 62, obstacles=2 ** 62)


def unchanged(kind: str, data: Any, in_force: Optional[bytes]) -> bool:
    """Tell whether a serialized input is the one in force (``in_force``; None: none).

    An obstacle list by its layout and values (its padding bytes may differ: conversion.
    cdr_counts.same_float64_array); a Path byte for byte.
    """
    if data is None or in_force is None:
        return False
    return same_float64_array(data, in_force) if kind == 'obstacles' else data == in_force


class SlowInputs:
    """Prepare references, obstacle lists and markers in a child; swap them in between steps."""

    def __init__(self, node: Node, controller: VfoController, shots: OneShots,
                 params: Callable[[], ControllerParams], markers_rate: Callable[[], float],
                 frame_id: Callable[[], str],
                 position: Callable[[], Optional[Tuple[float, float]]],
                 log_period: float = LOG_PERIOD,
                 caps: Callable[[], InputCaps] = lambda: UNCAPPED,
                 activity: Optional[ActivityLog] = None) -> None:
        """Wire the inputs to the law ``controller`` of ``node``.

        ``shots``: the node's steady one-shots (nodes.timers: the inputs overdue for a
        step, the markers held back by markers_rate); ``params``: the controller
        parameters in force; ``markers_rate`` [1/s] and ``frame_id`` (of the markers):
        the node's; ``position``: the robot's latest; ``log_period``: each reason of a
        refusal is logged once per period [s]; ``caps``: the most poses and rows
        (max_path_poses, max_obstacles); ``activity``: where the swaps and markers count
        their time.
        """
        self._node, self._controller = node, controller
        self.refusals = InputRefusals(node, log_period)
        #: refused messages per kind; the last refused message of each kind and why
        self.refused, self.last_refused = self.refusals.refused, self.refusals.last
        self._params, self._position, self._caps = params, position, caps
        self._activity = ActivityLog() if activity is None else activity
        #: from arrival to in force, and where it went: queued (for the input or obstacle
        #: thread), parsed (a Path: in the child, with checked and pipe, the rest of the
        #: round trip; a list: in the obstacle thread, with tree), handed (to the
        #: executor), waited (for the end of a step), swap
        self.timing = InForceTimes(node.get_logger())
        self._scene = SceneLog(node)
        self.reference: Optional[SampledReference] = None
        self.reference_frame = ''
        self._reference_start = 0.0
        self._reference_samples: Optional[Tuple[np.ndarray, ...]] = None
        self.obstacles_received = False
        self.scene_issues: List[SceneIssue] = []
        #: applied messages per kind; inputs equal to the one in force (skipped)
        self.applied: Counter = Counter()
        self.unchanged: Counter = Counter()
        self.new_missions = 0
        self.mission_running = False   # a fresh command sent since the mission began
        self._in_force_bytes: Dict[str, bytes] = {}
        self._withdrawn: Optional[bytes] = None   # a reference not to put in force
        self.markers = MarkerPipeline(node, shots, markers_rate, frame_id,
                                      lambda: self._controller.obstacles.as_array(),
                                      self._take_prepared, self.refusals.refuse)
        self._after_step = AfterStep(shots, self._period, self._put_in_force)
        self._process = PreparerProcess(f'{node.get_name()}-inputs', self._in_force)
        try:   # started and warmed before the node spins
            self._process.warm()
        except Exception as err:  # the first input will try to start it again
            node.get_logger().warning(f'the input process did not warm up ({err!r})')
        self._worker = InputWorker(node, lambda kind, item: self.prepare(kind, item),
                                   self._take_answer, self.refusals.answer_failed,
                                   interrupt=self._process.stop, later=('check',))
        self._intake = ObstacleIntake(node, self._take_prepared, self.refusals.refuse)

    # -- public state -------------------------------------------------------------------
    @property
    def ready(self) -> bool:
        """Tell whether a reference and an obstacle list are in force."""
        return self.reference is not None and self.obstacles_received

    @property
    def idle(self) -> bool:
        """Tell whether every received reference and obstacle list has been handled."""
        return self._worker.idle and self._intake.idle and not self._after_step.waiting

    @property
    def worker(self) -> InputWorker:
        """Return the input thread (its counts: prepared, superseded)."""
        return self._worker

    @property
    def intake(self) -> ObstacleIntake:
        """Return the obstacle thread."""
        return self._intake

    @property
    def thread_ids(self) -> List[int]:
        """Return the native ids of the input and obstacle threads (they take the GIL)."""
        return [self._worker.thread_id, self._intake.thread_id]

    @property
    def process_pid(self) -> Optional[int]:
        """Return the pid of the child process that prepares the inputs (None: none yet)."""
        return self._process.pid

    def process_below(self, priority: int) -> Optional[str]:
        """Run the input process under SCHED_FIFO two levels below ``priority`` (at least 1).

        Below the control thread and the input threads, above the machine's normal
        processes. Return why it was refused (it stays at normal priority), or None.
        """
        return self._process.realtime(max(1, priority - 2))

    # -- in -----------------------------------------------------------------------------
    def submit(self, kind: str, data: Any) -> None:
        """Hand an input (serialized) to its thread, with the situation it meets.

        ``kind``: 'reference', 'obstacles' (serialized messages), 'check' (the scene
        checks again, data None); markers have their own (nodes.marker_pipeline).
        """
        arrived = time.monotonic()
        if kind in ('reference', 'obstacles'):
            problem = too_large(kind, data, self._caps())
            if problem:
                self.refusals.too_large(kind, problem)
                return
        if not self._pending(kind) and unchanged(kind, data, self._in_force_bytes.get(kind)):
            self.unchanged[kind] += 1
            return
        item = (data, self._situation(), Stages(arrived))
        if kind == 'obstacles':
            self._intake.submit(item)
        else:
            self._worker.submit(kind, item)

    def _situation(self) -> Situation:
        schedule = self._controller.schedule
        return Situation(self._params(), self._position(), self.mission_running,
                         None if schedule is None else schedule.reached_time,
                         now_ns=self._node.get_clock().now().nanoseconds,
                         reference_frame=self.reference_frame)

    def _in_force(self) -> InForce:
        return InForce(self._controller.obstacles, self.reference, self._reference_start,
                       self._reference_samples)

    def prepare(self, kind: str, item: Tuple[Any, Situation, Stages]
                ) -> Tuple[Any, Any, Stages]:
        """Prepare one input in the child (input thread; raises to refuse it).

        ``item``: (the serialized message, its Situation, its Stages since arrival);
        returns (the message, the prepared result, the Stages).
        """
        data, situation, stages = item
        stages.mark('queued')
        try:
            result = self._process.call(kind, data, situation)
            stages.extend(self._process.stages)
            return data, result, stages
        except Exception as err:
            self.last_refused[kind] = (data, err)   # the worker refuses it (answer_failed)
            raise

    def in_force(self, kind: str) -> Optional[bytes]:
        """Return the serialized 'reference' or 'obstacles' message in force (None: none)."""
        return self._in_force_bytes.get(kind)

    def withdraw_reference(self, pending: Optional[bytes] = None) -> None:
        """Stop tracking: no reference in force, the law sends zeros (no reference).

        ``pending``: a submitted reference (the very bytes object) that must not be put in
        force once prepared; a message that arrives again is.
        """
        in_force = self._in_force_bytes.pop('reference', None)
        self._withdrawn = in_force if pending is None else pending
        self._after_step.drop('reference')
        self._controller.schedule = None
        self.reference, self.reference_frame, self._reference_samples = None, '', None
        self.mission_running = False
        self.submit('restore', self._in_force())   # the child's mirror too

    def refuse(self, kind: str, reason: str) -> None:
        """Refuse an input before it is prepared (the node's own checks: its frame)."""
        self.refusals.refuse(kind, InvalidMessageError(reason))

    def _pending(self, kind: str) -> bool:
        """Tell whether an input of ``kind`` is on its way to in force (then none is skipped)."""
        worker = self._intake.worker if kind == 'obstacles' else self._worker
        return worker.pending(kind) or self._after_step.holds(kind)

    # -- the swap -----------------------------------------------------------------------
    def _take_answer(self, kind: str, prepared: Tuple[Any, Any, Stages]) -> None:
        """Take the child's answer: a list's checks (kind 'obstacles') are a scene report."""
        self._take_prepared('check' if kind == 'obstacles' else kind, prepared)

    def _take_prepared(self, kind: str, prepared: Tuple[Any, Any, Stages]) -> None:
        """Take a prepared input (executor's thread): in force at the end of the next step."""
        prepared[2].mark('handed')
        self._after_step.take(kind, prepared)

    def end_of_step(self) -> None:
        """Put the prepared inputs in force, in order: a step's command is out."""
        self._after_step.end_of_step()

    def _period(self) -> float:
        """Return the control period [s]."""
        return 1.0 / self._params().control_rate

    def _put_in_force(self, kind: str, prepared: Tuple[Any, Any, Stages]) -> None:
        data, result, stages = prepared
        if kind == 'reference' and data is self._withdrawn:
            return   # withdrawn while it was prepared
        stages.mark('waited')
        with self._activity.doing(Activity.MARKERS if kind == 'markers'
                                  else Activity.INPUT_SWAP):
            if kind in ('obstacles', 'reference'):
                self._in_force_bytes[kind] = data
            if kind == 'obstacles':
                self._put_obstacles(data, result)
            elif kind == 'reference':
                self._put_reference(result)
            elif kind == 'check':
                self._report_scene(result)
            elif kind == 'markers':
                self.markers.publish(result)
        if kind in ('obstacles', 'reference'):
            self.timing.note(kind, stages)

    def _put_obstacles(self, data: bytes, result: Any) -> None:
        changed = len(result.obstacles) != len(self._controller.obstacles)
        self._controller.set_obstacles(moving_obstacles(result))
        self.applied['obstacles'] += 1
        # a perception node republishes every frame: a line per change in the count
        if changed or not self.obstacles_received:
            self._node.get_logger().info(f'obstacles: {len(result.obstacles)}')
        self.obstacles_received = True
        self.markers.request()
        # the child's mirror, and the checks: reported when they come (kind 'check')
        self._worker.submit('obstacles', (data, self._situation(), Stages()))

    def _put_reference(self, result: Any) -> None:
        reference = result.reference
        self._controller.set_reference(reference, result.start, result.new_mission)
        self.reference, self._reference_start = reference, result.start
        self._reference_samples, self.reference_frame = result.samples, result.frame_id
        self.applied['reference'] += 1
        self.new_missions += int(result.new_mission)
        self.mission_running &= not result.new_mission
        self._node.get_logger().info(
            f'reference ({"new mission" if result.new_mission else "continued"}): '
            f'{result.poses} poses, {reference.duration:.2f} s from t = '
            f'{result.start:.3f} s, frame {result.frame_id!r}')
        self._report_scene(result.issues)

    def _report_scene(self, issues: List[SceneIssue]) -> None:
        self.scene_issues = list(issues)
        self._scene.report(issues)

    def stop(self) -> None:
        """Stop the input, obstacle and markers threads and the children (pending: dropped)."""
        self._intake.stop()
        self._worker.stop()
        self.markers.stop()
