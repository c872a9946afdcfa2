"""The scenario node: latched, time-stamped reference Path and obstacles from parameters."""

from __future__ import annotations

import math

from nav_msgs.msg import Path
import numpy as np
import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.params import ScenarioParams
from vfo_avoid_ros.control.references import make_reference, path_samples
from vfo_avoid_ros.conversion.messages import obstacles_from_msg, path_from_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.scenario import ScenarioNode

SEC = 1_000_000_000
OBSTACLES = [0.48, -0.3, 0.1, 0.3, -0.5, 0.5, 0.05, 0.2]


def test_late_subscribers_get_the_latched_reference_and_obstacles(h):
    node = h.add(ScenarioNode, obstacles=OBSTACLES, path_horizon=10.0)
    paths = h.collect(Path, 'reference', qos.LATCHED)
    obstacles = h.collect(Float64MultiArray, 'obstacles', qos.LATCHED)
    h.spin_until(lambda: paths and obstacles, what='latched messages')
    stamps, x, y, theta = path_from_msg(paths[0])
    t, xe, ye, te = path_samples(make_reference(ScenarioParams()), 10.0, 0.02)
    assert stamps[0] == node.start_ns  # start_time 0: the node's time at start-up
    np.testing.assert_array_equal(stamps - stamps[0], np.round(t * SEC).astype(np.int64))
    np.testing.assert_allclose(x, xe, atol=0)
    np.testing.assert_allclose(np.cos(theta - te), 1.0, atol=1e-12)
    np.testing.assert_array_equal(obstacles_from_msg(obstacles[0]),
                                  np.reshape(OBSTACLES, (-1, 4)))
    assert [d.label for d in obstacles[0].layout.dim] == ['obstacles', 'fields']
    assert paths[0].header.frame_id == 'map'


def test_parameter_changes_republish_what_they_affect(h):
    node = h.add(ScenarioNode, path_horizon=5.0)
    paths = h.collect(Path, 'reference', qos.LATCHED)
    obstacles = h.collect(Float64MultiArray, 'obstacles', qos.LATCHED)
    h.spin_until(lambda: paths and obstacles, what='latched messages')
    assert obstacles_from_msg(obstacles[0]).shape == (0, 4)
    assert node.set_parameters([Parameter('obstacles', value=OBSTACLES[:4])])[0].successful
    h.spin_until(lambda: len(obstacles) == 2, what='new obstacles')
    assert len(paths) == 1  # the reference was left alone
    start = node.get_clock().now().nanoseconds // SEC + 1000  # a start in the future
    assert node.set_parameters([Parameter('start_time', value=float(start))])[0].successful
    h.spin_until(lambda: len(paths) == 2, what='new reference')
    assert path_from_msg(paths[-1])[0][0] == start * SEC


def test_a_periodic_reference_rolls_its_window(h):
    """A started periodic reference is published around now, not from its start."""
    node = h.add(ScenarioNode, path_horizon=8.0, start_time=1.0)  # started long ago
    paths = h.collect(Path, 'reference', qos.LATCHED)
    h.spin_until(lambda: paths, what='the reference')
    stamps = path_from_msg(paths[-1])[0]
    now = node.get_clock().now().nanoseconds
    assert stamps[0] <= now - 1 * SEC and stamps[-1] >= now + 5 * SEC
    assert (stamps[-1] - stamps[0]) == pytest.approx(8 * SEC, rel=1e-6)


@pytest.mark.parametrize('name, value', [
    ('obstacles', [0.0, 0.0, 0.1, 0.3, 1.0]),
    ('obstacles', [0.0, 0.0, 0.1, 0.05]),
    ('obstacles', [0.0, 0.0, math.nan, 0.3]),
    ('amplitude', [0.0, 0.5]),
    ('trajectory', 'spiral'),
    ('path_resolution', 1e-4),
    ('direction', 0),
], ids=['length', 'R<r', 'nan', 'no-excitation', 'unknown', 'too-long', 'direction'])
def test_invalid_scenarios_are_refused(h, name, value):
    node = h.add(ScenarioNode)
    before = node.params.value
    result = node.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful and result.reason
    assert node.params.value == before


def test_sim_time_before_the_first_clock_starts_the_reference_at_zero(h):
    node = h.add(ScenarioNode, use_sim_time=True, path_horizon=2.0)
    paths = h.collect(Path, 'reference', qos.LATCHED)
    h.spin_until(lambda: paths, what='reference')
    assert node.start_ns == 0 and path_from_msg(paths[0])[0][0] == 0
