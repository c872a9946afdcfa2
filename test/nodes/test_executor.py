"""nodes.executor: no empty wake after a callback, and nothing a callback asked for lost."""

from __future__ import annotations

from typing import Any, List

import pytest
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from vfo_avoid_ros.nodes.executor import LeanExecutor

#: a timer period that no test waits for [s]
NEVER = 3600.0
#: spin_once calls of 1 s before a test gives up: a busy machine is slow, only a hang
#: gets there
HANG = 30


def spin_until(executor: Executor, done: Any) -> None:
    """Spin ``executor`` until ``done()``."""
    for _ in range(HANG):
        if done():
            return
        executor.spin_once(timeout_sec=1.0)
    assert done()


def pending(executor: Executor) -> bool:
    """Tell whether the executor's guard condition is triggered (a wait would return)."""
    guard, context = executor._guard, executor.context
    with guard.handle, context.handle:
        wait_set = _rclpy.WaitSet(0, 1, 0, 0, 0, 0, context.handle)
        wait_set.clear_entities()
        wait_set.add_guard_condition(guard.handle)
        wait_set.wait(0)   # takes the trigger: ask once per callback
        return guard.handle.pointer in wait_set.get_ready_entities('guard_condition')


@pytest.fixture
def node(ros_context):
    node = rclpy.create_node('executor_test', context=ros_context)
    yield node
    node.destroy_node()


def run_one_callback(executor: Executor, node: Any, callback: Any) -> None:
    """Run ``callback`` once through ``executor`` (a guard condition's callback)."""
    ran: List[bool] = []
    gc = node.create_guard_condition(lambda: ran.append(callback() is None))
    gc.trigger()
    spin_until(executor, lambda: ran)   # the guard condition goes with the node


def test_rclpy_leaves_its_guard_triggered_after_a_callback(ros_context, node):
    # what LeanExecutor is for, on the rclpy it is written for (7.1.x): should a new rclpy
    # stop triggering the guard, or rename Executor._guard, this fails
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    run_one_callback(executor, node, lambda: None)
    assert pending(executor)
    executor.shutdown()


def test_the_lean_executor_takes_the_trigger_after_a_callback(ros_context, node):
    executor = LeanExecutor(context=ros_context)
    executor.add_node(node)
    run_one_callback(executor, node, lambda: None)
    assert not pending(executor)
    executor.shutdown()
    assert not executor.take_triggers()   # shut down: nothing left to take


def test_a_reset_wall_timer_does_not_wake_the_next_wait_but_still_fires(ros_context, node):
    executor = LeanExecutor(context=ros_context)
    executor.add_node(node)
    fired: List[int] = []
    steady = Clock(clock_type=ClockType.STEADY_TIME)
    timer = node.create_timer(NEVER, lambda: fired.append(1), clock=steady)

    def rearm() -> None:
        timer.timer_period_ns = 1_000_000   # 1 ms from the reset on
        timer.reset()

    run_one_callback(executor, node, rearm)
    assert not executor.take_triggers()   # the reset's trigger was taken with the guard's
    spin_until(executor, lambda: fired)   # the schedule the reset set still holds
    executor.shutdown()


def test_ros_time_timers_keep_their_trigger(ros_context, node):
    # under simulated time a ROS-time timer's trigger is what wakes a wait at a clock jump
    executor = LeanExecutor(context=ros_context)
    executor.add_node(node)
    ros = node.create_timer(NEVER, lambda: None)
    steady = node.create_timer(NEVER, lambda: None, clock=Clock(clock_type=ClockType.STEADY_TIME))
    system = node.create_timer(NEVER, lambda: None, clock=Clock(clock_type=ClockType.SYSTEM_TIME))
    wall = executor._wall_timers()
    assert steady in wall and system in wall and ros not in wall
    executor.shutdown()


def test_a_task_created_in_a_callback_still_runs(ros_context, node):
    executor = LeanExecutor(context=ros_context)
    executor.add_node(node)
    done: List[int] = []
    run_one_callback(executor, node, lambda: executor.create_task(lambda: done.append(1))
                     and None)
    spin_until(executor, lambda: done)
    executor.shutdown()


def test_nothing_is_taken_once_the_context_is_shut_down(ros_context, node):
    executor = LeanExecutor(context=ros_context)
    executor.add_node(node)
    run_one_callback(executor, node, lambda: None)
    node.destroy_node()
    rclpy.shutdown(context=ros_context)
    assert not executor.take_triggers()   # no wait set on a shut-down context: no error
