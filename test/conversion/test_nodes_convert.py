"""Message <-> numpy conversions of the nodes and the parameter helper (no ROS graph)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.params import ControllerParams, ScenarioParams
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.conversion.messages import (
    InvalidMessageError,
    obstacles_from_msg,
    obstacles_msg,
    path_from_msg,
    path_msg,
    pose_from_msg,
    pose_msg,
    reference_from_msg,
    state_from_msg,
    state_msg,
    wheels_from_msg,
    wheels_msg,
)
from vfo_avoid_ros.nodes.params import changes, descriptor, flatten_parameters, from_ros_value

SEC = 1_000_000_000


@pytest.mark.parametrize('theta', [0.0, 1.0, -2.5, math.pi, -math.pi + 1e-9])
def test_pose_round_trip(theta):
    stamp, x, y, yaw = pose_from_msg(pose_msg(1_700_000_000 * SEC + 7, 0.25, -1.5, theta, 'm'))
    assert stamp == pytest.approx(1_700_000_000.000000007, abs=1e-6)
    assert (x, y) == (0.25, -1.5)
    assert math.cos(yaw - theta) == pytest.approx(1.0, abs=1e-15)


def test_path_round_trip_keeps_integer_stamps_and_builds_the_reference():
    start = 1_700_000_000 * SEC
    t = np.linspace(0.0, 2.0, 101)
    stamps = [start + round(ti * SEC) for ti in t]
    x, y = 0.1 * t, np.zeros_like(t)
    msg = path_msg(stamps, x, y, np.full_like(t, math.pi), 'map')  # facing back: sigma -1
    got = path_from_msg(msg)
    assert list(got[0]) == stamps
    reference, t0 = reference_from_msg(msg)
    assert t0 == start * 1e-9 and reference.duration == pytest.approx(2.0, abs=1e-12)
    sample = reference.sample(1.0)
    assert sample.x == pytest.approx(0.1) and sample.sigma == -1.0
    assert math.cos(sample.theta - math.pi) == pytest.approx(1.0)


def test_obstacles_round_trip_with_labelled_layout():
    table = np.array([[0.48, -0.3, 0.1, 0.3], [1.0, 1.0, 0.2, 0.5]])
    msg = obstacles_msg(table)
    assert [(d.label, d.size, d.stride) for d in msg.layout.dim] == \
        [('obstacles', 2, 8), ('fields', 4, 4)]
    np.testing.assert_array_equal(obstacles_from_msg(msg), table)
    assert obstacles_from_msg(Float64MultiArray()).shape == (0, 4)


def test_data_offset_is_honoured():
    msg = Float64MultiArray(data=[9.0, 9.0, 0.0, 0.0, 0.1, 0.3])
    msg.layout.data_offset = 2
    np.testing.assert_array_equal(obstacles_from_msg(msg), [[0.0, 0.0, 0.1, 0.3]])


def test_refilled_messages_equal_new_ones():
    """The controller refills one message per output: each equals one built afresh."""
    wheels, state = wheels_msg(0.0, 0.0), None
    for k in range(3):
        row = tuple(float(i + k) for i in range(len(STATE_FIELDS)))
        refilled = wheels_msg(1.5 + k, -2.0, wheels)
        assert refilled is wheels and refilled == wheels_msg(1.5 + k, -2.0)
        assert wheels_from_msg(refilled) == (1.5 + k, -2.0)
        state = state_msg(row, state)
        assert state == state_msg(row) and state_from_msg(state) == row
    with pytest.raises(ValueError):
        state_msg(row[:-1], state)


def test_state_round_trip_follows_the_labels():
    row = tuple(float(i) for i in range(len(STATE_FIELDS)))
    msg = state_msg(row)
    assert state_from_msg(msg) == row
    # a reader that reorders the fields by the labels gets them right
    perm = list(reversed(range(len(STATE_FIELDS))))
    msg.layout.dim = [MultiArrayDimension(label=','.join(STATE_FIELDS[i] for i in perm),
                                          size=len(row), stride=len(row))]
    msg.data = [row[i] for i in perm]
    assert state_from_msg(msg) == row


@pytest.mark.parametrize('data', [[], [1.0], [1.0, 2.0, 3.0], [math.nan, 0.0]])
def test_bad_wheel_commands(data):
    with pytest.raises(InvalidMessageError):
        wheels_from_msg(Float64MultiArray(data=data))


def _field(cls, name):
    return next(f for f in dataclasses.fields(cls) if f.name == name)


def test_descriptors_follow_the_metadata():
    d = descriptor(_field(ControllerParams, 'omega_wheel_max'))
    assert d.floating_point_range[0].from_value == 1e-3 and '[rad/s]' in d.description
    d = descriptor(_field(DriveParams, 'seed'))
    assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == (0, 2**31)
    d = descriptor(_field(ScenarioParams, 'duration'))
    assert d.floating_point_range[0].to_value == math.inf
    assert descriptor(_field(DriveParams, 'drive_rate'), read_only=True).read_only


@pytest.mark.parametrize('cls, name, value, expected', [
    (ControllerParams, 'k1', 3, 3.0),
    (ScenarioParams, 'center', [1, 2], (1.0, 2.0)),
    (ScenarioParams, 'obstacles', [], ()),
    (ScenarioParams, 'duration', math.inf, math.inf),
    (ControllerParams, 'saddle_escape', False, False),
])
def test_ros_values_convert_to_field_values(cls, name, value, expected):
    assert from_ros_value(_field(cls, name), value) == expected


@pytest.mark.parametrize('cls, name, value', [
    (ControllerParams, 'k1', -1.0), (ControllerParams, 'k1', True),
    (ControllerParams, 'k1', math.nan), (ControllerParams, 'freeze_mode', 'later'),
    (ScenarioParams, 'center', [1.0]), (ScenarioParams, 'center', 'origin'),
    (DriveParams, 'seed', 1.5), (ControllerParams, 'saddle_escape', 1),
])
def test_bad_ros_values_are_refused(cls, name, value):
    with pytest.raises(ValueError, match=name):
        from_ros_value(_field(cls, name), value)


def test_nested_yaml_keys_become_dotted_parameter_names():
    values = {'k1': 2, 'qos_overrides': {'/pose': {'subscription': {'reliability': 'reliable'}}}}
    assert flatten_parameters(values) == {
        'k1': 2, 'qos_overrides./pose.subscription.reliability': 'reliable'}


def test_changes_name_each_field_that_differs_with_both_values():
    old = ControllerParams()
    new = dataclasses.replace(old, k1=old.k1 + 1.0, control_rate=20.0)
    assert changes(old, new) == [f'k1 {old.k1!r} -> {new.k1!r}',
                                 f'control_rate {old.control_rate!r} -> 20.0']
    assert changes(old, old) == []


def test_path_poses_are_checked_all_at_once_and_the_first_bad_one_is_named():
    from vfo_avoid_ros.control.angles import yaw_from_quaternion
    from vfo_avoid_ros.conversion.messages import checked_path_poses, PathArrays

    rng = np.random.default_rng(5)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    values = np.column_stack([rng.normal(size=(50, 3)), q])   # x y z, qx qy qz qw
    stamps = np.arange(50, dtype=np.int64) * SEC
    _, x, y, yaw = checked_path_poses(PathArrays(0, 'map', stamps, values))
    np.testing.assert_array_equal(x, values[:, 0])
    assert list(yaw) == [yaw_from_quaternion(w, a, b, c) for a, b, c, w in q.tolist()]
    for row, column, value, reason in ((7, 1, math.nan, 'position contains NaN or inf'),
                                       (3, 6, math.inf, 'orientation contains NaN or inf'),
                                       (9, 6, 3.0, 'orientation quaternion is not unit')):
        bad = values.copy()
        bad[row, column] = value
        bad[row + 5, 0] = math.nan                           # a later bad pose too
        with pytest.raises(InvalidMessageError, match=f'path pose {row}: {reason}'):
            checked_path_poses(PathArrays(0, 'map', stamps, bad))
