"""A bare rclpy echo node: the floor of pose-to-command latency for benchmarks.ros.

Pose in, Float64MultiArray out, nothing else: each geometry_msgs/PoseStamped on ``pose``
is answered at once by a std_msgs/Float64MultiArray [x, y] on ``wheel_velocities``, so
that the probe can tell which pose an answer belongs to. With ``--timer-rate`` it answers
on a timer instead, as the controller's trigger 'timer' does: at each tick the newest
pose received since the tick before (none: no answer), the floor of that trigger's gaps.
It subscribes and publishes with the controller's own QoS profiles (nodes.qos.SENSOR and
RELIABLE, imported so that the two cannot drift apart), spins as the package's nodes do
(one SingleThreadedExecutor, spin_once with a 0.1 s timeout) and stops on SIGINT or
SIGTERM. With ``--priority`` the spinning thread runs under SCHED_FIFO, set by the
controller's own call (nodes.runtime.realtime_priority), so that the floor is measured
with the controller's scheduling. Nothing else of the package is used: the path from
pose to answer is rclpy alone.

Run: python -m benchmarks.nodes.echo [--priority 50] [--timer-rate 45]
[--ros-args -r __ns:=/ns]
"""

from __future__ import annotations

import argparse
import sys
from typing import List, Optional

from geometry_msgs.msg import PoseStamped
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.nodes.qos import RELIABLE, SENSOR
from vfo_avoid_ros.nodes.runtime import (
    raise_middleware_threads,
    realtime_priority,
    stop_on_signals,
)


def main(args: Optional[List[str]] = None) -> int:
    """Echo poses until SIGINT or SIGTERM."""
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--priority', type=int, default=0,
                        help='SCHED_FIFO priority of the spinning thread (0: normal scheduling)')
    parser.add_argument('--timer-rate', type=float, default=0.0,
                        help='answer the newest pose on a timer at this rate [Hz] (0: each '
                        'pose at once)')
    options = parser.parse_args(remove_ros_args(argv)[1:])
    priority = options.priority
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = stop_on_signals()
    node = rclpy.create_node('echo')
    publisher = node.create_publisher(Float64MultiArray, 'wheel_velocities', RELIABLE)

    def answer(msg: PoseStamped) -> None:
        out = Float64MultiArray()
        out.data = [msg.pose.position.x, msg.pose.position.y]
        publisher.publish(out)

    newest: List[PoseStamped] = []   # the pose not yet answered on a timer

    def on_tick() -> None:
        if newest:
            answer(newest.pop())

    def keep(msg: PoseStamped) -> None:
        newest[:] = [msg]

    timed = options.timer_rate > 0.0
    node.create_subscription(PoseStamped, 'pose', keep if timed else answer, SENSOR)
    if timed:
        node.create_timer(1.0 / options.timer_rate, on_tick)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    # as the controller does (nodes.runtime.take_realtime_priority): its DDS threads too
    refused = realtime_priority(priority)
    refusals = ({} if refused or priority <= 0 else raise_middleware_threads(priority)[1])
    for thread_id, why in ({0: refused} if refused else refusals).items():
        print(f'priority {priority} refused for thread {thread_id}: {why}', file=sys.stderr)
    try:
        while rclpy.ok() and not stop.requested:
            executor.spin_once(timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
