"""The managed controller (controller_lifecycle): every transition through its services."""

from __future__ import annotations

from action_msgs.msg import GoalStatus
from controller_rig import lissajous_path, OBSTACLE
from geometry_msgs.msg import PoseStamped
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import Path
import numpy as np
import psutil
import pytest
from rclpy.action import ActionClient
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.conversion.messages import obstacles_msg, path_msg, pose_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.follow_path import Ending
from vfo_avoid_ros.nodes.lifecycle import LifecycleControllerNode
from vfo_avoid_ros.nodes.timers import OneShots

#: the transition that shuts the node down from each primary state
SHUTDOWN = {'unconfigured': Transition.TRANSITION_UNCONFIGURED_SHUTDOWN,
            'inactive': Transition.TRANSITION_INACTIVE_SHUTDOWN,
            'active': Transition.TRANSITION_ACTIVE_SHUTDOWN}


class Managed:
    """A LifecycleControllerNode and real clients of its lifecycle services."""

    def __init__(self, h, **params) -> None:
        self.h = h
        params.setdefault('trigger', 'pose')
        params.setdefault('pose_timeout', 0.5)
        self.node = h.add(LifecycleControllerNode, **params)
        name = self.node.get_fully_qualified_name()
        self.change = h.node.create_client(ChangeState, f'{name}/change_state')
        self.get = h.node.create_client(GetState, f'{name}/get_state')
        for client in (self.change, self.get):
            h.spin_until(client.service_is_ready, what=f'{client.srv_name}')
        self.wheels = h.collect(Float64MultiArray, 'wheel_velocities')
        self.pose_pub = h.publisher(PoseStamped, 'pose')
        self.ref_pub = h.publisher(Path, 'reference', qos.LATCHED)
        self.obs_pub = h.publisher(Float64MultiArray, 'obstacles', qos.LATCHED)

    def call(self, client, request):
        future = client.call_async(request)
        self.h.spin_until(future.done, what=f'{client.srv_name} answer')
        return future.result()

    def state(self) -> str:
        return self.call(self.get, GetState.Request()).current_state.label

    def transition(self, transition_id: int) -> bool:
        request = ChangeState.Request(transition=Transition(id=transition_id))
        return self.call(self.change, request).success

    def now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def inputs(self) -> None:
        """Publish a Lissajous Path and the obstacle; wait until both are in force."""
        self.ref_pub.publish(lissajous_path(self.now_ns()))
        self.obs_pub.publish(obstacles_msg(np.array(OBSTACLE).reshape(-1, 4)))
        self.h.spin_until(lambda: self.node.ready, what='reference and obstacles')

    def poses(self, count: int) -> None:
        """Publish ``count`` poses on the Path's start, each given time to be answered."""
        for _ in range(count):
            self.pose_pub.publish(pose_msg(self.now_ns(), 0.0, 0.0, 0.0, 'map'))
            self.h.spin_for(0.05)

    def configured_to_active(self) -> None:
        assert self.transition(Transition.TRANSITION_CONFIGURE)
        assert self.transition(Transition.TRANSITION_ACTIVATE)
        self.h.spin_until(lambda: self.h.matched(self.pose_pub), what='pose subscription')


def topics_of(node) -> set:
    """Return the names of the node's publishers and subscriptions."""
    return {e.topic_name for e in (*node.publishers, *node.subscriptions)}


def test_commands_only_while_active_zeros_on_deactivate_then_silence(h):
    m = Managed(h)
    assert m.state() == 'unconfigured'
    assert not any(t.endswith('/wheel_velocities') for t in topics_of(m.node))

    assert m.transition(Transition.TRANSITION_CONFIGURE)
    assert m.state() == 'inactive'
    h.spin_until(lambda: h.matched(m.pose_pub), what='pose subscription')
    m.inputs()
    m.poses(5)
    assert m.wheels == []                       # configured, inactive: silent
    assert m.node.steps == 0                    # and no law ran

    assert m.transition(Transition.TRANSITION_ACTIVATE)
    assert m.state() == 'active'
    m.poses(5)
    h.spin_until(lambda: len(m.wheels) >= 5, what='commands while active')
    assert any(np.any(np.asarray(w.data) != 0.0) for w in m.wheels)

    sent = len(m.wheels)
    assert m.transition(Transition.TRANSITION_DEACTIVATE)
    assert m.state() == 'inactive'
    h.spin_until(lambda: len(m.wheels) > sent, what='the zero command of deactivate')
    assert len(m.wheels) == sent + 1
    assert list(m.wheels[-1].data) == [0.0, 0.0]
    m.poses(5)
    h.spin_for(0.3)                               # the watchdog's period passes too
    assert len(m.wheels) == sent + 1            # then silence

    assert m.transition(Transition.TRANSITION_ACTIVATE)   # and back
    m.poses(3)
    h.spin_until(lambda: len(m.wheels) > sent + 1, what='commands after re-activation')


def test_deactivate_aborts_the_followpath_goal_and_goals_are_rejected_while_inactive(h):
    """As Nav2's controller_server: an inactive controller follows no goal."""
    FollowPath = pytest.importorskip(
        'nav2_msgs.action', reason='nav2_msgs is not installed: no FollowPath server').FollowPath
    m = Managed(h)
    m.configured_to_active()
    m.obs_pub.publish(obstacles_msg(np.array([[5.0, 5.0, 0.05, 0.3]])))   # far away
    client = ActionClient(h.node, FollowPath, 'follow_path')
    h.spin_until(client.server_is_ready, what='the FollowPath server')
    feedback = []

    def send():
        path = path_msg([0] * 3, [0.0, 0.5, 1.0], [0.0] * 3, [0.0] * 3, 'map',
                        header_ns=m.now_ns())   # untimed: timed here, from now
        sent = client.send_goal_async(FollowPath.Goal(path=path),
                                      feedback_callback=feedback.append)
        h.spin_until(sent.done, what='the goal response')
        return sent.result()

    handle = send()
    assert handle.accepted
    h.spin_until(lambda: m.poses(1) or feedback, what='feedback: the goal is followed')
    assert m.transition(Transition.TRANSITION_DEACTIVATE)
    done = handle.get_result_async()
    h.spin_until(done.done, what='the result of the goal')
    assert done.result().status == GoalStatus.STATUS_ABORTED
    result = done.result().result
    assert result.error_code == FollowPath.Result.UNKNOWN
    assert 'deactivated' in result.error_msg
    assert m.node.inputs.reference is None   # its path withdrawn: no tracking on activate
    assert list(m.wheels[-1].data) == [0.0, 0.0]
    sent = len(m.wheels)
    m.poses(5)
    assert len(m.wheels) == sent             # silent

    assert not send().accepted                # inactive: rejected
    assert m.node.follow_path.finished == {Ending.DEACTIVATED: 1}

    assert m.transition(Transition.TRANSITION_ACTIVATE)
    assert send().accepted                    # active again: goals are followed


def test_cleanup_releases_topics_timers_and_the_input_process_and_configure_works_again(h):
    m = Managed(h)
    before = (topics_of(m.node), len(list(m.node.timers)), len(list(m.node.waitables)))
    m.configured_to_active()
    assert len(list(m.node.waitables)) > before[2]
    shots = m.node.shots
    m.inputs()
    pid = m.node.inputs.process_pid
    assert pid is not None and psutil.pid_exists(pid)
    assert m.transition(Transition.TRANSITION_DEACTIVATE)
    assert m.transition(Transition.TRANSITION_CLEANUP)
    assert m.state() == 'unconfigured'
    assert not psutil.pid_exists(pid)
    assert not m.node.inputs.worker._thread.is_alive()
    # topics, timers and waitables (the FollowPath action server where nav2_msgs is)
    assert (topics_of(m.node), len(list(m.node.timers)), len(list(m.node.waitables))) == before
    assert h.node.count_subscribers(f'{h.namespace}/pose') == 0

    m.configured_to_active()                   # the parameters stay declared, with values
    # configure made the one-shots anew: one shared timer again, the new one's
    assert m.node.shots is not shots and shots.timer not in m.node.timers
    assert [t for t in m.node.timers if isinstance(getattr(t.callback, '__self__', None),
                                                   OneShots)] == [m.node.shots.timer]
    m.inputs()
    m.poses(3)
    h.spin_until(lambda: len(m.wheels) >= 3, what='commands after a second configure')


@pytest.mark.parametrize('start', ['unconfigured', 'inactive', 'active'])
def test_shutdown_from_every_state(h, start):
    m = Managed(h)
    if start != 'unconfigured':
        assert m.transition(Transition.TRANSITION_CONFIGURE)
        m.inputs()
    if start == 'active':
        assert m.transition(Transition.TRANSITION_ACTIVATE)
    sent = len(m.wheels)
    assert m.state() == start
    assert m.transition(SHUTDOWN[start])
    assert m.state() == 'finalized'
    if start == 'active':
        h.spin_until(lambda: len(m.wheels) > sent, what='the zero command of shutdown')
        assert list(m.wheels[-1].data) == [0.0, 0.0]
    h.spin_for(0.2)
    assert len(m.wheels) == sent + (start == 'active')
    assert h.node.count_subscribers(f'{h.namespace}/pose') == 0


def test_an_invalid_parameter_fails_configure(h):
    m = Managed(h, k1=-1.0)
    assert not m.transition(Transition.TRANSITION_CONFIGURE)
    assert m.state() == 'unconfigured'
    assert m.node.configured is None


def test_autostart_configures_and_activates(h):
    m = Managed(h, autostart=True)
    assert m.state() == 'active'
    assert m.node.active
    h.spin_until(lambda: h.matched(m.pose_pub), what='pose subscription')
    m.inputs()
    m.poses(3)
    h.spin_until(lambda: len(m.wheels) >= 3, what='commands')


def test_get_state_ids_are_lifecycle_msgs_states(h):
    m = Managed(h)
    answer = m.call(m.get, GetState.Request()).current_state
    assert answer.id == State.PRIMARY_STATE_UNCONFIGURED
