"""The controller's slow inputs prepared in a process of its own: parse, check, draw.

An obstacle list of 10,000 rows republished at 10 Hz costs tens of milliseconds of CPU
per message: the scene checks (A1 along the reference, A3 pairs, margins) and the
markers of RViz. In a thread of the controller's interpreter that work competes with
the control step for the GIL: measured, it put 16 ms of jitter on a 45 Hz loop. So the
controller's subscriptions take the inputs serialized (``raw``: a copy of bytes, no
Python message objects) and one child process deserializes and checks them (the markers
are drawn in another, nodes.marker_pipeline); the controller's input thread only moves
bytes and arrays through a pipe, which releases the GIL while it waits. An obstacle
list's zones are parsed in the controller too (``parse_obstacles``, vectorised: nodes.
obstacle_intake), so that the list is in force without the round trip; the child gets
it afterwards for its mirror and answers with the checks only.

The child keeps a mirror of what is in force (the obstacles and the reference it last
prepared), because checking one input needs the other: the controller applies every
prepared result, in order, so the mirror is what will be in force. What the preparation
needs of the controller's own state (parameters, the robot's position, where the
freezing's schedule is) travels with each job as a ``Situation``. Should the child die,
the next job starts a new one and first restores the mirror from the controller.

The child is started and warmed at the controller's start-up (``PreparerProcess.warm``: a
dummy obstacle list, Path and markers prepared on a scratch preparer, so the imports and
first-call costs are paid before the node spins): the first inputs then come into force
as fast as later ones (issue 25: they took 1-4 s when the first input started the child).

The child runs at the controller's normal priority while the control thread runs under
normal scheduling, and under SCHED_FIFO two levels below it once that runs under
SCHED_FIFO (``PreparerProcess.realtime``): beside CPU-bound programs a child niced by 10
took 0.3-5 s to prepare the first Path or list (issue 25, the benchmark's contention), one
at normal priority 0.2 s for a list of 10,000 obstacles. Each answer carries the job's
stages (``Stages``: parsed, checked), so the controller can tell where the time
from an input's arrival to its being in force went. It ignores SIGINT (a Ctrl-C in a terminal
reaches the whole process group; the controller decides when it stops) and ends when the
controller's end of the pipe closes, also when the controller is killed.
"""

from __future__ import annotations

from dataclasses import dataclass
import multiprocessing
from multiprocessing.connection import Connection
import signal
import time
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

from nav_msgs.msg import Path
import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.params import (
    ControllerParams,
    effective_pose_timeout,
    PathTiming,
    ScenarioParams,
)
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.footprint import inflate
from vfo_avoid_ros.control.missions import continues, merge_windows
from vfo_avoid_ros.control.moving import MovingObstacles
from vfo_avoid_ros.control.path_timing import robot_limits, times_here
from vfo_avoid_ros.control.references import make_reference, SampledReference
from vfo_avoid_ros.control.scene import (
    A1_RESOLUTION,
    check_moving,
    check_scene,
    ReferenceBlocks,
    SceneIssue,
)
from vfo_avoid_ros.conversion.cdr_counts import path_arrays
from vfo_avoid_ros.conversion.marker_cdr import obstacle_markers_cdr
from vfo_avoid_ros.conversion.messages import (
    checked_path_poses,
    increasing,
    obstacle_rows_from_msg,
    obstacles_msg,
    path_arrays_of,
    PathArrays,
    reference_from_samples,
    reference_path_msg,
    timed_samples,
    untimed_start_ns,
)
from vfo_avoid_ros.nodes.runtime import realtime_priority

#: longest stretch of a reference checked against A1 [s]
SCENE_HORIZON = 3600.0
#: a continued Path keeps the old samples from this long before the schedule's point [s]
MERGE_MARGIN = 2.0
#: how long the child is given to end before it is killed [s]
STOP_TIMEOUT = 2.0

Samples = Tuple[Any, ...]


@dataclass(frozen=True)
class Situation:
    """What preparing an input needs of the controller's state, taken when it arrived."""

    params: ControllerParams
    position: Optional[Tuple[float, float]] = None   # the robot's latest position
    #: the controller has sent a command from a fresh pose in the current mission: the
    #: position is no longer a start (being in Gamma then is avoidance, not a warning)
    running: bool = False
    schedule_now: Optional[float] = None   # absolute reference time the schedule is at [s]
    #: clock time the input arrived [ns]: the start of a Path timed here whose stamps
    #: and header stamp are all zero (None: such a Path is refused)
    now_ns: Optional[int] = None
    #: the frame of the Path in force ('': none): a Path in another frame is a new mission
    reference_frame: str = ''


@dataclass(frozen=True)
class InForce:
    """What the controller has in force: restores a new child's mirror."""

    obstacles: Obstacles
    reference: Optional[SampledReference]
    reference_start: float
    samples: Optional[Samples]


@dataclass(frozen=True)
class ObstaclesResult:
    """A parsed list: the zones as received, and their velocities (None: static).

    ``received``: the clock time the list arrived [s], when its positions are valid.
    """

    obstacles: Obstacles
    velocity: Optional[np.ndarray] = None   # (M, 2) [vx, vy]
    received: float = 0.0


def parse_obstacles(data: bytes, situation: Situation) -> ObstaclesResult:
    """Parse a serialized Float64MultiArray of rows (InvalidMessageError: refused).

    Rows [x, y, r, R] or [x, y, r, R, vx, vy] (control.moving: positions valid when the
    list arrived, ``situation.now_ns``; without that time the list is static). Every r
    and R grows by the robot_radius in force (control.footprint). Vectorised: the
    controller's obstacle thread runs it (nodes.obstacle_intake), the child too.
    """
    rows = inflate(obstacle_rows_from_msg(deserialize_message(data, Float64MultiArray)),
                   situation.params.robot_radius)
    velocity = rows[:, 4:] if rows.shape[1] > 4 and np.any(rows[:, 4:] != 0.0) else None
    if situation.now_ns is None:
        velocity = None   # no arrival time to anchor the motion: static
    received = 0.0 if situation.now_ns is None else situation.now_ns * 1e-9
    return ObstaclesResult(Obstacles.from_array(rows[:, :4]), velocity, received)


def moving_obstacles(result: ObstaclesResult) -> Union[Obstacles, MovingObstacles]:
    """Return what the controller takes of a prepared list: moving zones, or the static list."""
    if result.velocity is None:
        return result.obstacles
    return MovingObstacles(result.obstacles, np.ascontiguousarray(result.velocity[:, 0]),
                           np.ascontiguousarray(result.velocity[:, 1]), result.received)


@dataclass(frozen=True)
class ReferenceResult:
    reference: SampledReference
    start: float
    samples: Samples
    frame_id: str
    new_mission: bool
    issues: List[SceneIssue]
    poses: int


class Stages:
    """The durations of one job's stages [s], in order: where its time went (issue 25).

    ``start``: when the first stage began [s, time.monotonic] (None: now).
    """

    def __init__(self, start: Optional[float] = None) -> None:
        self._at = time.monotonic() if start is None else start
        self.seconds: Dict[str, float] = {}

    def mark(self, stage: str) -> None:
        """Close a stage now: it lasted since the stage before it ended, or since the start."""
        now = time.monotonic()
        self.seconds[stage] = now - self._at
        self._at = now

    def extend(self, seconds: Dict[str, float]) -> None:
        """Add stages measured elsewhere (the child's), which lasted until now."""
        self.seconds.update(seconds)
        self._at = time.monotonic()

    def text(self) -> str:
        """Return 'stage 12.3 ms, ...'."""
        return stages_text(self.seconds)


def stages_text(seconds: Dict[str, float]) -> str:
    """Return stage durations [s] as 'stage 12.3 ms, ...'."""
    return ', '.join(f'{stage} {1e3 * s:.1f} ms' for stage, s in seconds.items())


class InputPreparer:
    """Prepare obstacle lists, Paths, scene checks and markers; mirror what is in force.

    ``stages``: the stages of the last job (parsed, checked, ...); ``a1_samples``: the
    samples of the last reference checked against A1 (control.scene.ReferenceBlocks),
    kept for the next obstacle list.
    """

    def __init__(self) -> None:
        self.obstacles = Obstacles.empty()
        self.reference: Optional[SampledReference] = None
        self.reference_start = 0.0
        self.samples: Optional[Samples] = None
        self.stages = Stages()
        self.a1_samples: Optional[ReferenceBlocks] = None

    def prepare(self, kind: str, data: Any, situation: Optional[Situation]) -> Any:
        """Prepare one job; raises (InvalidMessageError: refused) and then changes nothing."""
        self.stages = Stages()
        if kind == 'obstacles':   # parsed in the controller already: the checks go back
            return self.prepare_obstacles(data, situation)
        if kind == 'reference':
            return self.prepare_reference(data, situation)
        if kind == 'check':
            return self.check(self.obstacles, self.reference, situation, not situation.running)
        if kind == 'markers':   # data: (the obstacle rows, the frame); nodes.marker_pipeline
            return obstacle_markers_cdr(*data)
        if kind == 'warm':
            return warm_up()
        if kind == 'restore':
            self.obstacles, self.reference = data.obstacles, data.reference
            self.reference_start, self.samples = data.reference_start, data.samples
            return None
        raise ValueError(f'unknown input kind {kind!r}')

    def prepare_obstacles(self, data: bytes, situation: Situation) -> List[SceneIssue]:
        """Parse a list (``parse_obstacles``), take it as the mirror; return its checks."""
        result = parse_obstacles(data, situation)
        obstacles = result.obstacles
        self.stages.mark('parsed')
        issues = self.check(obstacles, self.reference, situation, not situation.running)
        if result.velocity is not None:
            p = situation.params
            issues += check_moving(obstacles, np.hypot(result.velocity[:, 0],
                                                       result.velocity[:, 1]),
                                   p.omega_wheel_max * p.wheel_radius,
                                   p.expected_delay + 1.0 / p.control_rate)
        self.stages.mark('checked')
        self.obstacles = obstacles
        return issues

    def prepare_reference(self, data: bytes, situation: Situation) -> ReferenceResult:
        """Parse a serialized Path; a continuation keeps the old samples still needed."""
        path = path_arrays(data) or path_arrays_of(deserialize_message(data, Path))
        samples = self.path_samples(path, situation)
        reference, start = reference_from_samples(samples)
        self.stages.mark('parsed')
        in_force = situation.reference_frame
        moved = bool(in_force) and path.frame_id != in_force
        new_mission = moved or self.reference is None or not continues(
            self.reference, self.reference_start, reference, start)
        if not new_mission and situation.schedule_now is not None:
            keep_from = int(round((situation.schedule_now - MERGE_MARGIN) * 1e9))
            samples = merge_windows(self.samples, samples, keep_from)
            if samples[0][0] < int(round(start * 1e9)):
                reference, start = reference_from_samples(samples)
        issues = self.check(self.obstacles, reference, situation,
                            new_mission or not situation.running)
        self.stages.mark('checked')
        self.reference, self.reference_start, self.samples = reference, start, samples
        return ReferenceResult(reference, start, samples, path.frame_id, new_mission,
                               issues, len(path.stamps))

    @staticmethod
    def path_samples(path: PathArrays, situation: Situation) -> Samples:
        """Return a Path's samples: its stamps, or timed here (the path_timing parameter)."""
        p = situation.params
        poses = checked_path_poses(path)
        if not times_here(PathTiming(p.path_timing), poses[0]):
            return increasing(poses)
        limits = robot_limits(p.path_speed, p.path_accel, p.path_lateral_accel,
                              p.omega_wheel_max, p.wheel_radius, p.wheel_base)
        start = untimed_start_ns(poses[0], path.header_ns, situation.now_ns)
        return timed_samples(poses, limits, start)

    def check(self, obstacles: Obstacles, reference: Optional[SampledReference],
              situation: Situation, at_start: bool) -> List[SceneIssue]:
        """Run control.scene's checks with the controller's parameters.

        ``at_start``: the robot's position is checked as the start of a mission. The
        samples of the reference that A1 measures are kept for the next check against
        the same reference (a new obstacle list every frame).
        """
        p = situation.params
        horizon = SCENE_HORIZON if reference is None else min(reference.duration,
                                                              SCENE_HORIZON)
        start = situation.position if at_start else None
        if reference is not None and (self.a1_samples is None or not self.a1_samples.serves(
                reference, horizon, A1_RESOLUTION)):
            self.a1_samples = ReferenceBlocks(reference, horizon, A1_RESOLUTION)
        return check_scene(obstacles, reference, start, p.omega_wheel_max,
                           p.wheel_radius, p.control_rate, p.expected_delay, horizon,
                           effective_pose_timeout(p), self.a1_samples)


def warm_up() -> int:
    """Prepare a dummy obstacle list, Path and markers; return the Path's pose count.

    On a scratch preparer: the mirror of what is in force is not touched.
    """
    scratch = InputPreparer()
    situation = Situation(ControllerParams(), position=(0.0, 0.0))
    obstacles = serialize_message(obstacles_msg(np.array([[1.0, 1.0, 0.05, 0.2]])))
    path = serialize_message(reference_path_msg(make_reference(ScenarioParams()), 0, 2.0,
                                                0.02, 'map'))
    scratch.prepare('obstacles', obstacles, situation)
    result = scratch.prepare('reference', path, situation)
    scratch.prepare('markers', (scratch.obstacles.as_array(), 'map'), situation)
    scratch.prepare('check', None, situation)
    return result.poses


def serve(conn: Connection) -> None:
    """Run in the child: answer each (kind, data, situation) with (ok, result or error, stages).

    ``stages``: the job's stages [s] (Stages).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    preparer = InputPreparer()
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        try:
            answer: Tuple[bool, Any, Dict[str, float]] = (True, preparer.prepare(*job),
                                                          preparer.stages.seconds)
        except Exception as err:  # refused (or failed): the controller reports it
            answer = (False, err, preparer.stages.seconds)
        try:
            conn.send(answer)
        except (EOFError, OSError):
            return
        except Exception as err:  # an answer that does not pickle
            conn.send((False, RuntimeError(f'{type(err).__name__}: {err}'), {}))


class InputProcessError(RuntimeError):
    """The child process ended in the middle of a job."""


def _context() -> Any:
    """Return forkserver where the platform has it: children fork from a clean server."""
    if 'forkserver' in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context('forkserver')
        ctx.set_forkserver_preload([__name__])
        return ctx
    return multiprocessing.get_context('spawn')


class PreparerProcess:
    """The child process; ``call`` blocks the calling thread only (the pipe frees the GIL).

    One thread calls (the controller's input thread); ``stop`` may come from another.
    """

    def __init__(self, name: str, in_force: Optional[Callable[[], InForce]] = None) -> None:
        """``in_force``: what a restarted child is given again (None: it keeps no state)."""
        self._name = name
        self._in_force = in_force
        self._conn: Optional[Connection] = None
        self._process: Any = None
        self._stopped = False
        self.starts = 0
        self.fifo = 0   # the SCHED_FIFO priority of the children (0: normal scheduling)
        #: the last job's stages in the child, then 'pipe': the rest of its round trip [s]
        self.stages: Dict[str, float] = {}

    @property
    def pid(self) -> Optional[int]:
        """Return the child's process id (None: not running)."""
        return None if self._process is None else self._process.pid

    def call(self, kind: str, data: Any, situation: Optional[Situation] = None) -> Any:
        """Prepare one job in the child (started, or restarted and restored, if needed).

        A child that ends during the job (killed, or found dead only then) is replaced and
        the job tried once more; if that child ends too, the job is refused
        (InputProcessError): it may be what kills them.
        """
        for attempt in range(2):
            if self._conn is not None and not self._process.is_alive():
                self._reap()
            if self._conn is None:
                self._start()
                if self.starts > 1 and self._in_force is not None:
                    self._exchange('restore', self._in_force(), None)
            try:
                return self._exchange(kind, data, situation)
            except InputProcessError:
                if attempt or self._stopped:
                    raise
        raise AssertionError('unreachable')

    def realtime(self, priority: int) -> Optional[str]:
        """Run the child (and the ones started later) under SCHED_FIFO at ``priority``.

        Set from this process (it has CAP_SYS_NICE, or an rtprio limit, when its control
        thread runs under SCHED_FIFO): a separate process, the child never holds the
        control thread's interpreter lock. Return why it was refused, or None.
        """
        self.fifo = priority
        pid = self.pid
        return None if pid is None else realtime_priority(priority, pid)

    def warm(self) -> int:
        """Start the child and have it prepare dummy inputs (see ``warm_up``)."""
        return self.call('warm', None)

    def _exchange(self, kind: str, data: Any, situation: Optional[Situation]) -> Any:
        sent = time.monotonic()
        try:
            self._conn.send((kind, data, situation))
            ok, value, stages = self._conn.recv()
        except (EOFError, OSError) as err:
            self._reap()
            raise InputProcessError(f'the input process ended while preparing {kind}; '
                                    'the next input starts a new one') from err
        self.stages = dict(stages, pipe=time.monotonic() - sent - sum(stages.values()))
        if not ok:
            raise value
        return value

    def _start(self) -> None:
        if self._stopped:
            raise InputProcessError('the input process is stopped')
        ctx = _context()
        ours, theirs = ctx.Pipe()
        self._process = ctx.Process(target=serve, args=(theirs,), name=self._name,
                                    daemon=True)
        self._process.start()
        theirs.close()
        self._conn = ours
        self.starts += 1
        if self.fifo:
            realtime_priority(self.fifo, self._process.pid)   # refused: normal, as asked

    def _reap(self) -> None:
        process, conn = self._process, self._conn
        self._process = self._conn = None
        if process is not None:
            process.join(timeout=STOP_TIMEOUT)
            if process.is_alive():
                process.kill()
                process.join(timeout=STOP_TIMEOUT)
        if conn is not None:
            conn.close()

    def stop(self) -> None:
        """End the child; a call waiting for it raises InputProcessError, later calls too."""
        self._stopped = True
        process = self._process
        if process is not None and process.is_alive():
            process.terminate()
            process.join(timeout=STOP_TIMEOUT)
            if process.is_alive():
                process.kill()
