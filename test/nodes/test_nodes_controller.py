"""The controller node: topics, safety contracts, bad input, parameters, QoS, shutdown."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from types import SimpleNamespace

from controller_rig import lissajous_path, OBSTACLE, Rig, SEC, stopped
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from nodes_harness import HANG
import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSPolicyKind
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from vfo_avoid_ros.config.nodes import REALTIME_PRIORITY
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.config.schema import replace
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.state_row import FIELD_INDEX, STATE_FIELDS
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.conversion.messages import (
    obstacles_msg,
    path_msg,
    pose_from_msg,
    pose_msg,
    reference_from_msg,
    state_from_msg,
    state_labels,
    time_msg,
)
from vfo_avoid_ros.nodes import after_step, qos
from vfo_avoid_ros.nodes.controller import ControllerNode
from visualization_msgs.msg import Marker, MarkerArray


# -- the control law on topics ------------------------------------------------------------
def test_no_reference_gives_exact_zeros(h):
    rig = Rig(h)
    cmd, row = rig.step(rig.now_ns(), 0.1, 0.2, 0.3)
    assert cmd == (0.0, 0.0)
    assert stopped(row)


def test_no_obstacle_list_gives_exact_zeros_until_one_arrives(h):
    """Never drive blind: a reference alone does not move the robot; an empty list does."""
    rig = Rig(h)
    start = rig.now_ns()
    rig.ref_pub.publish(lissajous_path(start))
    h.spin_until(lambda: rig.node.inputs.reference is not None, what='the reference')
    cmd, row = rig.step(rig.now_ns(), 0.1, 0.2, 0.3)
    assert cmd == (0.0, 0.0) and stopped(row)
    assert rig.node.status()['stop_reason'] == StopReason.NO_OBSTACLES.text
    assert StopReason.NO_OBSTACLES.text == 'no obstacle list yet'   # the string it replaced
    rig.obs_pub.publish(obstacles_msg(np.zeros((0, 4))))
    h.spin_until(lambda: rig.node.inputs.obstacles_received, what='the empty obstacle list')
    cmd, row = rig.step(rig.now_ns(), 0.1, 0.2, 0.3)
    assert cmd != (0.0, 0.0) and not stopped(row)


def test_rows_match_the_core_controller_step_for_step(h):
    rig = Rig(h)
    start = rig.now_ns()
    path = rig.setup(start)
    core = VfoController(ControllerParams())
    core.set_reference(*reference_from_msg(path))
    core.set_obstacles(np.array([OBSTACLE]))
    limit = ControllerParams().omega_wheel_max
    for k in range(8):
        # stamped when sent: the set-up (prepared by the input worker) may have taken a
        # while on a busy machine, a pose stamped from `start` could be stale already
        stamp = rig.now_ns()
        msg = pose_msg(stamp, 0.68 - 0.01 * k, -0.55 + 0.01 * k, 2.2, 'map')
        cmd, row = rig.send(msg)
        expected = core.step(*pose_from_msg(msg))
        np.testing.assert_array_equal(row, expected.row)
        assert cmd == (expected.omega_R, expected.omega_L)
        assert max(abs(v) for v in cmd) <= limit
        assert row[0] == pytest.approx(stamp * 1e-9)  # t is the stamp
    assert any(v != 0.0 for v in cmd)
    assert state_labels(rig.states[-1]) == STATE_FIELDS


def test_stale_pose_gives_zeros_then_control_resumes(h):
    rig = Rig(h, use_sim_time=True)
    clock = h.publisher(Clock, '/clock')
    clock.publish(Clock(clock=time_msg(100 * SEC)))
    h.spin_until(lambda: rig.now_ns() == 100 * SEC, what='sim time 100 s')
    rig.setup(99 * SEC)
    cmd, row = rig.step(99 * SEC, 0.0, 0.1, 0.0)  # 1 s old > pose_timeout 0.5 s
    assert cmd == (0.0, 0.0) and stopped(row)
    assert rig.node.outputs.last.reason is StopReason.STALE_POSE
    cmd, row = rig.step(101 * SEC, 0.0, 0.1, 0.0)  # 1 s ahead of the clock
    assert cmd == (0.0, 0.0) and stopped(row)
    assert rig.node.outputs.last.reason is StopReason.FUTURE_POSE
    cmd, row = rig.step(100 * SEC - SEC // 10, 0.0, 0.1, 0.0)  # fresh again
    assert cmd != (0.0, 0.0) and not stopped(row)
    assert rig.node.outputs.last.reason is None
    assert rig.node.status()['stop_reason'] == ''


@pytest.mark.parametrize('field, value', [('x', math.nan), ('y', math.inf),
                                          ('qz', math.nan), ('qw', 0.0)])
def test_non_finite_or_invalid_pose_is_refused(h, field, value):
    """Zeros answer a bad pose, and the law never sees it: its next step is unchanged."""
    rig = Rig(h)
    path = rig.setup(rig.now_ns())
    core = VfoController(ControllerParams())   # fed the good poses only
    core.set_reference(*reference_from_msg(path))
    core.set_obstacles(np.array([OBSTACLE]))
    good = pose_msg(rig.now_ns(), 0.0, 0.1, 0.0, 'map')  # stamped when sent, as all here
    cmd, row = rig.send(good)
    np.testing.assert_array_equal(row, core.step(*pose_from_msg(good)).row)
    assert cmd != (0.0, 0.0)
    msg = pose_msg(rig.now_ns(), 0.0, 0.1, 0.0, 'map')
    if field in ('x', 'y'):
        setattr(msg.pose.position, field, value)
    else:
        setattr(msg.pose.orientation, field[1], value)
    cmd, row = rig.send(msg)
    assert cmd == (0.0, 0.0) and stopped(row)
    assert rig.node.refused['pose'] == 1
    after = pose_msg(rig.now_ns(), 0.02, 0.1, 0.5, 'map')
    _, row = rig.send(after)
    np.testing.assert_array_equal(row, core.step(*pose_from_msg(after)).row)


def test_inside_delta_gives_zeros_and_an_error(h, capfd):
    rig = Rig(h)
    start = rig.now_ns()
    rig.setup(start, obstacles=[0.0, 0.0, 0.1, 0.3])
    cmd, row = rig.step(rig.now_ns(), 0.05, 0.0, 0.0)
    assert cmd == (0.0, 0.0) and stopped(row)
    assert row[FIELD_INDEX['in_delta']] == 1.0
    assert rig.node.outputs.last.reason is StopReason.IN_DELTA
    err = capfd.readouterr().err
    assert 'ERROR' in err and 'Delta' in err


def test_timer_mode_publishes_zeros_without_pose_then_tracks(h):
    rig = Rig(h, trigger='timer', control_rate=100.0, pose_timeout=0.2)
    h.spin_until(lambda: len(rig.wheels) >= 3, what='timer commands')
    assert all(tuple(m.data) == (0.0, 0.0) for m in rig.wheels)
    rig.setup(rig.now_ns())

    def tracking() -> bool:  # fresh poses until one is used within its pose_timeout
        rig.pose_pub.publish(pose_msg(rig.now_ns(), 0.0, 0.1, 0.0, 'map'))
        return tuple(rig.wheels[-1].data) != (0.0, 0.0)

    h.spin_until(tracking, what='tracking')
    # no more poses: after pose_timeout the commands are zeros again
    h.spin_until(lambda: tuple(rig.wheels[-1].data) == (0.0, 0.0)
                 and stopped(state_from_msg(rig.states[-1])), what='stale stop')


def test_timer_trigger_takes_poses_at_its_tick_aged_from_their_reception(h):
    """'timer': a pose does not wake the executor (nodes.polled); the next tick takes it."""
    rig = Rig(h, trigger='timer', control_rate=100.0)
    rig.setup(rig.now_ns())
    timer = rig.node.control_timer.timer
    timer.cancel()
    seen = h.collect(PoseStamped, 'pose')
    h.spin_until(lambda: rig.pose_pub.get_subscription_count() >= 2, what='a second listener')
    rig.pose_pub.publish(pose_msg(rig.now_ns(), 0.0, 0.1, 0.0, 'map'))
    h.spin_until(lambda: bool(seen), what='the pose at the second listener')
    h.spin_for(0.2)
    intake = rig.node.intake
    assert intake.latest is None   # no callback took it
    resumed = time.monotonic()
    timer.reset()
    h.spin_until(lambda: intake.latest is not None, what='the tick taking the pose')
    assert intake.latest.arrived < resumed   # its age counts from when it came
    assert (intake.latest.x, intake.latest.y) == (0.0, 0.1)
    assert rig.node.status()['pose_rate_hz'] > 0.0   # counted for the diagnostics


def test_timer_commands_pass_their_phase_on_the_system_clock_only(h):
    """Each 'timer' command goes through command_phase; under use_sim_time none is held.

    nodes.command_phase holds it to its tick's phase or, computed later, sends it at once.
    """
    rig = Rig(h, trigger='timer', control_rate=100.0, command_phase=0.004)
    h.spin_until(lambda: len(rig.wheels) >= 5, what='timer commands')
    phase = rig.node.control_timer.command_phase
    assert phase.phase == 0.004 and phase.held + phase.overran >= 5
    assert phase.held + phase.overran <= rig.node.steps <= phase.held + phase.overran + 1
    rig.node.set_parameters([Parameter('command_phase', value=0.0)])
    before = phase.held + phase.overran
    h.spin_until(lambda: len(rig.wheels) >= 10, what='more timer commands')
    assert phase.held + phase.overran == before
    sim = Rig(h, trigger='timer', control_rate=100.0, use_sim_time=True)
    clock = h.publisher(Clock, '/clock')
    for k in range(1, 400):
        clock.publish(Clock(clock=time_msg(100 * SEC + k * SEC // 100)))
        h.spin_for(0.01)
        if sim.node.steps >= 5:
            break
    assert sim.node.steps >= 5
    sim_phase = sim.node.control_timer.command_phase
    assert sim_phase.held + sim_phase.overran == 0


def test_pose_watchdog_waits_one_pose_timeout_then_sends_zeros_at_control_rate(h):
    """'pose' trigger: no watchdog wake while poses come; zeros once one pose timeout passed."""
    rig = Rig(h, pose_timeout=0.3)
    rig.setup(rig.now_ns())
    control_ns = round(1e9 / rig.node.params.value.control_rate)
    cmd, _row = rig.step(rig.now_ns(), 0.0, 0.1, 0.0)
    intake, timer = rig.node.intake, rig.node.control_timer
    last_pose = intake.latest.arrived
    assert cmd != (0.0, 0.0)
    # armed at the pose timeout, not at one control period (which a late pose would hit)
    assert timer.period_ns == round(0.3e9)
    h.spin_until(lambda: rig.node.stats.watchdog_steps >= 3, what='the stale-pose watchdog')
    assert tuple(rig.wheels[-1].data) == (0.0, 0.0)
    assert stopped(state_from_msg(rig.states[-1]))
    assert timer.period_ns == control_ns      # zeros at control_rate
    assert intake.stale_since is not None
    assert intake.stale_since - last_pose >= 0.3            # never before the timeout
    rig.pose_pub.publish(pose_msg(rig.now_ns(), 0.0, 0.1, 0.0, 'map'))  # a pose re-arms it
    # (the step may wait for the command spacing after the last zero)
    h.spin_until(lambda: intake.stale_since is None and not rig.node.spacing.pending,
                 what='the answer to a fresh pose')
    assert timer.period_ns == round(0.3e9)


# -- refused inputs -------------------------------------------------------------------------
def _obstacles(values, dims=None) -> Float64MultiArray:
    msg = Float64MultiArray(data=[float(v) for v in values])
    if dims:
        msg.layout.dim = [MultiArrayDimension(label=n, size=s, stride=s) for n, s in dims]
    return msg


@pytest.mark.parametrize('msg', [
    _obstacles([0.5, 0.5, math.nan, 0.3]),
    _obstacles([0.5, 0.5, 0.1, 0.3, 0.2]),
    _obstacles([0.5, 0.5, 0.0, 0.3]),
    _obstacles([0.5, 0.5, -0.1, 0.3]),
    _obstacles([0.5, 0.5, 0.3, 0.3]),
    _obstacles([0.5, 0.5, 0.3, 0.2]),
    _obstacles([0.5, 0.5, 0.1, 0.3], dims=[('obstacles', 2), ('fields', 4)]),
], ids=['nan', 'length', 'r=0', 'r<0', 'R=r', 'R<r', 'layout'])
def test_bad_obstacles_are_refused(h, msg):
    rig = Rig(h)
    rig.setup(rig.now_ns())
    before = rig.node.controller.obstacles.as_array().copy()
    plain = h.publisher(Float64MultiArray, 'obstacles')  # like `ros2 topic pub`
    h.spin_until(lambda: h.matched(plain), what='volatile match')
    plain.publish(msg)
    h.spin_until(lambda: rig.node.refused['obstacles'] == 1, what='refusal')
    np.testing.assert_array_equal(rig.node.controller.obstacles.as_array(), before)
    assert rig.node.inputs.applied['obstacles'] == 1


def _path(stamps_ns) -> Path:
    k = len(stamps_ns)
    return path_msg(stamps_ns, np.linspace(0, 1, k), np.zeros(k), np.zeros(k), 'map')


@pytest.mark.parametrize('make', [
    lambda s: Path(),
    lambda s: _path([s]),
    lambda s: _path([s, s + SEC, s + SEC, s + 2 * SEC]),
    lambda s: _path([s, s + 2 * SEC, s + SEC]),
    lambda s: _nan_path(s),
], ids=['empty', 'one-pose', 'equal-stamps', 'decreasing', 'nan'])
def test_bad_paths_are_refused(h, make):
    rig = Rig(h, path_timing='stamps')   # 'auto' times equal or decreasing stamps instead
    start = rig.now_ns()
    rig.setup(start)
    reference = rig.node.inputs.reference
    rig.ref_pub.publish(make(start))
    h.spin_until(lambda: rig.node.refused['reference'] == 1, what='refusal')
    assert rig.node.inputs.reference is reference
    assert rig.node.inputs.applied['reference'] == 1


def _nan_path(s: int) -> Path:
    msg = _path([s, s + SEC, s + 2 * SEC])
    msg.poses[1].pose.position.y = math.nan
    return msg


# -- parameters -----------------------------------------------------------------------------
def test_parameters_are_declared_from_the_dataclass(h):
    rig = Rig(h)
    names = set(rig.node.list_parameters([], 0).names)
    assert set(ControllerParams.__dataclass_fields__) <= names
    assert {'frame_id', 'trigger'} <= names
    d = rig.node.describe_parameter('k1')
    assert d.type == ParameterType.PARAMETER_DOUBLE and '[1/s]' in d.description
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == \
        (1e-6, 1e3)
    assert 'one of: none, jump, resume' in \
        rig.node.describe_parameter('freeze_mode').additional_constraints
    assert rig.node.describe_parameter('trigger').read_only
    assert f'qos_overrides.{h.namespace}/pose.subscription.reliability' in names
    assert f'qos_overrides.{h.namespace}/reference.subscription.durability' in names


def test_k1_set_through_the_parameter_service(h):
    rig = Rig(h)
    start = rig.now_ns()
    path = rig.setup(start)
    client = AsyncParameterClient(h.node, f'{h.namespace}/vfo_controller')
    assert client.wait_for_services(timeout_sec=HANG)

    def set_param(name, value):
        fut = client.set_parameters([Parameter(name, value=value)])
        h.executor.spin_until_future_complete(fut, timeout_sec=HANG)
        return fut.result().results[0]

    refused = set_param('k1', -1.0)
    assert not refused.successful and 'k1' in refused.reason
    refused = set_param('k1', -1)  # an integer passes the descriptor, not the check
    assert not refused.successful and 'k1' in refused.reason
    assert rig.node.get_parameter('k1').value == 2.0
    assert rig.node.controller.params.k1 == 2.0
    assert not set_param('trigger', 'timer').successful  # read-only
    assert not set_param('freeze_mode', 'sometimes').successful
    accepted = set_param('k1', 3)  # `ros2 param set ... k1 3` sends an integer
    assert accepted.successful
    assert rig.node.controller.params.k1 == 3.0
    # the next step uses k1 = 3: the same as a fresh core controller with k1 = 3
    core = VfoController(replace(ControllerParams(), k1=3.0))
    core.set_reference(*reference_from_msg(path))
    core.set_obstacles(np.array([OBSTACLE]))
    msg = pose_msg(rig.now_ns(), 0.0, 0.1, 1.0, 'map')  # after the service calls: fresh
    _, row = rig.send(msg)
    np.testing.assert_array_equal(row, core.step(*pose_from_msg(msg)).row)
    base = VfoController(ControllerParams())
    base.set_reference(*reference_from_msg(path))
    base.set_obstacles(np.array([OBSTACLE]))
    assert base.step(*pose_from_msg(msg)).row[FIELD_INDEX['u1']] != row[FIELD_INDEX['u1']]


def test_realtime_priority_is_a_read_only_integer_in_0_to_99(h):
    d = Rig(h).node.describe_parameter('realtime_priority')
    assert d.type == ParameterType.PARAMETER_INTEGER and d.read_only
    assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == (0, 99)


def test_a_refused_realtime_priority_is_reported_and_changes_nothing(h, monkeypatch):
    from vfo_avoid_ros.nodes import runtime

    calls = []

    def refuse(*args):
        calls.append(args)
        raise PermissionError(1, 'Operation not permitted')

    monkeypatch.setattr(runtime.os, 'sched_setscheduler', refuse)
    assert runtime.realtime_priority(0) is None and not calls   # 0: not even asked
    assert 'not permitted' in runtime.realtime_priority(50)
    assert calls[0][0] == 0 and calls[0][1] & os.SCHED_FIFO == os.SCHED_FIFO
    assert calls[0][1] & os.SCHED_RESET_ON_FORK and calls[0][2].sched_priority == 50
    assert Rig(h).node.take_realtime_priority() is False   # the default asks: refused
    assert Rig(h, realtime_priority=0).node.take_realtime_priority() is False
    assert len(calls) == 2


@pytest.mark.parametrize('name, value', [('k1', -2), ('k1', -2.0), ('k1', 'fast'),
                                         ('trigger', 'sometimes'), ('pose_timeout', -1.0)])
def test_invalid_start_up_parameters_raise(ros_context, name, value):
    with pytest.raises(ValueError, match=name):
        ControllerNode(context=ros_context, namespace='/bad',
                       parameter_overrides=[Parameter(name, value=value)])


def test_control_rate_change_retimes_the_loop(h):
    rig = Rig(h, trigger='timer')
    assert rig.node.control_timer.period_ns == round(1e9 / 45.0)
    assert rig.node.set_parameters([Parameter('control_rate', value=200.0)])[0].successful
    assert rig.node.control_timer.period_ns == 5_000_000
    assert rig.node.controller.params.control_rate == 200.0


def test_scene_issues_are_logged_once(h, capfd):
    rig = Rig(h)
    start = rig.now_ns()
    obstacle = [0.0, 0.306, 0.05, 0.07]  # on p_d(0) (A1), with a thin APF ring (margin)
    rig.setup(start, obstacles=obstacle)
    rig.obs_pub.publish(obstacles_msg(np.array([obstacle, [5.0, 5.0, 0.1, 0.9]])))
    h.spin_until(lambda: rig.node.inputs.applied['obstacles'] == 2, what='a new obstacle list')
    h.spin_until(lambda: rig.node.inputs.idle, what='its checks (they follow it)')
    err = capfd.readouterr().err
    assert err.count('scene check A1') == 1
    assert err.count('scene check margin') == 1


def test_a_republished_unchanged_list_is_not_prepared_again(h):
    """A perception node republishing the same list every frame costs a byte compare."""
    rig = Rig(h)
    table = np.array([OBSTACLE, [5.0, 5.0, 0.1, 0.3]])
    rig.setup(rig.now_ns(), obstacles=table)
    inputs = rig.node.inputs
    h.spin_until(lambda: inputs.idle, what='the checks of the list')
    prepared = inputs.intake.worker.prepared, inputs.worker.prepared
    for k in range(3):
        rig.obs_pub.publish(obstacles_msg(table))
        h.spin_until(lambda n=k + 1: inputs.unchanged['obstacles'] == n, what='the republished')
    assert (inputs.intake.worker.prepared, inputs.worker.prepared) == prepared
    assert inputs.applied['obstacles'] == 1
    moved = table + [[0.0, 0.0, 0.0, 0.0], [0.1, 0.0, 0.0, 0.0]]
    rig.obs_pub.publish(obstacles_msg(moved))           # one row moved: prepared, applied
    h.spin_until(lambda: inputs.applied['obstacles'] == 2, what='the moved list')
    np.testing.assert_array_equal(rig.node.controller.obstacles.as_array(), moved)


# -- QoS ------------------------------------------------------------------------------------
def test_transient_local_subscription_refuses_a_volatile_publisher(h):
    events = []
    h.node.create_subscription(
        Float64MultiArray, 'qos_probe', lambda _m: None, qos.LATCHED,
        event_callbacks=SubscriptionEventCallbacks(incompatible_qos=events.append))
    h.publisher(Float64MultiArray, 'qos_probe', qos.RELIABLE)
    h.spin_until(lambda: events, what='the incompatible-QoS event')
    assert events[-1].total_count >= 1
    assert events[-1].last_policy_kind == QoSPolicyKind.DURABILITY


def test_late_controller_gets_latched_inputs_once(h):
    ref_pub = h.publisher(Path, 'reference', qos.LATCHED)
    obs_pub = h.publisher(Float64MultiArray, 'obstacles', qos.LATCHED)
    markers = h.collect(MarkerArray, 'obstacle_markers', qos.LATCHED)
    start = h.node.get_clock().now().nanoseconds
    ref_pub.publish(lissajous_path(start))
    obs_pub.publish(obstacles_msg(np.array([OBSTACLE])))
    node = h.add(ControllerNode, trigger='pose')
    h.spin_until(lambda: node.ready and markers, what='latched inputs')
    # a new latched message reaches both subscriptions; it is applied once
    ref_pub.publish(lissajous_path(start + SEC))
    h.spin_until(lambda: node.inputs.applied['reference'] == 2, what='second reference')
    h.spin_for(0.2)
    assert node.inputs.applied['reference'] == 2
    assert node.controller.schedule.start_time == pytest.approx((start + SEC) * 1e-9)
    kinds = [(m.ns, m.action) for m in markers[-1].markers]
    assert kinds == [('', Marker.DELETEALL), ('obstacle_r', Marker.ADD),
                     ('obstacle_R', Marker.ADD)]


def test_markers_wait_for_a_listener_then_reach_it(h):
    """Markers are built only when someone listens; a late listener still gets them."""
    rig = Rig(h)
    rig.setup(rig.now_ns())
    h.spin_for(0.3)
    assert rig.node.inputs.markers.wanted                    # nobody listened yet
    markers = h.collect(MarkerArray, 'obstacle_markers', qos.LATCHED)
    h.spin_until(lambda: markers, what='markers for the late listener')
    assert [m.ns for m in markers[-1].markers] == ['', 'obstacle_r', 'obstacle_R']


def test_markers_rate_holds_markers_back_then_draws_the_newest_list(h):
    """At most markers_rate markers a second; held back ones are the newest list's."""
    rig = Rig(h, markers_rate=0.01)   # one per 100 s
    markers = h.collect(MarkerArray, 'obstacle_markers', qos.LATCHED)
    rig.setup(rig.now_ns())
    h.spin_until(lambda: markers, what='the first markers (none before them: at once)')
    for k, x in enumerate((5.0, 6.0)):
        rig.obs_pub.publish(obstacles_msg(np.array([OBSTACLE, [x, 5.0, 0.05, 0.3]])))
        h.spin_until(lambda k=k: rig.node.inputs.applied['obstacles'] == 2 + k, what='a new list')
    h.spin_for(0.3)
    assert len(markers) == 1   # held back
    rig.node.set_parameters([Parameter('markers_rate', value=100.0)])
    h.spin_until(lambda: len(markers) == 2, what='the held back markers')
    points = [p.x for m in markers[-1].markers if m.ns == 'obstacle_r' for p in m.points]
    assert sorted(points) == [OBSTACLE[0], 6.0]


@pytest.mark.parametrize('in_slack', [False, True])
def test_inputs_and_markers_go_in_after_a_command_while_steps_run(h, monkeypatch, in_slack):
    """A prepared obstacle list and its markers go in after a command, by the executor.

    Late in a control period, in the callback of the next step, right after its command;
    within half a period of a step's end (``in_slack``), at once. Never by the input
    thread (the swap rebuilds the screening's short list, and rclpy holds the interpreter
    lock while DDS writes a large message). With no step running they go at once (the
    tests above). The steps' time (nodes.after_step) is faked: it stands still in the
    slack, or moves past the slack after each step.
    """
    now = [100.0]
    monkeypatch.setattr(after_step, 'time', SimpleNamespace(monotonic=lambda: now[0]))
    rig = Rig(h, control_rate=1.0)   # steps count as running for 1.5 s after the last
    markers = h.collect(MarkerArray, 'obstacle_markers', qos.LATCHED)
    rig.setup(rig.now_ns())
    h.spin_until(lambda: markers, what='the first markers')
    log = []

    def logged(name, real):
        def call(*args):
            log.append((name, threading.get_ident(), _inside('_control')))
            return real(*args)
        return call
    for name, publisher in (('wheels', rig.node.outputs.wheels_pub),
                            ('markers', rig.node.inputs.markers.publisher)):
        publisher.publish = logged(name, publisher.publish)
    controller = rig.node.controller
    controller.set_obstacles = logged('set_obstacles', controller.set_obstacles)

    def step() -> None:
        rig.step(rig.now_ns(), 0.0, 0.2, 0.0)
        if not in_slack:
            now[0] += 0.5 * (after_step.SLACK + after_step.STEP_WAIT)   # 0.75 s

    step()
    rig.obs_pub.publish(obstacles_msg(np.array([OBSTACLE, [5.0, 5.0, 0.05, 0.3]])))
    n = len(markers)
    for _ in range(2000):
        if len(markers) > n:
            break
        step()
    assert len(markers) > n and len(controller.obstacles) == 2
    assert sum(len(m.points) for m in markers[-1].markers if m.ns == 'obstacle_r') == 2
    late = [k for k, (name, _, _) in enumerate(log) if name != 'wheels']
    assert len(late) >= 2, log
    if in_slack:   # as they were handed over, between two steps
        assert not any(log[k][2] for k in late), log
    else:          # each in the callback of a step, after its command
        assert all(log[k][2] for k in late), log
        assert all(log[k - 1][0] in ('wheels', 'set_obstacles') for k in late), log
    assert {thread for _, thread, _ in log} == {threading.get_ident()}   # the executor's


def _inside(function: str) -> bool:
    """Tell whether a call of ``function`` is on the calling thread's stack."""
    frame = sys._getframe(1)
    while frame is not None:
        if frame.f_code.co_name == function:
            return True
        frame = frame.f_back
    return False


def test_volatile_publishers_are_accepted(h):
    node = h.add(ControllerNode, trigger='pose')
    ref_pub = h.publisher(Path, 'reference')
    obs_pub = h.publisher(Float64MultiArray, 'obstacles')
    h.spin_until(lambda: h.matched(ref_pub) and h.matched(obs_pub), what='matching')
    ref_pub.publish(lissajous_path(h.node.get_clock().now().nanoseconds))
    obs_pub.publish(Float64MultiArray(data=OBSTACLE))  # no layout, as typed by hand
    h.spin_until(lambda: node.ready, what='volatile inputs')
    assert node.inputs.applied == {'reference': 1, 'obstacles': 1}


# -- shutdown -------------------------------------------------------------------------------
def _scheduling_policies(pid: int) -> dict:
    """Return {thread id: (name, SCHED_* policy)} of a process (proc(5): stat 2 and 41)."""
    out = {}
    for task in os.listdir(f'/proc/{pid}/task'):
        with open(f'/proc/{pid}/task/{task}/stat') as f:
            head, tail = f.read().rsplit(')', 1)
        out[int(task)] = (head.split('(', 1)[1], int(tail.split()[38]))
    return out


@pytest.mark.parametrize('sig, priority', [(signal.SIGINT, 0), (signal.SIGTERM, 1),
                                           (signal.SIGINT, None)],
                         ids=['SIGINT, realtime_priority 0', 'SIGTERM, realtime_priority 1',
                              'SIGINT, realtime_priority default'])
def test_signal_publishes_a_last_zero_command(h, sig, priority):
    """Also: realtime_priority puts the spinning, input and DDS threads under SCHED_FIFO.

    None: the parameter is not given, the executable asks for its default.
    """
    ref_pub = h.publisher(Path, 'reference', qos.LATCHED)
    obs_pub = h.publisher(Float64MultiArray, 'obstacles', qos.LATCHED)
    pose_pub = h.publisher(PoseStamped, 'pose')
    wheels = h.collect(Float64MultiArray, 'wheel_velocities')
    now = h.node.get_clock().now
    ref_pub.publish(lissajous_path(now().nanoseconds))
    obs_pub.publish(obstacles_msg(np.array([OBSTACLE])))
    env = dict(os.environ, ROS_DOMAIN_ID=str(h.context.get_domain_id()))
    proc = subprocess.Popen(
        [sys.executable, '-m', 'vfo_avoid_ros.nodes.controller', '--ros-args', '-r',
         f'__ns:={h.namespace}', '-p', 'control_rate:=100.0',
         *([] if priority is None else ['-p', f'realtime_priority:={priority}'])],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    policies = {}
    try:
        def moving() -> bool:
            pose_pub.publish(pose_msg(now().nanoseconds, 0.0, 0.1, 0.0, 'map'))
            return bool(wheels) and tuple(wheels[-1].data) != (0.0, 0.0)

        h.spin_until(moving, timeout=2 * HANG, what='non-zero commands from the process')
        if sys.platform.startswith('linux'):
            policies = _scheduling_policies(proc.pid)
        proc.send_signal(sig)

        def exited() -> bool:
            pose_pub.publish(pose_msg(now().nanoseconds, 0.0, 0.1, 0.0, 'map'))
            return proc.poll() is not None

        h.spin_until(exited, what='the process to exit')
        # what it sent is here (its last command waited for our acknowledgement)
        h.spin_until(lambda: tuple(wheels[-1].data) == (0.0, 0.0), what='the zero command')
        h.spin_for(0.3)  # nothing may follow it
    finally:
        if proc.poll() is None:
            proc.kill()
        stderr = proc.communicate(timeout=5)[1].decode()
    assert proc.returncode == 0, stderr
    assert tuple(wheels[-1].data) == (0.0, 0.0)
    if priority == 0:
        assert 'SCHED_FIFO' not in stderr and {p for _, p in policies.values()} <= {0}
        return
    asked = REALTIME_PRIORITY if priority is None else priority
    if f'control steps under SCHED_FIFO, priority {asked}' in stderr:
        fifo = {tid for tid, (_, policy) in policies.items() if policy == os.SCHED_FIFO}
        dds = {tid for tid, (name, _) in policies.items() if name.startswith('dds.')}
        # the spinning thread, the input and obstacle threads (one level below; they take
        # the GIL), and every DDS thread (one level below; they deliver the poses)
        assert (proc.pid in fifo and len(fifo - dds) == 3 and dds and dds <= fifo
                ) if policies else True, policies
    else:   # no CAP_SYS_NICE here: refused with a warning, and the node runs on
        assert f'realtime_priority {asked} refused' in stderr, stderr


def test_scene_log_reports_errors_and_warnings_from_one_node(h):
    """An error and a warning in one report: rclpy allows one severity per call site."""
    from vfo_avoid_ros.control.scene import SceneIssue
    from vfo_avoid_ros.nodes.runtime import SceneLog

    log = SceneLog(h.node)
    issues = [SceneIssue('warning', 'a', 'one'), SceneIssue('error', 'b', 'two'),
              SceneIssue('warning', 'c', 'three')]
    assert log.report(issues) == issues
    assert log.report(issues) == []
    many = [SceneIssue('warning', 'd', f'new wording {k}') for k in range(2 * log.SEEN_LIMIT)]
    assert log.report(many) == many
    assert log.report(many[-1:]) == []           # remembered
    assert log.report(many[:1]) == many[:1]      # bounded: the oldest were forgotten
