"""The controller's slow inputs: references and obstacle lists, prepared off the control path.

Obstacle lists and Paths are taken serialized (``submit``), handed to one input thread
(nodes.input_worker: latest wins) that has them parsed and checked (A1, A3, margins) in
a child process (nodes.input_prep; the markers in another, at normal scheduling: nodes.
marker_pipeline), and put in force in the slack after a control step (nodes.after_step:
at once within half a period of a step's end, else at the end of the next step): the
swap, the rebuild of the screening's short list and the publication of a large message
then use the slack after a command, not the moments before a tick. While no step runs
they go in at once; a one-shot timer puts them in should the next step not come. A
message byte for byte the one in force is not prepared again; a refused one
changes nothing.

Issue 25: the child is started and warmed before the node spins (nodes.input_prep,
``warm``), so the first inputs come into force as fast as later ones; the time from an
input's arrival to its being in force is kept per kind (``in_force_s``, reported in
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
import math
import time
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np
from rclpy.node import Node
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.references import SampledReference
from vfo_avoid_ros.control.scene import SceneIssue
from vfo_avoid_ros.conversion.messages import InvalidMessageError
from vfo_avoid_ros.nodes.activity import Activity, ActivityLog
from vfo_avoid_ros.nodes.after_step import AfterStep
from vfo_avoid_ros.nodes.input_caps import InputCaps, too_large
from vfo_avoid_ros.nodes.input_prep import (
    InForce,
    moving_obstacles,
    PreparerProcess,
    Situation,
    Stages,
    stages_text,
)
from vfo_avoid_ros.nodes.input_worker import InputWorker
from vfo_avoid_ros.nodes.log_throttle import LOG_PERIOD, reason_of, ReasonThrottle, ThrottledLog
from vfo_avoid_ros.nodes.marker_pipeline import MarkerPipeline
from vfo_avoid_ros.nodes.runtime import SceneLog
from vfo_avoid_ros.nodes.timers import OneShots

#: throttle period of refused-input warnings [s]
THROTTLE = 1.0
#: no caps (a SlowInputs built without them)
UNCAPPED = InputCaps(path_poses=2 ** 62, obstacles=2 ** 62)


def in_force_values(in_force_s: Dict[str, float],
                    stages: Dict[str, Dict[str, float]]) -> Dict[str, Any]:
    """Return, per kind, '<kind>_in_force_s' (nan: none yet) and '<kind>_in_force_stages'.

    ``in_force_s`` and ``stages``: a SlowInputs' ``in_force_s`` and ``in_force_stages``.
    """
    out: Dict[str, Any] = {}
    for kind in ('reference', 'obstacles'):
        out[f'{kind}_in_force_s'] = in_force_s.get(kind, math.nan)
        out[f'{kind}_in_force_stages'] = stages_text(stages.get(kind, {}))
    return out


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
        self._log = ThrottledLog(node.get_logger(), ReasonThrottle(log_period))
        self._params, self._position, self._caps = params, position, caps
        self._activity = ActivityLog() if activity is None else activity
        #: seconds from arrival to in force of the last input of each kind
        self.in_force_s: Dict[str, float] = {}
        #: where they went: queued (for the input thread), the child's stages (parsed,
        #: checked, tree), pipe (the rest of the round trip), handed (to the executor),
        #: waited (for the end of a step), swap [s]
        self.in_force_stages: Dict[str, Dict[str, float]] = {}
        self._scene = SceneLog(node)
        self._loggers = {kind: node.get_logger().get_child(kind)
                         for kind in ('reference', 'obstacles')}
        self.reference: Optional[SampledReference] = None
        self.reference_frame = ''
        self._reference_start = 0.0
        self._reference_samples: Optional[Tuple[np.ndarray, ...]] = None
        self.obstacles_received = False
        self.scene_issues: List[SceneIssue] = []
        #: refused and applied messages per kind; inputs equal to the one in force (skipped)
        self.refused: Counter = Counter()
        self.applied: Counter = Counter()
        self.unchanged: Counter = Counter()
        self.new_missions = 0
        self.mission_running = False   # a fresh command sent since the mission began
        self._in_force_bytes: Dict[str, bytes] = {}
        #: the last refused message of each kind (serialized) and why
        self.last_refused: Dict[str, Tuple[Any, BaseException]] = {}
        self._withdrawn: Optional[bytes] = None   # a reference not to put in force
        self.markers = MarkerPipeline(node, shots, markers_rate, frame_id,
                                      lambda: self._controller.obstacles.as_array(),
                                      self._take_prepared, self._refuse)
        self._after_step = AfterStep(shots, self._period, self._put_in_force)
        self._process = PreparerProcess(f'{node.get_name()}-inputs', self._in_force)
        self._warm()
        self._worker = InputWorker(node, lambda kind, item: self.prepare(kind, item),
                                   self._take_prepared, self._refuse,
                                   interrupt=self._process.stop, later=('check',))

    # -- public state -------------------------------------------------------------------
    @property
    def ready(self) -> bool:
        """Tell whether a reference and an obstacle list are in force."""
        return self.reference is not None and self.obstacles_received

    @property
    def idle(self) -> bool:
        """Tell whether every received reference and obstacle list has been handled."""
        return self._worker.idle and not self._after_step.waiting

    @property
    def worker(self) -> InputWorker:
        """Return the input thread (its counts: prepared, superseded)."""
        return self._worker

    @property
    def process_pid(self) -> Optional[int]:
        """Return the pid of the child process that prepares the inputs (None: none yet)."""
        return self._process.pid

    def _warm(self) -> None:
        """Start the child and warm it, before the node spins (one thread calls it yet)."""
        try:
            self._process.warm()
        except Exception as err:  # the first input will try to start it again
            self._node.get_logger().warning(f'the input process did not warm up ({err!r})')

    def process_below(self, priority: int) -> Optional[str]:
        """Run the input process under SCHED_FIFO two levels below ``priority`` (at least 1).

        The control thread runs at ``priority``, the input thread one level below: the
        child's work comes after theirs, and before the machine's normal processes (issue
        25: beside CPU-bound programs at normal priority a list of 10,000 obstacles took
        0.2 s to come into force). Return why it was refused (it stays at normal
        priority), or None.
        """
        return self._process.realtime(max(1, priority - 2))

    # -- in -----------------------------------------------------------------------------
    def submit(self, kind: str, data: Any) -> None:
        """Hand an input (serialized) to the input thread, with the situation it meets.

        ``kind``: 'reference', 'obstacles' (serialized messages), 'check' (the scene
        checks again, data None); markers have their own (nodes.marker_pipeline).
        """
        arrived = time.monotonic()
        if kind in ('reference', 'obstacles'):
            problem = too_large(kind, data, self._caps())
            if problem:
                self.refused[kind] += 1
                # a logger per kind: rclpy throttles per call site and logger
                self._loggers[kind].error(f'{kind} refused: {problem}',
                                          throttle_duration_sec=THROTTLE)
                return
        if data is not None and data == self._in_force_bytes.get(kind):
            self.unchanged[kind] += 1
            return
        self._worker.submit(kind, (data, self._situation(), Stages(arrived)))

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
            self.last_refused[kind] = (data, err)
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
        self._refuse(kind, InvalidMessageError(reason))

    def _refuse(self, kind: str, err: BaseException) -> None:
        self.refused[kind] += 1
        log = self._node.get_logger()
        if not isinstance(err, InvalidMessageError):
            log.error(f'{kind} could not be prepared ({err!r}): ignored',
                      throttle_duration_sec=THROTTLE)
            return
        self._log.warning((kind, reason_of(str(err))), f'{kind} refused: {err}')

    # -- the swap -----------------------------------------------------------------------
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
                self._put_obstacles(result)
            elif kind == 'reference':
                self._put_reference(result)
            elif kind == 'check':
                self._report_scene(result)
            elif kind == 'markers':
                self.markers.publish(result)
        if kind in ('obstacles', 'reference'):
            stages.mark('swap')
            self.in_force_s[kind] = sum(stages.seconds.values())
            self.in_force_stages[kind] = stages.seconds
            self._loggers[kind].debug(f'in force {1e3 * self.in_force_s[kind]:.1f} ms after '
                                      f'arrival: {stages.text()}')

    def _put_obstacles(self, result: Any) -> None:
        changed = len(result.obstacles) != len(self._controller.obstacles)
        self._controller.set_obstacles(moving_obstacles(result))
        self.applied['obstacles'] += 1
        # a perception node republishes every frame: a line per change in the count
        if changed or not self.obstacles_received:
            self._node.get_logger().info(f'obstacles: {len(result.obstacles)}')
        self.obstacles_received = True
        self.markers.request()
        self._report_scene(result.issues)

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
        """Stop the input and markers threads and their children (pending: dropped)."""
        self._worker.stop()
        self.markers.stop()
