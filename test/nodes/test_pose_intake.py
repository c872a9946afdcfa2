"""nodes.pose_intake: a pose message in, a checked pose value out; the stale-pose rule."""

from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped
import pytest
from rclpy.serialization import serialize_message
from vfo_avoid_ros.conversion.messages import InvalidMessageError, pose_msg
from vfo_avoid_ros.conversion.pose_fields import fields_from_msg, PoseLayout
from vfo_avoid_ros.nodes.pose_intake import (
    frame_problem,
    POSE_TOPICS,
    PoseDecoder,
    PoseIntake,
    ReceivedPose,
    stale,
)

SEC = 10**9
DECODE = POSE_TOPICS['pose'][2]


def _bad(ns: int) -> PoseStamped:
    msg = pose_msg(ns, 0.0, 0.0, 0.0, 'map')
    msg.pose.position.x = math.nan
    return msg


def test_each_pose_source_names_its_topic_type_and_parser():
    assert {k: v[0] for k, v in POSE_TOPICS.items()} == {
        'pose': 'pose', 'odometry': 'odom', 'pose_with_covariance': 'pose'}
    topic, msg_type, decode = POSE_TOPICS['pose']
    assert msg_type is PoseStamped and decode.msg_type is PoseStamped
    assert {k: v[2].layout for k, v in POSE_TOPICS.items()} == {
        'pose': PoseLayout.POSE_STAMPED, 'odometry': PoseLayout.ODOMETRY,
        'pose_with_covariance': PoseLayout.POSE_WITH_COVARIANCE}


@pytest.mark.parametrize('frame, expected, reference, problem', [
    ('map', '', '', None),                 # nothing known: any frame
    ('odom', '', 'map', 'the reference Path frame'),
    ('map', '', 'map', None),
    ('map', 'mocap', 'map', 'expected_frame'),   # the parameter wins
    ('mocap', 'mocap', 'map', None),
])
def test_frame_problem_names_the_frame_expected_and_why(frame, expected, reference, problem):
    said = frame_problem(frame, expected, reference)
    if problem is None:
        assert said is None
    else:
        assert problem in said and repr(frame) in said and 'no transform' in said


def test_a_taken_pose_is_a_value_with_its_stamp_and_arrival():
    intake = PoseIntake(DECODE)
    assert intake.latest is None and math.isnan(intake.age(1.0))
    pose = intake.take(pose_msg(2 * SEC, 0.5, -0.25, 1.0, 'map'), 7.5, '', '')
    assert pose == ReceivedPose(2.0, 0.5, -0.25, pytest.approx(1.0), 7.5)
    assert pose.xytheta == (0.5, -0.25, pose.theta)
    assert intake.latest is pose and intake.age(2.25) == pytest.approx(0.25)
    assert pose.age(1.5) == pytest.approx(-0.5)   # from the future: negative


def test_a_refused_pose_is_counted_and_keeps_the_latest():
    intake = PoseIntake(DECODE)
    good = intake.take(pose_msg(SEC, 0.1, 0.2, 0.0, 'map'), 1.0, '', 'map')
    with pytest.raises(InvalidMessageError):
        intake.take(_bad(2 * SEC), 2.0, '', 'map')
    with pytest.raises(InvalidMessageError, match='frame'):
        intake.take(pose_msg(3 * SEC, 0.1, 0.2, 0.0, 'odom'), 3.0, '', 'map')
    assert intake.refused == 2 and intake.latest is good


def test_take_newest_steps_on_the_newest_good_pose_and_drops_the_older_ones_unparsed():
    intake = PoseIntake(DECODE)
    refused = []
    messages = [(_bad(SEC), 1.0)] + [(pose_msg(int(k) * SEC, 0.1 * k, 0.0, 0.0, 'map'), k)
                                     for k in (2.0, 3.0)] + [(_bad(4 * SEC), 4.0)]
    note = lambda msg, err: refused.append(msg)  # noqa: E731
    pose, dropped = intake.take_newest(messages, '', '', note)
    assert (pose.t, pose.x, pose.arrived) == (3.0, pytest.approx(0.3), 3.0)
    assert intake.latest is pose
    # the newest (bad) is checked and refused; the two older than the pose are not parsed
    assert refused == [messages[3][0]] and intake.refused == 1 and dropped == 2
    assert intake.take_newest([], '', '', note) == (None, 0)
    assert intake.latest is pose   # nothing new: the tick steps on the one before
    assert intake.take_newest([(_bad(5 * SEC), 5.0)], '', '', note) == (None, 0)
    assert intake.latest is pose and intake.refused == 2


def test_stale_needs_both_clocks_past_the_timeout():
    pose = ReceivedPose(10.0, 0.0, 0.0, 0.0, arrived=100.0)
    assert not stale(None, 99.0, 999.0, 0.1)              # no pose: nothing to watch
    assert not stale(pose, 10.05, 100.05, 0.1)            # fresh on both
    assert not stale(pose, 10.5, 100.05, 0.1)             # sim clock ran ahead: still coming
    assert not stale(pose, 10.05, 100.5, 0.1)             # lockstep: its own time stood
    assert stale(pose, 10.5, 100.5, 0.1)


def test_stale_since_is_the_first_watchdog_stop_and_a_pose_clears_it():
    intake = PoseIntake(DECODE)
    intake.note_stale(5.0)
    intake.note_stale(6.0)
    assert intake.stale_since == 5.0
    intake.take(pose_msg(SEC, 0.0, 0.0, 0.0, 'map'), 7.0, '', '')
    assert intake.stale_since is None


def test_the_decoder_reads_bytes_objects_and_deserializes_another_encapsulation():
    decode = PoseDecoder(PoseStamped, PoseLayout.POSE_STAMPED)
    msg = pose_msg(3 * SEC + 5, 0.1, 0.2, 0.3, 'map')
    data = serialize_message(msg)
    expected = fields_from_msg(msg, PoseLayout.POSE_STAMPED)
    assert decode(data) == decode(msg) == decode(bytearray(data)) == expected
    assert decode(b'\x00\x07' + data[2:]) == expected   # XCDR2 (plain): rclpy reads it


def test_the_stamp_of_a_pose_is_read_even_when_the_pose_is_refused():
    intake = PoseIntake(DECODE)
    bad = serialize_message(_bad(4 * SEC + 250_000_000))
    with pytest.raises(InvalidMessageError):
        intake.take(bad, 1.0, '', '')
    assert intake.stamp_of(bad) == 4.25 and intake.latest is None
    assert math.isnan(intake.stamp_of(b'\x00\x01\x00\x00\x01'))   # unreadable


@pytest.mark.parametrize('data', [b'', b'\x00', b'\x00\x07garbage', b'\x00\x0a' + b'\xff' * 64,
                                  b'\x00\x01\x00\x00' + b'\xff' * 40])
def test_unreadable_bytes_in_any_encapsulation_are_refused_not_raised(data):
    intake = PoseIntake(DECODE)
    with pytest.raises(InvalidMessageError, match='malformed message'):
        intake.take(data, 1.0, '', '')
    assert intake.refused == 1 and intake.latest is None
    assert math.isnan(intake.stamp_of(data))
