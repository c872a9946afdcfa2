"""rosbag2 (MCAP) recording, reading and crash recovery."""
