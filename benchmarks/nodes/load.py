"""Input load for benchmarks.ros: an obstacle list republished, a markers listener.

Node ``obstacle_load`` publishes the obstacle table of ``--obstacles`` (a .npy file of
rows [x, y, r, R], written by benchmarks.ros) on ``obstacles`` every 1/``--rate`` s
(latched QoS, as the scenario node publishes it; the message is built once, and every
publication is a new one for the controller; with ``--vary`` the rows after the first
are shifted by a different 0.1 mm step each time, cycling through 10 variants, so that
no content cache can skip the work) and, unless ``--no-markers``, subscribes to
``obstacle_markers`` (latched QoS, raw: the bytes are received, not deserialised), so
that the controller builds and publishes markers for every list it applies. On SIGINT
or SIGTERM it writes what it did to ``--out`` (JSON): the time.perf_counter() times
(CLOCK_MONOTONIC, comparable across processes) of its publications and of the markers
received, and the markers' mean size.

Run: python -m benchmarks.nodes.load --obstacles FILE.npy --out FILE.json [--rate 10]
     [--vary] [--no-markers] [--ros-args -r __ns:=/ns]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
import time
from typing import List, Optional

import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.conversion.messages import obstacles_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.runtime import stop_on_signals
from visualization_msgs.msg import MarkerArray

#: --vary: number of distinct tables and the shift between two of them [m]
VARIANTS = 10
STEP = 1e-4


def main(argv: Optional[List[str]] = None) -> int:
    """Republish the obstacles and listen to the markers until SIGINT or SIGTERM."""
    argv = sys.argv if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--obstacles', type=Path, required=True)
    parser.add_argument('--rate', type=float, default=10.0, help='publications per second')
    parser.add_argument('--vary', action='store_true',
                        help='shift the rows after the first by 0.1 mm more each time')
    parser.add_argument('--no-markers', action='store_true',
                        help='do not listen to obstacle_markers')
    parser.add_argument('--out', type=Path, required=True)
    args = parser.parse_args(remove_ros_args(argv)[1:])
    table = np.load(args.obstacles)
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = stop_on_signals()
    node = rclpy.create_node('obstacle_load')
    publisher = node.create_publisher(Float64MultiArray, 'obstacles', qos.LATCHED)
    variants = []
    for k in range(VARIANTS if args.vary else 1):
        shifted = table.copy()
        shifted[1:, 0] += k * STEP
        variants.append(obstacles_msg(shifted))
    published: List[float] = []
    markers: List[float] = []
    marker_bytes: List[int] = []

    def publish() -> None:
        publisher.publish(variants[len(published) % len(variants)])
        published.append(time.perf_counter())

    def on_markers(data: bytes) -> None:
        markers.append(time.perf_counter())
        marker_bytes.append(len(data))

    node.create_timer(1.0 / args.rate, publish, clock=Clock(clock_type=ClockType.STEADY_TIME))
    if not args.no_markers:
        node.create_subscription(MarkerArray, 'obstacle_markers', on_markers, qos.LATCHED,
                                 raw=True)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not stop.requested:
            executor.spin_once(timeout_sec=0.1)
    finally:
        report = {'obstacles': int(table.shape[0]), 'rate_hz': args.rate, 'vary': args.vary,
                  'markers_listener': not args.no_markers, 'published_times': published,
                  'marker_times': markers, 'marker_bytes_mean': (
                      round(float(np.mean(marker_bytes))) if marker_bytes else None)}
        args.out.write_text(json.dumps(report, indent=2) + '\n')
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
