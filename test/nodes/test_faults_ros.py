"""Faults injected through the emulator's parameters, in lockstep graphs of experiment 1.

Link and camera faults (60 ms delay, 10 % frame loss, 10 % dropped poses; pose noise and
latency): the robot never enters Delta and every command is finite and within
omega_wheel_max. A frozen camera (``pose_freeze``, from the start or switched on and
off mid-run): the controller keeps answering the repeated pose, with the law until the
pose is older than pose_timeout and with exact zeros after that, so the lockstep keeps
advancing on its answers; fresh poses bring the control back.

The checks do not depend on how the executor interleaves /clock and the poses: the
controller's clock may lag a frame or two behind the pose it answers, so the instants
that are compared carry a slack of SLACK seconds.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Dict, List, Sequence, Tuple

from geometry_msgs.msg import PoseStamped
from nodes_harness import EVERY_MESSAGE, NO_LOCKSTEP_TIMEOUT
import numpy as np
import pytest
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.experiment import obstacle_table
from vfo_avoid_ros.config.params import effective_pose_timeout
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.conversion.messages import stamp_ns
from vfo_avoid_ros.evaluation.metrics import delta_mask
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.graph import GraphResult, run_lockstep

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'experiment1.yaml'
EXPERIMENT = load_experiment(CONFIG)
LIMIT = EXPERIMENT.controller.omega_wheel_max
TIMEOUT = effective_pose_timeout(EXPERIMENT.controller)
FRAME = 1.0 / EXPERIMENT.drive.vision_rate
SLACK = 3 * FRAME
T, X, Y = FIELD_INDEX['t'], FIELD_INDEX['x'], FIELD_INDEX['y']
STOPPED, IN_DELTA = FIELD_INDEX['stopped'], FIELD_INDEX['in_delta']
COMMAND = [FIELD_INDEX['omega_R_cmd'], FIELD_INDEX['omega_L_cmd']]


class Watcher(Node):
    """Logs the poses and commands of a graph; can switch the emulator's pose_freeze.

    ``switches`` are (delay [s], value): the first is sent once /clock passed its delay
    and the emulator's parameter service is up, each next one that long after the
    previous was sent.
    """

    def __init__(self, context: Context, namespace: str,
                 switches: Sequence[Tuple[float, bool]] = ()) -> None:
        super().__init__('fault_watcher', context=context, namespace=namespace,
                         start_parameter_services=False)
        self.stamps: List[int] = []                      # pose stamps [ns] as received
        self.commands: List[Tuple[float, ...]] = []
        self.sent: List[Tuple[float, bool]] = []         # (clock [s], value) requested
        self.results: List[Any] = []
        self._switches = list(switches)
        self._last_sent = 0.0
        self._client = AsyncParameterClient(self, f'{namespace}/mtv3_emulator')
        self.create_subscription(PoseStamped, 'pose',
                                 lambda m: self.stamps.append(stamp_ns(m.header.stamp)),
                                 EVERY_MESSAGE)
        self.create_subscription(Float64MultiArray, 'wheel_velocities',
                                 lambda m: self.commands.append(tuple(m.data)),
                                 EVERY_MESSAGE)
        self.create_subscription(Clock, '/clock', self._on_clock, qos.CLOCK)

    def _on_clock(self, msg: Clock) -> None:
        now = stamp_ns(msg.clock) * 1e-9
        if (self._switches and now >= self._last_sent + self._switches[0][0]
                and self._client.services_are_ready()):
            _, value = self._switches.pop(0)
            self.results.append(self._client.set_parameters(
                [Parameter('pose_freeze', value=value)]))
            self.sent.append((now, value))
            self._last_sent = now


def run(context: Context, duration: float, emulator: Dict[str, Any],
        switches: Sequence[Tuple[float, bool]] = ()) -> Tuple[GraphResult, Watcher]:
    """run_lockstep of experiment 1 with these emulator parameters, and its watcher."""
    watchers: List[Watcher] = []

    def factory(context: Context, namespace: str) -> Watcher:
        watchers.append(Watcher(context, namespace, switches))
        return watchers[-1]

    # every test counts on no lockstep timeout: none that a busy machine could reach
    emulator = {'lockstep_timeout': NO_LOCKSTEP_TIMEOUT, **emulator}
    result = run_lockstep(CONFIG, duration, context=context, extra_nodes=[factory],
                          overrides={'mtv3_emulator': emulator})
    return result, watchers[0]


def assert_commands_bounded(result: GraphResult, watcher: Watcher) -> None:
    """Every published command: two finite values within the limit; rows alike."""
    assert len(watcher.commands) >= len(result.rows) > 0
    for command in watcher.commands:
        assert len(command) == 2 and all(math.isfinite(v) for v in command), command
        assert max(abs(v) for v in command) <= LIMIT, command
    assert np.all(np.abs(result.rows[:, COMMAND]) <= LIMIT)


def zero(rows: np.ndarray) -> np.ndarray:
    """Rows of exact-zero commands that say the robot is stopped."""
    return (rows[:, STOPPED] == 1.0) & np.all(rows[:, COMMAND] == 0.0, axis=1)


@pytest.mark.parametrize('faults', [
    {'transport_delay': 0.06, 'frame_loss': 0.1, 'pose_drop': 0.1, 'seed': 5},
    {'pose_noise_xy': 0.003, 'pose_noise_theta': 0.01, 'pose_latency': 0.03, 'seed': 6},
], ids=['delay60ms-loss10-drop10', 'noise3mm-latency30ms'])
def test_link_and_camera_faults_keep_the_robot_out_of_delta(ros_context, faults):
    duration = 12.0
    result, watcher = run(ros_context, duration, faults)
    rows = result.rows
    # on the ground truth at every drive step, not on the (noisy, dropped) measured poses
    truth = result.truth
    assert truth['drive_steps'] >= duration * EXPERIMENT.drive.drive_rate - 1
    assert truth['delta_steps'] == 0 and truth['min_clearance_m'] > 0.0
    assert not delta_mask(rows[:, X], rows[:, Y], obstacle_table(EXPERIMENT.scenario)).any()
    assert not rows[:, IN_DELTA].any()
    assert rows[:, FIELD_INDEX['in_gamma']].any()  # the avoidance was exercised
    assert_commands_bounded(result, watcher)
    print(f'{faults}: {len(rows)} steps, {result.frames_lost}/{result.frames_sent} frames '
          f'lost, peak |omega| {np.abs(rows[:, COMMAND]).max():.2f} rad/s')
    assert result.lockstep_timeouts == 0
    assert rows[-1, T] >= duration - FRAME
    if faults.get('frame_loss'):
        assert 0.05 * result.frames_sent < result.frames_lost < 0.15 * result.frames_sent
    if faults.get('pose_drop'):  # one pose per answered frame; about 10 % fewer frames
        assert 0.8 * duration / FRAME < len(rows) < 0.95 * duration / FRAME


def test_pose_frozen_from_the_start_gives_zeros_after_pose_timeout(ros_context):
    duration = 3.0
    result, watcher = run(ros_context, duration, {'pose_freeze': True})
    rows = result.rows
    assert set(watcher.stamps) == {0}  # one stale pose, republished
    running = rows[~zero(rows)]
    assert np.all(running[:, T] == 0.0)  # the law ran on the first pose only ...
    assert TIMEOUT - SLACK <= len(running) * FRAME <= TIMEOUT + SLACK  # ... for pose_timeout
    late = rows[rows[:, T] > TIMEOUT + SLACK]
    assert len(late) >= (duration - TIMEOUT - 2 * SLACK) / FRAME
    assert np.all(zero(late))
    assert_commands_bounded(result, watcher)
    zeros = sum(c == (0.0, 0.0) for c in watcher.commands)
    assert zeros >= len(rows) - len(running)
    assert result.lockstep_timeouts == 0  # the zero answers keep the lockstep going
    assert rows[-1, T] >= duration - FRAME


def test_pose_freeze_switched_on_and_off_mid_run(ros_context):
    duration = 14.0
    result, watcher = run(ros_context, duration, {}, switches=[(4.0, True), (4.0, False)])
    assert [value for _, value in watcher.sent] == [True, False]
    assert all(f.done() and f.result().results[0].successful for f in watcher.results)
    stamps = np.array(watcher.stamps) * 1e-9
    repeated = np.flatnonzero(np.diff(stamps) == 0.0)
    assert repeated.size, 'the camera never froze'
    frozen = stamps[repeated[0]]                      # the last fresh stamp
    fresh = stamps[stamps > frozen]
    assert fresh.size, 'the camera never came back'
    back = fresh[0]                                   # the first fresh stamp after it
    assert 4.0 - FRAME <= frozen and back - frozen >= 4.0 - SLACK and back < duration - 1.0
    rows = result.rows
    t = rows[:, T]
    # up to pose_timeout the law runs on the frozen pose, after it exact zeros only
    on_frozen = rows[(t == frozen) & ~zero(rows)]
    assert TIMEOUT - SLACK <= len(on_frozen) * FRAME <= TIMEOUT + SLACK + FRAME
    window = rows[(t > frozen + TIMEOUT + SLACK) & (t < back)]
    assert len(window) >= (back - frozen - TIMEOUT - 2 * SLACK) / FRAME
    assert np.all(zero(window))
    assert not zero(rows[t < frozen]).any()
    after = rows[t > back + SLACK]
    assert after.size and not zero(after).any()      # control is back with fresh poses
    print(f'frozen at {frozen:.3f} s (requested {watcher.sent[0][0]:.3f} s), back at '
          f'{back:.3f} s; {len(on_frozen)} steps on the frozen pose, {len(window)} zeros')
    assert_commands_bounded(result, watcher)
    assert sum(c == (0.0, 0.0) for c in watcher.commands) >= len(window)
    assert result.lockstep_timeouts == 0
    assert t[-1] >= duration - FRAME
