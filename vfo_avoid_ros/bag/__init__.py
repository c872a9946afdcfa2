"""rosbag2 (version 9, MCAP) recording, reading and crash recovery; no rclpy needed."""

from vfo_avoid_ros.bag.reader import (
    BagMessage,
    ReadStats,
    read_messages,
    read_messages_mcap,
    to_plain,
)
from vfo_avoid_ros.bag.recover import RecoverReport, recover_bag
from vfo_avoid_ros.bag.writer import BagWriter, BagWriterError

__all__ = [
    'BagMessage',
    'BagWriter',
    'BagWriterError',
    'ReadStats',
    'RecoverReport',
    'read_messages',
    'read_messages_mcap',
    'recover_bag',
    'to_plain',
]
