"""The emulator node on the diff-drive plant (issue 23 item 1): cmd_vel in, odometry out.

``plant: diff_drive``: TwistStamped on ``cmd_vel`` goes to plant.diff_drive.DiffDrive with
its stamp (the plant brakes once it is older than command_timeout, as
diff_drive_controller), nav_msgs/Odometry on ``odom`` at the odometry rate with child frame
base_link, the same poses as the plant and sensor offline; and the controller, scenario
and emulator in lockstep reproduce ``vfo_avoid simulate`` of config/robot_line_obstacle.yaml.
"""

from __future__ import annotations

import math
from pathlib import Path

from conftest import next_domain_id
from nav_msgs.msg import Odometry
from nodes_harness import Harness, NO_LOCKSTEP_TIMEOUT
import numpy as np
import pytest
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.conversion.messages import stamp_ns, twist_msg, yaw_from_quaternion
from vfo_avoid_ros.nodes.drive_emulator import EmulatorNode
from vfo_avoid_ros.nodes.graph import run_lockstep
from vfo_avoid_ros.plant.diff_drive import DiffDrive
from vfo_avoid_ros.plant.simulator import simulate
from vfo_avoid_ros.plant.vision import VisionSensor

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'robot_line_obstacle.yaml'
ROBOT = {'plant': 'diff_drive', 'drive_rate': 100.0, 'transport_delay': 0.0,
         'frame_loss': 0.0, 'vision_rate': 50.0, 'pose_noise_xy': 0.002,
         'pose_noise_theta': 0.005, 'seed': 5, 'initial_pose': [0.0, 0.0, 0.0],
         'frame_id': 'odom'}


def command(k: int) -> tuple:
    """Return a varied (v, w) for odometry message k."""
    return 0.3 * math.sin(0.05 * k) + 0.1, 2.0 * math.cos(0.04 * k)


class TwistResponder:
    """Answers every odometry message with a TwistStamped stamped ``age`` before it."""

    def __init__(self, h: Harness, age: float = 0.0) -> None:
        self.odom: list = []
        self.age_ns = round(age * 1e9)
        self.cmd = h.publisher(type(twist_msg(0, 0.0, 0.0, 'base_link')), 'cmd_vel')
        h.collect(Odometry, 'odom', callback=self._on_odom)

    def _on_odom(self, msg: Odometry) -> None:
        self.odom.append(msg)
        v, w = command(len(self.odom) - 1)
        self.cmd.publish(twist_msg(stamp_ns(msg.header.stamp) - self.age_ns, v, w,
                                   'base_link'))


def offline(n: int) -> list:
    """Return the first n odometry poses of the plant and sensor answered by command(k)."""
    params = DriveParams(**{**{k: v for k, v in ROBOT.items() if k != 'frame_id'},
                            'initial_pose': (0.0, 0.0, 0.0)})
    drive, odom = DiffDrive(params), VisionSensor(params)
    out = []
    while len(out) < n:
        t = odom.next_event_time()
        drive.advance_to(t)
        for m in odom.poll(t, drive.pose):
            drive.send_twist(t, *command(len(out)), stamp=m.stamp)
            out.append(m)
    return out


def test_cmd_vel_in_odometry_out_at_its_rate_as_the_plant_offline(h):
    n = 100
    bot = TwistResponder(h)
    node = h.add(EmulatorNode, clock_mode='lockstep', lockstep_timeout=NO_LOCKSTEP_TIMEOUT,
                 **ROBOT)
    h.spin_until(lambda: len(bot.odom) >= n, what=f'{n} odometry messages')
    assert isinstance(node.drive, DiffDrive) and node.lockstep_timeouts == 0
    stamps = [stamp_ns(m.header.stamp) for m in bot.odom[:n]]
    assert stamps == [round(k * 1e9 / 50.0) for k in range(n)]     # 50 Hz
    for msg, m in zip(bot.odom[:n], offline(n), strict=True):
        assert msg.child_frame_id == 'base_link' and msg.header.frame_id == 'odom'
        p = msg.pose.pose.position
        assert (p.x, p.y) == (m.x, m.y)
        yaw = yaw_from_quaternion(msg.pose.pose.orientation)
        assert yaw == pytest.approx(m.theta, abs=1e-12)
    assert node.commands_refused == 0 and node.drive.pose[0] > 0.1
    v, w = node.drive.velocity
    assert abs(v) <= 0.5 and abs(w) <= 4.0


def test_a_stale_cmd_vel_stamp_brakes_the_plant(h):
    bot = TwistResponder(h, age=0.6)          # older than command_timeout (0.5 s)
    node = h.add(EmulatorNode, clock_mode='lockstep', lockstep_timeout=NO_LOCKSTEP_TIMEOUT,
                 **ROBOT)
    h.spin_until(lambda: len(bot.odom) >= 30, what='odometry')
    assert node.drive.link.sent >= 29 and node.commands_refused == 0
    assert node.drive.setpoint == (0.0, 0.0) and node.drive.pose[:2] == (0.0, 0.0)


def test_the_robot_experiment_through_the_nodes_in_lockstep_is_the_offline_run():
    duration = 14.0                           # past the obstacle (p_d at it at 15 s)
    graph = run_lockstep(CONFIG, duration, domain_id=next_domain_id())
    offline_run = simulate(load_experiment(CONFIG), duration)
    assert graph.lockstep_timeouts == 0
    ours, theirs = graph.trace, offline_run.trace
    assert len(ours['t']) == len(theirs['t']) == round(duration * 50.0) + 1
    for key in ('t', 'x', 'y', 'omega_R_cmd', 'omega_L_cmd', 'in_gamma'):
        np.testing.assert_allclose(ours[key], theirs[key], rtol=0, atol=1e-9, err_msg=key)
    assert graph.truth['delta_entries'] == 0
    assert graph.truth['min_clearance_m'] == pytest.approx(
        offline_run.truth.min_clearance, abs=1e-9)
