"""Fuzzing a live controller node with hypothesis: no bad command, no exception, ever.

The engine (input strategies, the node under test, the checks) is ``benchmarks/fuzz.py``;
the fuzz part of ``benchmarks.ros`` runs the same engine for its fuzz_inputs /
fuzz_bad_outputs.
Each check: every wheel_velocities message has exactly two finite values with
|omega| <= the omega_wheel_max in force, every pose gets one command, nothing escapes a
callback, a refused parameter changes nothing, and after the inputs the node, given
experiment 1's reference and obstacle again, still answers a valid pose with a
non-zero command.
"""

from __future__ import annotations

import math
from typing import Iterator, List

from benchmarks.fuzz import (
    BIG_KINDS,
    BIG_ROWS,
    BigObstacles,
    ControllerFuzzer,
    fuzz,
    fuzz_inputs,
    FuzzInput,
    ObstaclesInput,
    PoseInput,
    Stamp,
)
from conftest import next_domain_id
from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
import pytest
import rclpy
from rclpy.context import Context

UNIT = (0.0, 0.0, 0.0, 1.0)
# obstacles of 1e308 overflow inside the core (inf/NaN, then zeros): expected here
pytestmark = pytest.mark.filterwarnings('ignore:overflow encountered:RuntimeWarning')


@pytest.fixture(scope='module')
def fuzzer() -> Iterator[ControllerFuzzer]:
    context = Context()
    rclpy.init(context=context, domain_id=next_domain_id())
    fz = ControllerFuzzer(context, quiet=True)
    try:
        yield fz
    finally:
        fz.close()
        rclpy.try_shutdown(context=context)


def assert_still_controls(fz: ControllerFuzzer) -> None:
    first = len(fz.bad)
    fz.restore()
    command = fz.alive()
    assert fz.bad[first:] == []
    assert all(math.isfinite(v) for v in command) and command != (0.0, 0.0), command


def pose(x: float, y: float) -> PoseInput:
    return PoseInput(Stamp(-0.01), x, y, 0.0, UNIT)


@settings(max_examples=80, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(items=st.lists(fuzz_inputs(), min_size=1, max_size=20))
def test_random_input_sequences_never_give_a_bad_command(fuzzer, items: List[FuzzInput]):
    fuzzer.restore()
    assert fuzzer.run(items) == []
    assert_still_controls(fuzzer)


def test_the_engine_counts_inputs_and_findings():
    tried, bad = fuzz(400, seed_value=7)
    print(f'fuzz engine: {tried} inputs, {len(bad)} bad outputs')
    assert tried == 400
    assert bad == []


def test_ten_thousand_obstacle_rows(fuzzer):
    fuzzer.restore()
    assert fuzzer.run([BigObstacles('a3')]) == []  # accepted: A3 holds, far from the robot
    assert len(fuzzer.node.controller.obstacles) == BIG_ROWS
    nonzero = fuzzer.nonzero
    near = [pose(0.48 + 0.25 * math.cos(a), -0.3 + 0.25 * math.sin(a))
            for a in (0.0, 1.0, 2.0, 3.0, 4.0, 5.0)]  # in Gamma of the first obstacle
    assert fuzzer.run(near) == []
    assert fuzzer.nonzero > nonzero
    for kind in BIG_KINDS[1:]:  # one bad row, or 40,001 values: refused, nothing changes
        refused = fuzzer.node.refused['obstacles']
        assert fuzzer.run([BigObstacles(kind), pose(0.0, 0.1)]) == []
        assert fuzzer.node.refused['obstacles'] == refused + 1
        assert len(fuzzer.node.controller.obstacles) == BIG_ROWS
    assert_still_controls(fuzzer)
    assert len(fuzzer.node.controller.obstacles) == 1


# -- found by the fuzzer: expm1(z) underflowed to 0 when (l - r) / (l - R) was below the
# smallest double, and a ZeroDivisionError escaped the pose callback
def test_a_pose_at_the_edge_of_an_enormous_zone_does_not_raise(fuzzer):
    fuzzer.restore()
    items = [ObstaclesInput((0.0, 0.0, 1.0, 1e308)), pose(math.nextafter(1.0, 2.0), 0.0)]
    try:
        assert fuzzer.run(items) == []
    finally:
        fuzzer.bad.clear()
        fuzzer.restore()
