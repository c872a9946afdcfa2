"""nodes.control_timer: the 'timer' trigger's tick or the 'pose' trigger's watchdog."""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from vfo_avoid_ros.nodes.control_timer import ControlTimer
from vfo_avoid_ros.nodes.timers import period_ns


def _timer(h, on_each_pose: bool, calls: list) -> ControlTimer:
    return ControlTimer(h.node, on_each_pose, Clock(clock_type=ClockType.STEADY_TIME),
                        lambda: calls.append(1), lambda: h.node.get_clock().now().nanoseconds)


def test_period_ns_rounds_and_is_never_zero():
    assert period_ns(1.0 / 45.0) == 22_222_222 and period_ns(0.0) == 1


def test_the_watchdog_is_armed_at_a_timeout_then_fires_at_control_rate(h):
    calls = []
    timer = _timer(h, True, calls)
    timer.start(45.0, 0.0)
    assert timer.command_phase is None               # 'pose': no phase
    assert timer.period_ns == period_ns(1.0 / 45.0)
    timer.arm(0.3)
    assert timer.period_ns == 300_000_000
    timer.at_rate()
    assert timer.period_ns == period_ns(1.0 / 45.0)
    first = timer.timer
    timer.start(100.0, 0.0)                          # a new control_rate: a new timer
    assert timer.timer is not first and timer.period_ns == 10_000_000
    assert first not in h.node.timers
    h.spin_until(lambda: len(calls) >= 3, what='the callback')


def test_the_tick_keeps_its_phase_on_the_system_clock_only(h):
    calls = []
    timer = _timer(h, False, calls)
    timer.start(100.0, 0.004)
    phase = timer.command_phase
    assert phase is not None and phase.phase == 0.004
    h.spin_until(lambda: calls, what='a tick')
    timer.tick(simulated_time=True)                  # use_sim_time: nothing noted
    timer.wait_phase()
    assert phase.held + phase.overran == 0
    timer.tick(simulated_time=False)
    timer.wait_phase()
    assert phase.held + phase.overran == 1
