"""nodes.emulator_clock: paced time, the capture-slot snap, /clock and the lockstep wait."""

from __future__ import annotations

from typing import List, Optional

import pytest
from rosgraph_msgs.msg import Clock as ClockMsg
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.nodes import EmulatorNodeParams
from vfo_avoid_ros.conversion.messages import stamp_ns
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.emulator_clock import (
    ClockDriver,
    ClockMode,
    paced_time,
    SNAP,
    snapped,
)
from vfo_avoid_ros.nodes.emulator_plant import EmulatorPlant

NO_TIMEOUT = 3600.0


def test_paced_time_runs_at_the_real_time_factor_from_its_anchor():
    assert paced_time((2.0, 10**9), 3 * 10**9, 0.5) == pytest.approx(3.0)
    assert paced_time((0.0, 0), 10**9, 4.0) == pytest.approx(4.0)


def test_a_tick_just_before_a_capture_slot_takes_the_slot():
    assert snapped(1.0 - SNAP / 2, 1.0) == 1.0
    assert snapped(1.0 - 2 * SNAP, 1.0) == 1.0 - 2 * SNAP
    assert snapped(1.5, 1.0) == 1.5


def test_clock_mode_accepts_only_the_three_modes():
    assert ClockMode('lockstep') is ClockMode.LOCKSTEP
    with pytest.raises(ValueError):
        ClockMode('fast')


class Script:
    """The node's part of a lockstep run: start the plant, run events, release poses."""

    def __init__(self, plant: EmulatorPlant, released: List[int]) -> None:
        self.plant, self.released = plant, released
        self.events: List[float] = []
        self.starts: List[tuple] = []

    def event(self, t: float) -> int:
        self.events.append(t)
        self.plant.drive.advance_to(t)
        self.plant.vision.poll(t, self.plant.drive.pose)   # on to the next slot
        return self.released.pop(0) if self.released else 0

    def start(self, epoch_ns: int, pose: Optional[tuple]) -> None:
        self.starts.append((epoch_ns, pose))
        self.plant.start(DriveParams(), epoch_ns, [], pose)


def _lockstep(h, released: List[int]):
    plant = EmulatorPlant()
    script = Script(plant, released)
    clock = ClockDriver(h.node, plant, EmulatorNodeParams(clock_mode='lockstep'),
                        script.event, script.start)
    clock.begin(DriveParams().vision_rate, NO_TIMEOUT, lambda: True)
    return plant, script, clock


def test_lockstep_waits_for_an_answer_to_every_released_pose(h):
    plant, script, clock = _lockstep(h, [0, 0, 2, 0, 1])
    h.spin_until(lambda: script.events, what='the start')
    assert script.starts == [(0, None)]
    assert len(script.events) == 3          # silent events, then the one with two poses
    assert clock.command_time() == plant.drive.time == script.events[-1]
    clock.answered()
    h.spin_for(0.1)
    assert len(script.events) == 3          # one of two poses answered: still waiting
    clock.answered()
    assert len(script.events) == 5          # on to the next released pose
    assert script.events == sorted(script.events)
    assert clock.lockstep_timeouts == 0


def test_an_owned_clock_is_published_and_a_system_one_is_not(h):
    got = h.collect(ClockMsg, '/clock', qos.CLOCK)
    plant = EmulatorPlant()
    lockstep = ClockDriver(h.node, plant, EmulatorNodeParams(clock_mode='lockstep'),
                           lambda t: 0, lambda ns, pose: None)
    h.spin_until(lambda: h.node.count_publishers('/clock') == 1, what='the /clock publisher')
    lockstep.publish(1_500_000_000)
    h.spin_until(lambda: got, what='/clock')
    assert stamp_ns(got[0].clock) == 1_500_000_000
    system = ClockDriver(h.node, plant, EmulatorNodeParams(), lambda t: 0,
                         lambda ns, pose: None)
    system.publish(2 * 10**9)                # the node's clock is someone else's: no-op
    h.spin_for(0.1)
    assert len(got) == 1 and h.node.count_publishers('/clock') == 1
