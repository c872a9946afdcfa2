"""Fuzzing a live ControllerNode: random and malformed inputs, every command checked.

Shared by ``test/nodes/test_fuzz_controller.py`` (hypothesis ``@given``) and the fuzz part of
``benchmarks.ros`` (``python -m benchmarks.fuzz --inputs N --seed S --out FILE``, which runs
``fuzz(n_inputs, seed)``). Inputs are small frozen specs drawn by the hypothesis
strategies below; ``ControllerFuzzer.run`` turns each into a message (stamps relative
to the node's clock at that moment) or a ``set_parameters`` call, spins until the node
handled it and checks every ``wheel_velocities`` message it publishes: exactly two
finite values with |omega| <= the omega_wheel_max in force, one command per pose
(trigger 'pose'), no exception out of any callback, refused parameters leave the node
unchanged. What went wrong is collected as text in ``ControllerFuzzer.bad``.
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import math
import pathlib
import time
import traceback
from typing import Any, Callable, List, Optional, Sequence, Tuple, Union

from benchmarks.ros.experiment import EXPERIMENT, REFERENCE
from benchmarks.ros.processes import next_domain_id, next_namespace
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from hypothesis import given, HealthCheck, Phase, seed, settings
from hypothesis import strategies as st
from nav_msgs.msg import Path
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.logging import LoggingSeverity
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from vfo_avoid_ros.config.experiment import obstacle_table
from vfo_avoid_ros.config.params import ControllerParams, effective_pose_timeout
from vfo_avoid_ros.conversion.messages import obstacles_msg, pose_msg, reference_path_msg
from vfo_avoid_ros.evaluation.random_scenes import obstacle_field
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.controller import ControllerNode

SEC = 1_000_000_000
#: builtin_interfaces/Time: int32 seconds, uint32 nanoseconds
SEC_MIN, SEC_MAX, NSEC_MAX = -2**31, 2**31 - 1, 2**32 - 1
#: wall-clock seconds to wait for the node to handle one input
ANSWER_TIMEOUT = 30.0
#: rows of the big obstacle tables; 'a3' is accepted (seconds of work), the rest refused
BIG_ROWS = 10_000
BIG_KINDS = ('a3', 'nan', 'r<=0', 'R<=r', 'length')
NASTY = (math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, 0.0, -0.0, 5e-324)
#: parameters the fuzzer changes, and the kinds of values it tries
PARAM_NAMES = ('k1', 'kp', 'omega_wheel_max', 'control_rate', 'freeze_mode', 'pose_timeout',
               'h_epsilon', 'goal_tolerance', 'saddle_escape', 'delay_compensation',
               'expected_delay', 'wheel_radius', 'wheel_base', 'trigger', 'frame_id')
#: experiment 1's obstacle [x, y, r, R]: the known-good state has it, and its reference
OBSTACLE = obstacle_table(EXPERIMENT.scenario)[0]
#: the commands are counted: reliable and KEEP_ALL, none lost while the CPU is busy
EVERY_MESSAGE = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.VOLATILE)


# -- input specs ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Stamp:
    """A stamp ``offset`` seconds from the node clock, or absolute (sec, nanosec)."""

    offset: Optional[float] = 0.0
    sec: int = 0
    nanosec: int = 0

    def msg(self, now_ns: int) -> Time:
        if self.offset is None:
            return Time(sec=self.sec, nanosec=self.nanosec)
        ns = now_ns + int(self.offset * SEC)
        sec, nanosec = divmod(ns, SEC)
        return Time(sec=min(max(sec, SEC_MIN), SEC_MAX), nanosec=nanosec)


@dataclass(frozen=True)
class PoseInput:
    stamp: Stamp
    x: float
    y: float
    z: float
    quaternion: Tuple[float, float, float, float]


@dataclass(frozen=True)
class PathInput:
    """A Path: first stamp, then increments [ns] (zero or negative ones are malformed)."""

    start: Stamp
    steps_ns: Tuple[int, ...]
    poses: Tuple[Tuple[float, float, float], ...]  # x, y, yaw


@dataclass(frozen=True)
class ObstaclesInput:
    values: Tuple[float, ...]
    dims: Tuple[Tuple[str, int, int], ...] = ()
    data_offset: int = 0


@dataclass(frozen=True)
class BigObstacles:
    """BIG_ROWS rows: A3-respecting ('a3', accepted) or with one bad row or value."""

    kind: str


@dataclass(frozen=True)
class ParamInput:
    name: str
    value: Any


FuzzInput = Union[PoseInput, PathInput, ObstaclesInput, BigObstacles, ParamInput]


# -- strategies -----------------------------------------------------------------------------
def numbers(low: float = -2.0, high: float = 2.0) -> st.SearchStrategy[float]:
    """Mostly plausible values, sometimes NaN, inf, huge, tiny or anything at all."""
    plausible = st.floats(low, high)
    return st.one_of(plausible, plausible, plausible, st.sampled_from(NASTY), st.floats())


def stamps() -> st.SearchStrategy[Stamp]:
    """Fresh, slightly old, stale, future, far past/future and raw (sec, nanosec) stamps."""
    offsets = st.one_of(st.just(0.0), st.floats(-0.45, 0.0), st.floats(-30.0, 30.0),
                        st.sampled_from([-0.6, 0.6, -1e6, 1e6, -1e9, 1e9]))
    raw = st.builds(Stamp, offset=st.none(), sec=st.integers(SEC_MIN, SEC_MAX),
                    nanosec=st.integers(0, NSEC_MAX))
    return st.one_of(st.builds(Stamp, offset=offsets), st.builds(Stamp, offset=offsets), raw)


def quaternions() -> st.SearchStrategy[Tuple[float, float, float, float]]:
    """Draw unit yaw quaternions mostly; zero, non-unit and non-finite ones too."""
    unit = st.floats(-math.pi, math.pi).map(
        lambda a: (0.0, 0.0, math.sin(0.5 * a), math.cos(0.5 * a)))
    anything = st.tuples(numbers(-1.5, 1.5), numbers(-1.5, 1.5), numbers(-1.5, 1.5),
                         numbers(-1.5, 1.5))
    return st.one_of(unit, unit, st.just((0.0, 0.0, 0.0, 0.0)), anything)


def poses() -> st.SearchStrategy[PoseInput]:
    """Draw valid fresh poses two times in three, anything else otherwise."""
    angle = st.floats(-math.pi, math.pi)
    valid = st.builds(PoseInput, stamp=st.builds(Stamp, offset=st.floats(-0.45, 0.0)),
                      x=st.floats(-2.0, 2.0), y=st.floats(-2.0, 2.0), z=st.just(0.0),
                      quaternion=angle.map(
                          lambda a: (0.0, 0.0, math.sin(0.5 * a), math.cos(0.5 * a))))
    anything = st.builds(PoseInput, stamp=stamps(), x=numbers(), y=numbers(),
                         z=st.one_of(st.just(0.0), numbers()), quaternion=quaternions())
    return st.one_of(valid, valid, anything)


def paths() -> st.SearchStrategy[PathInput]:
    """Draw valid paths from about now, and empty, one-pose, non-increasing, NaN, huge ones."""
    angle = st.floats(-math.pi, math.pi)
    valid_step = st.integers(SEC // 100, SEC)
    step = st.one_of(valid_step, valid_step, st.integers(-SEC, 0), st.integers(1, 3600 * SEC))
    any_pose = st.tuples(numbers(), numbers(), numbers(-4.0, 4.0))
    valid_pose = st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), angle)
    valid_start = st.builds(Stamp, offset=st.floats(-10.0, 1.0))

    @st.composite
    def build(draw: Callable, valid: bool) -> PathInput:
        n = draw(st.integers(2, 60) if valid else st.integers(0, 40))
        steps = st.lists(valid_step if valid else step, min_size=max(n - 1, 0),
                         max_size=max(n - 1, 0))
        pose = valid_pose if valid else any_pose
        return PathInput(draw(valid_start if valid else st.one_of(valid_start, stamps())),
                         tuple(draw(steps)),
                         tuple(draw(st.lists(pose, min_size=n, max_size=n))))

    return st.one_of(build(True), build(True), build(False))


def obstacle_tables() -> st.SearchStrategy[Any]:
    """Draw valid (possibly overlapping) rows, rows with bad values, bad lengths and layouts."""
    radius = st.floats(0.01, 0.5)
    row = st.builds(lambda x, y, r, extra: (x, y, r, r + extra), st.floats(-2.0, 2.0),
                    st.floats(-2.0, 2.0), radius, st.floats(1e-3, 1.0))
    extreme = st.sampled_from([1e-300, 1e-12, 1e12, 1e300, 1.7e308])
    huge_row = st.builds(lambda x, y, r, grow: (x, y, r, r * grow if grow > 1.0 else r + grow),
                         st.one_of(st.floats(-2.0, 2.0), extreme), st.floats(-2.0, 2.0),
                         st.one_of(radius, extreme), st.one_of(extreme, st.floats(1e-3, 2.0)))
    bad_row = st.tuples(numbers(), numbers(), numbers(-1.0, 1.0), numbers(-1.0, 1.0))
    rows = st.lists(st.one_of(row, row, row, huge_row, bad_row), max_size=12).map(
        lambda rs: tuple(v for r in rs for v in r))
    ragged = st.lists(numbers(), max_size=30).map(tuple)
    dim = st.tuples(st.sampled_from(['obstacles', 'fields', '', 'x']), st.integers(0, 50),
                    st.integers(0, 200))
    table = st.builds(ObstaclesInput, values=st.one_of(rows, rows, ragged),
                      dims=st.one_of(st.just(()), st.just(()), st.lists(dim, max_size=3).map(
                          tuple)),
                      data_offset=st.one_of(st.just(0), st.just(0), st.integers(0, 40)))
    refused_big = st.sampled_from([k for k in BIG_KINDS if k != 'a3']).map(BigObstacles)
    return st.one_of(table, table, table, refused_big)


def parameter_values(name: str) -> st.SearchStrategy[Any]:
    """In-range and out-of-range values of the right type, and values of wrong types."""
    wrong = st.one_of(st.booleans(), st.text(max_size=8), st.integers(-10, 10),
                      st.lists(st.floats(allow_nan=False), max_size=3),
                      st.lists(st.text(max_size=3), max_size=2))
    if name == 'freeze_mode':
        right = st.sampled_from(['none', 'jump', 'resume', 'JUMP', '', 'sometimes'])
    elif name in ('trigger',):
        right = st.sampled_from(['timer', 'pose', 'never'])
    elif name == 'frame_id':
        right = st.text(max_size=12)
    elif name in ('saddle_escape', 'delay_compensation'):
        right = st.booleans()
    else:
        right = st.one_of(st.floats(1e-3, 100.0), st.floats(), st.sampled_from(NASTY),
                          st.integers(-5, 2000))
    return st.one_of(right, right, right, wrong)


def parameters() -> st.SearchStrategy[ParamInput]:
    """Draw a parameter name of PARAM_NAMES and a value to try."""
    return st.sampled_from(PARAM_NAMES).flatmap(
        lambda name: parameter_values(name).map(lambda v: ParamInput(name, v)))


def fuzz_inputs() -> st.SearchStrategy[FuzzInput]:
    """One fuzz input: a pose (most often), a path, an obstacle table or a parameter."""
    return st.one_of(poses(), poses(), poses(), paths(), obstacle_tables(), parameters())


# -- messages -------------------------------------------------------------------------------
def pose_message(spec: PoseInput, now_ns: int) -> PoseStamped:
    """Build the PoseStamped of a spec, its relative stamp taken from ``now_ns``."""
    msg = PoseStamped()
    msg.header.stamp = spec.stamp.msg(now_ns)
    msg.header.frame_id = 'map'
    p, q = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = float(spec.x), float(spec.y), float(spec.z)
    q.x, q.y, q.z, q.w = (float(v) for v in spec.quaternion)
    return msg


def path_message(spec: PathInput, now_ns: int) -> Path:
    """Build the Path of a spec; stamps are clamped to the int32 seconds of a Time."""
    msg = Path()
    msg.header.frame_id = 'map'
    first = spec.start.msg(now_ns)
    ns = first.sec * SEC + first.nanosec
    for k, (x, y, yaw) in enumerate(spec.poses):
        if k:
            ns += spec.steps_ns[k - 1]
        sec, nanosec = divmod(ns, SEC)
        ps = PoseStamped()
        ps.header.stamp = Time(sec=min(max(sec, SEC_MIN), SEC_MAX), nanosec=nanosec)
        ps.header.frame_id = 'map'
        ps.pose.position.x, ps.pose.position.y = float(x), float(y)
        ps.pose.orientation.z = math.sin(0.5 * yaw) if math.isfinite(yaw) else yaw
        ps.pose.orientation.w = math.cos(0.5 * yaw) if math.isfinite(yaw) else 1.0
        msg.poses.append(ps)
    return msg


def reference_message(start_ns: int, horizon: float = 20.0) -> Path:
    """Experiment 1's Lissajous as a Path whose time 0 is ``start_ns``."""
    return reference_path_msg(REFERENCE, start_ns, horizon, 0.02, 'map')


@functools.lru_cache(maxsize=1)
def _big_field() -> np.ndarray:
    return obstacle_field(REFERENCE, BIG_ROWS - 1, 60.0, keep=np.array([OBSTACLE]))


def big_field() -> np.ndarray:
    """Return experiment 1's obstacle and BIG_ROWS - 1 small ones round its path (A1, A3)."""
    return _big_field().copy()


def obstacles_message(spec: Union[ObstaclesInput, BigObstacles]) -> Float64MultiArray:
    """Build the obstacles array of a spec, layout and data_offset as given."""
    if isinstance(spec, BigObstacles):
        table = big_field()
        if spec.kind == 'length':
            msg = obstacles_msg(table)
            msg.layout.dim = []
            msg.data = msg.data.tolist() + [0.5]
            return msg
        if spec.kind != 'a3':
            column, value = {'nan': (1, math.nan), 'r<=0': (2, 0.0),
                             'R<=r': (3, table[-1, 2])}[spec.kind]
            table[-1, column] = value
        return obstacles_msg(table)
    msg = Float64MultiArray(data=[float(v) for v in spec.values])
    msg.layout.dim = [MultiArrayDimension(label=label, size=size, stride=stride)
                      for label, size, stride in spec.dims]
    msg.layout.data_offset = spec.data_offset
    return msg


# -- the live node --------------------------------------------------------------------------
class ControllerFuzzer:
    """A ControllerNode (trigger 'pose', wall clock) fed fuzz inputs; checks its commands."""

    def __init__(self, context: Context, quiet: bool = False) -> None:
        namespace = next_namespace('fuzz')
        self.executor = SingleThreadedExecutor(context=context)
        self.helper = rclpy.create_node('fuzzer', namespace=namespace, context=context)
        self.node = ControllerNode(context=context, namespace=namespace, parameter_overrides=[
            Parameter('trigger', value='pose'), Parameter('use_sim_time', value=False)])
        for node in (self.helper, self.node):
            self.executor.add_node(node)
        if quiet:
            self.node.get_logger().set_level(LoggingSeverity.FATAL)
        self.commands = 0        # wheel_velocities messages received
        self.expected = 0        # poses answered so far (one command each)
        self.guarded = 0         # commands the node's last guard had to change
        self.tried = 0           # inputs handled
        self.bad: List[str] = []
        self.nonzero = 0         # commands that were not exact zeros
        self.last: Tuple[float, ...] = ()
        self.helper.create_subscription(Float64MultiArray, 'wheel_velocities', self._on_wheels,
                                        EVERY_MESSAGE)
        self.pose_pub = self.helper.create_publisher(PoseStamped, 'pose', qos.RELIABLE)
        self.ref_pub = self.helper.create_publisher(Path, 'reference', qos.LATCHED)
        self.obs_pub = self.helper.create_publisher(Float64MultiArray, 'obstacles',
                                                    qos.LATCHED)
        self._spin_until(lambda: all(p.get_subscription_count() for p in (
            self.pose_pub, self.ref_pub, self.obs_pub)), 'the node matching')

    def close(self) -> None:
        """Destroy the nodes (the context stays the caller's)."""
        for node in (self.node, self.helper):
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()

    # -- checks -----------------------------------------------------------------------------
    def _on_wheels(self, msg: Float64MultiArray) -> None:
        self.commands += 1
        limit = self.node.params.value.omega_wheel_max
        data = list(msg.data)
        self.last = tuple(data)
        if len(data) != 2 or not all(math.isfinite(v) for v in data):
            self.bad.append(f'command {data!r}: not 2 finite values')
        elif max(abs(v) for v in data) > limit:
            self.bad.append(f'command {data!r} above omega_wheel_max {limit!r}')
        elif data != [0.0, 0.0]:
            self.nonzero += 1

    def _spin_until(self, done: Callable[[], bool], what: str) -> bool:
        """Spin until done(); an exception out of a callback or a timeout is bad."""
        deadline = time.monotonic() + ANSWER_TIMEOUT
        while not done():
            if time.monotonic() > deadline:
                self.bad.append(f'timed out waiting for {what}')
                return False
            try:
                self.executor.spin_once(timeout_sec=0.01)
            except Exception as err:  # noqa: BLE001 - any escape is a finding
                where = traceback.extract_tb(err.__traceback__)[-1]
                self.bad.append(f'{type(err).__name__} out of a callback ({where.filename}:'
                                f'{where.lineno} in {where.name}): {err}')
                return False
        return True

    def _handled(self, topic: str) -> int:
        """Count the inputs refused, applied or skipped as equal to the one in force."""
        node = self.node
        return node.refused[topic] + node.inputs.applied[topic] + node.inputs.unchanged[topic]

    # -- inputs -----------------------------------------------------------------------------
    def now_ns(self) -> int:
        """Return the node's clock [ns]."""
        return self.node.get_clock().now().nanoseconds

    def send(self, item: FuzzInput) -> None:
        """Apply one input and wait until the node handled it."""
        self.tried += 1
        if isinstance(item, PoseInput):
            self.publish_pose(pose_message(item, self.now_ns()))
        elif isinstance(item, PathInput):
            self.publish_latched(self.ref_pub, 'reference', path_message(item, self.now_ns()))
        elif isinstance(item, (ObstaclesInput, BigObstacles)):
            self.publish_latched(self.obs_pub, 'obstacles', obstacles_message(item))
        else:
            self.set_parameter(item.name, item.value)
        guarded = self.node.outputs.guard_interventions
        if guarded > self.guarded:   # the last guard must never be what keeps it clean
            self.bad.append(f'the last guard before publishing intervened {guarded - self.guarded}'
                            f' time(s) after {item!r}')
            self.guarded = guarded
        answers = self._answers()
        if answers > self.expected:
            self.bad.append(f'{answers - self.expected} commands without a pose')
            self.expected = answers

    def run(self, items: Sequence[FuzzInput]) -> List[str]:
        """Apply the inputs in order; the new findings."""
        first = len(self.bad)
        for item in items:
            self.send(item)
        return self.bad[first:]

    def publish_pose(self, msg: PoseStamped) -> None:
        """Publish a pose and wait for its one command."""
        self.expected += 1
        self.pose_pub.publish(msg)
        if not self._spin_until(lambda: self._answers() >= self.expected
                                and self.commands >= self.node.steps, 'the answer to a pose'):
            self.expected = self._answers()

    def _answers(self) -> int:
        """Return the commands the node sent in answer to poses (not its stale watchdog)."""
        return self.node.steps - self.node.stats.watchdog_steps

    def publish_latched(self, publisher: Any, topic: str, msg: Any) -> None:
        """Publish a reference or obstacle list and wait until it was applied or refused."""
        before = self._handled(topic)
        publisher.publish(msg)
        self._spin_until(lambda: self._handled(topic) > before, f'the node to handle {topic}')

    def set_parameter(self, name: str, value: Any) -> None:
        """node.set_parameters; it must not raise, and a refusal must change nothing."""
        old = self.node.get_parameter(name).value
        old_set = (self.node.params.value, self.node.node_params.value)
        try:
            result = self.node.set_parameters([Parameter(name, value=value)])[0]
        except Exception as err:  # noqa: BLE001
            self.bad.append(f'set_parameters({name}={value!r}) raised {err!r}')
            return
        if not result.successful:
            now = (self.node.params.value, self.node.node_params.value)
            if not result.reason or now != old_set or self.node.get_parameter(
                    name).value != old:
                self.bad.append(f'refused {name}={value!r} changed the node or gave no '
                                'reason')

    # -- known-good state -----------------------------------------------------------------------
    def restore(self) -> None:
        """Experiment 1's obstacle, its reference from now, default parameters."""
        self.publish_latched(self.obs_pub, 'obstacles', obstacles_msg(np.array([OBSTACLE])))
        self.publish_latched(self.ref_pub, 'reference', reference_message(self.now_ns()))
        for name, value in vars(ControllerParams()).items():
            if self.node.get_parameter(name).value != value:
                self.set_parameter(name, value)

    def alive(self) -> Tuple[float, float]:
        """Return the command sent for a fresh valid pose near experiment 1's start (NaN: none).

        A busy machine can hand the pose to the node later than its pose timeout (three
        pose periods by default); the node rightly answers that stale pose with zeros.
        Only an answer that came within the timeout counts: otherwise a new pose is sent,
        for up to ANSWER_TIMEOUT seconds.
        """
        deadline = time.monotonic() + ANSWER_TIMEOUT
        while True:
            n, stamp = self.commands, self.now_ns()
            self.publish_pose(pose_msg(stamp, 0.0, 0.1, 0.0, 'map'))
            if self.commands <= n:
                return (math.nan, math.nan)
            age = (self.now_ns() - stamp) * 1e-9  # at least the pose's age when it was used
            if (self.last != (0.0, 0.0) or age <= effective_pose_timeout(self.node.params.value)
                    or time.monotonic() > deadline):
                return self.last


def fuzz(n_inputs: int, seed_value: int = 0, batch: int = 10,
         domain_id: Optional[int] = None) -> Tuple[int, List[str]]:
    """Run about n_inputs random inputs (batches of ``batch``) through a fresh node.

    Returns (inputs tried, findings). The node ends in a known-good state and must
    answer a valid pose with a non-zero command, or that is a finding too.
    """
    context = Context()
    rclpy.init(context=context, domain_id=next_domain_id() if domain_id is None else domain_id)
    fuzzer = ControllerFuzzer(context, quiet=True)
    try:
        fuzzer.restore()

        @seed(seed_value)
        @settings(max_examples=max(1, math.ceil(n_inputs / batch)), deadline=None,
                  database=None, phases=[Phase.generate], suppress_health_check=list(
                      HealthCheck))
        @given(st.lists(fuzz_inputs(), min_size=batch, max_size=batch))
        def one_batch(items: List[FuzzInput]) -> None:
            fuzzer.run(items)

        one_batch()
        fuzzer.restore()
        command = fuzzer.alive()
        if not (all(math.isfinite(v) for v in command) and command != (0.0, 0.0)):
            fuzzer.bad.append(f'a valid pose after fuzzing got {command!r}')
        return fuzzer.tried, list(fuzzer.bad)
    finally:
        fuzzer.close()
        rclpy.try_shutdown(context=context)


def main() -> None:
    """``python -m benchmarks.fuzz --inputs N --seed S --out FILE``: fuzz, write JSON."""
    import argparse
    import json

    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument('--inputs', type=int, default=10_000)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--out', required=True)
    args = parser.parse_args()
    t0 = time.perf_counter()
    tried, bad = fuzz(args.inputs, args.seed)
    report = {'fuzz_inputs': tried, 'fuzz_bad_outputs': len(bad), 'fuzz_findings': bad[:20],
              'fuzz_seed': args.seed, 'fuzz_wall_s': round(time.perf_counter() - t0, 1)}
    pathlib.Path(args.out).write_text(json.dumps(report, indent=2) + '\n')


if __name__ == '__main__':
    main()
