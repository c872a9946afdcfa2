"""rosbag2 (version 9, MCAP) writing, reading, crash recovery and analysis; no rclpy needed.

The writer takes serialized CDR bytes (the recorder node feeds it), the reader decodes
with rosbags or mcap-ros2, ``recover`` rebuilds a valid bag from what a crash left and
``analysis`` turns a recorded run into traces and metrics through the same converters the
nodes use (``conversion.messages``).
"""

from vfo_avoid_ros.bag.reader import (
    BagError,
    BagMessage,
    read_messages,
    read_messages_mcap,
    ReadStats,
    to_plain,
)
from vfo_avoid_ros.bag.recover import recover_bag, RecoverReport
from vfo_avoid_ros.bag.writer import BagWriter, BagWriterError

__all__ = [
    'BagError',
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
