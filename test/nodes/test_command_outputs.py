"""nodes.command_outputs: the last guard, the command and state publishers, the stop."""

from __future__ import annotations

import math

from geometry_msgs.msg import TwistStamped
import pytest
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.controller import ControlOutput
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.control.wheels import wheels_to_unicycle
from vfo_avoid_ros.conversion.messages import state_from_msg
from vfo_avoid_ros.nodes.command_outputs import CommandOutputs, limit_command

STAMP_NS = 42 * 10**9 + 7
ROW = tuple(float(k) for k in range(len(STATE_FIELDS)))


def test_limit_command_is_the_last_guard():
    assert limit_command(math.nan, 1.0, 10.0) == (0.0, 0.0)
    assert limit_command(1.0, -math.inf, 10.0) == (0.0, 0.0)
    assert limit_command(20.0, -10.0, 10.0) == (10.0, -5.0)
    assert limit_command(3.0, -4.0, 10.0) == (3.0, -4.0)


def _outputs(h, command_output: str) -> CommandOutputs:
    return CommandOutputs(h.node, command_output, lambda: STAMP_NS)


def test_guard_counts_each_command_it_had_to_change(h):
    outputs = _outputs(h, 'wheels')
    assert outputs.guard(ControlOutput(3.0, -4.0, ROW), 10.0) == (3.0, -4.0)
    assert outputs.guard(ControlOutput(math.nan, 1.0, ROW), 10.0) == (0.0, 0.0)
    assert outputs.guard(ControlOutput(20.0, -10.0, ROW), 10.0) == (10.0, -5.0)
    assert outputs.guard_interventions == 2


@pytest.mark.parametrize('command_output, wheels, twist', [
    ('wheels', True, False), ('twist', False, True), ('both', True, True)])
def test_send_publishes_the_chosen_commands_then_the_state_row(h, command_output, wheels,
                                                               twist):
    outputs = _outputs(h, command_output)
    got_wheels = h.collect(Float64MultiArray, 'wheel_velocities')
    got_twists = h.collect(TwistStamped, 'cmd_vel')
    got_states = h.collect(Float64MultiArray, 'controller_state')
    h.spin_until(lambda: h.matched(outputs.state_pub), what='the state listener')
    p = ControllerParams()
    out = ControlOutput(3.0, -4.0, ROW)
    outputs.send((3.0, -4.0), out, p, 'base_link')
    h.spin_until(lambda: got_states, what='the state row')
    h.spin_for(0.2)
    assert outputs.last is out
    assert state_from_msg(got_states[-1]) == ROW
    assert [tuple(m.data) for m in got_wheels] == ([(3.0, -4.0)] if wheels else [])
    assert len(got_twists) == int(twist)
    if twist:
        w, v = wheels_to_unicycle(3.0, -4.0, p.wheel_radius, p.wheel_base)
        t = got_twists[-1]
        assert (t.twist.linear.x, t.twist.angular.z) == (pytest.approx(v), pytest.approx(w))
        assert t.header.stamp.sec * 10**9 + t.header.stamp.nanosec == STAMP_NS
        assert t.header.frame_id == 'base_link'


def test_disabled_outputs_are_silent_and_stop_sends_zeros_when_enabled(h):
    outputs = _outputs(h, 'both')
    got_wheels = h.collect(Float64MultiArray, 'wheel_velocities')
    got_states = h.collect(Float64MultiArray, 'controller_state')
    got_twists = h.collect(TwistStamped, 'cmd_vel')
    h.spin_until(lambda: h.matched(outputs.wheels_pub) and h.matched(outputs.twist_pub),
                 what='the command listeners')
    outputs.enabled = False
    out = ControlOutput(1.0, 1.0, ROW)
    outputs.send((1.0, 1.0), out, ControllerParams(), 'base_link')
    outputs.stop('base_link')
    h.spin_for(0.3)
    assert got_wheels == [] and got_states == [] and got_twists == []
    assert outputs.last is out   # still what the step chose
    outputs.enabled = True
    outputs.stop('base_link')
    h.spin_until(lambda: got_wheels and got_twists, what='the zero commands')
    assert tuple(got_wheels[-1].data) == (0.0, 0.0)
    assert (got_twists[-1].twist.linear.x, got_twists[-1].twist.angular.z) == (0.0, 0.0)
