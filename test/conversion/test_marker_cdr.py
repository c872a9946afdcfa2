"""conversion.marker_cdr: the obstacle markers written serialized, as rclpy serializes them."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from vfo_avoid_ros.conversion.marker_cdr import obstacle_markers_cdr
from vfo_avoid_ros.conversion.messages import obstacle_markers
from vfo_avoid_ros.nodes.input_prep import InputPreparer
from visualization_msgs.msg import MarkerArray

COORDINATE = st.floats(-1e4, 1e4, allow_nan=False)
#: few distinct radii: several obstacles share a marker, as in a real list
RADIUS = st.sampled_from([0.05, 0.1, 0.100004, 0.15, 0.3, 2.5])
#: frame names: any text a ROS string holds (no NUL)
FRAME = st.text(st.characters(exclude_characters='\x00', exclude_categories=('Cs',)),
                max_size=12)


def _same_message(table: np.ndarray, frame: str) -> None:
    """Check that the written bytes read back as rclpy's serialized message (padding aside)."""
    expected = serialize_message(obstacle_markers(table, frame))
    written = obstacle_markers_cdr(table, frame)
    assert len(written) == len(expected)
    assert (deserialize_message(written, MarkerArray)
            == deserialize_message(expected, MarkerArray))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(COORDINATE, COORDINATE, RADIUS, RADIUS), max_size=40),
       FRAME)
def test_markers_written_from_arrays_are_the_serialized_message(rows, frame):
    table = np.array([[x, y, min(r, R), max(r, R) + 0.01] for x, y, r, R in rows]
                     ).reshape(-1, 4)
    _same_message(table, frame)


@pytest.mark.parametrize('frame', ['', 'map', 'ü/odom'])
def test_markers_of_a_large_list_and_of_none(frame):
    rng = np.random.default_rng(3)
    table = np.column_stack([rng.uniform(-50, 50, (10_000, 2)),
                             rng.choice([0.05, 0.07], 10_000),
                             rng.choice([0.2, 0.25, 1.5], 10_000)])
    _same_message(table, frame)
    _same_message(np.zeros((0, 4)), frame)


def test_the_input_process_answers_markers_with_the_serialized_message():
    table = np.array([[1.0, 2.0, 0.1, 0.3], [-1.0, 0.5, 0.1, 0.4]])
    written = InputPreparer().prepare('markers', (table, 'map'), None)
    assert (deserialize_message(written, MarkerArray)
            == deserialize_message(serialize_message(obstacle_markers(table, 'map')),
                                   MarkerArray))
