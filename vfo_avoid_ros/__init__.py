"""VFO trajectory tracking with APF obstacle avoidance for ROS 2 Jazzy."""

__version__ = '0.1.0'
