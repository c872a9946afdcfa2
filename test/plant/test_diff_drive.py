"""The generic diff-drive plant (issue 23 item 1): lag, limits, timeout, odometry, choice.

plant.diff_drive.DiffDrive as diff_drive_controller drives a robot: (v, w) commands with
a stamp, the cmd_vel timeout against the stamp (brake to zero), |v| / |w| and
acceleration limits, a first-order lag of the body velocity; the odometry is the pose
sensor at its rate with its noise; the simulator and ``vfo_avoid simulate`` take the
plant from the experiment file, the five experiments keep the MTV3.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.experiment import obstacle_table
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.config.schema import from_mapping
from vfo_avoid_ros.control.wheels import wheels_to_unicycle
from vfo_avoid_ros.evaluation.metrics import compute_metrics
from vfo_avoid_ros.plant.diff_drive import DiffDrive, lag_step, ramp
from vfo_avoid_ros.plant.drive import Mtv3Drive
from vfo_avoid_ros.plant.simulator import command_input, make_drive, simulate
from vfo_avoid_ros.plant.vision import VisionSensor

CONFIG = Path(__file__).resolve().parents[2] / 'config'
#: the robot of issue 23: 0.5 m/s, 4 rad/s, 50 ms lag, 0.5 s timeout, no link faults
ROBOT = DriveParams(plant='diff_drive', drive_rate=100.0, transport_delay=0.0,
                    frame_loss=0.0, v_max=0.5, w_max=4.0, lag_time_constant=0.05,
                    command_timeout=0.5)


def _velocities(drive: DiffDrive, times) -> np.ndarray:
    out = []
    for t in times:
        drive.advance_to(t)
        out.append(drive.velocity)
    return np.array(out)


def test_step_response_is_a_first_order_lag_with_its_time_constant():
    drive = DiffDrive(ROBOT)
    drive.send_twist(0.0, 0.2, 1.0)
    times = np.arange(0.0, 0.4, 0.005) + 0.005
    vw = _velocities(drive, times)
    # the time constant fitted from the response: log(1 - v/v_c) = -t / tau
    for k, target in ((0, 0.2), (1, 1.0)):
        early = times < 0.2
        slope = np.polyfit(times[early], np.log(1.0 - vw[early, k] / target), 1)[0]
        assert -1.0 / slope == pytest.approx(0.05, rel=1e-9)
        assert vw[-1, k] == pytest.approx(target, rel=1e-3)
    # 63.2 % after one time constant, and the pose is the integral of the lagged speed
    assert vw[9, 0] == pytest.approx(0.2 * (1.0 - math.exp(-1.0)), rel=1e-9)
    x_expected = 0.2 * (0.4 - 0.05 * (1.0 - math.exp(-0.4 / 0.05)))
    theta_expected = 5.0 * x_expected
    assert drive.heading == pytest.approx(theta_expected, rel=1e-9)
    assert math.hypot(*drive.pose[:2]) == pytest.approx(
        2.0 * x_expected / theta_expected * math.sin(theta_expected / 2.0), rel=1e-6)


def test_no_lag_applies_the_command_at_the_next_update():
    drive = DiffDrive(dataclasses.replace(ROBOT, lag_time_constant=0.0))
    drive.send_twist(0.0, 0.3, 0.0)
    drive.advance_to(0.4)
    assert drive.velocity == (0.3, 0.0) and drive.pose[0] == pytest.approx(0.12)


def test_body_limits_clamp_v_and_w_separately():
    drive = DiffDrive(ROBOT)
    drive.send_twist(0.0, 2.0, -10.0)
    drive.advance_to(0.45)
    assert drive.setpoint == (0.5, -4.0)
    v, w = drive.velocity
    assert v == pytest.approx(0.5, rel=1e-3) and w == pytest.approx(-4.0, rel=1e-3)
    assert v <= 0.5 and w >= -4.0


def test_acceleration_limits_ramp_the_setpoint():
    drive = DiffDrive(dataclasses.replace(ROBOT, a_max=1.0, alpha_max=5.0,
                                          lag_time_constant=0.0, command_timeout=0.0))
    drive.send_twist(0.0, 0.4, 2.0)
    steps = []
    for k in range(1, 60):
        drive.advance_to(k * 0.01)
        steps.append(drive.setpoint)
    sv, sw = np.array(steps).T
    assert np.max(np.diff(sv)) <= 1.0 * 0.01 + 1e-12 and sv[-1] == 0.4
    assert np.max(np.diff(sw)) <= 5.0 * 0.01 + 1e-12 and sw[-1] == 2.0
    # steps[i]: after the updates at t = 0, 0.01, ..., (i + 1) 0.01; 0.4 m/s at 1 m/s^2
    # takes 40 updates of 0.01 m/s
    assert sv[37] < 0.4 - 1e-9 and sv[38] == pytest.approx(0.4)
    assert ramp(0.0, -1.0, 0.0) == -1.0 and lag_step(1.0, 3.0, 0.0, 0.1) == (3.0, 3.0 * 0.1)


def test_a_silent_command_stream_brakes_to_zero_after_the_timeout_from_its_stamp():
    drive = DiffDrive(ROBOT)
    drive.send_twist(0.0, 0.2, 0.5)
    drive.advance_to(0.5)
    assert drive.watchdog_time is None and drive.velocity[0] > 0.19
    drive.advance_to(0.52)
    assert drive.watchdog_time == pytest.approx(0.51) and drive.watchdog_stops == 1
    assert drive.setpoint == (0.0, 0.0)
    drive.advance_to(0.51 + 10 * 0.05)      # ten time constants later: at rest
    assert max(abs(u) for u in drive.velocity) < 1e-4
    assert drive.watchdog_stops == 1        # counted once
    # commands that keep coming keep the robot moving
    for k in range(100):
        drive.send_twist(1.5 + 0.1 * k, 0.2, 0.0)
        drive.advance_to(1.5 + 0.1 * (k + 1))
    assert drive.velocity[0] == pytest.approx(0.2) and drive.watchdog_stops == 1


def test_a_command_stamped_too_long_ago_is_braked_at_once():
    drive = DiffDrive(ROBOT)
    drive.advance_to(2.0)
    drive.send_twist(2.0, 0.3, 0.0, stamp=1.4)   # 0.6 s old when it arrives
    drive.advance_to(3.0)
    assert drive.setpoint == (0.0, 0.0) and drive.pose[0] == 0.0
    drive.send_twist(3.0, 0.3, 0.0, stamp=2.7)   # 0.3 s old: taken until it is 0.5 s old
    drive.advance_to(3.15)
    assert drive.setpoint == (0.3, 0.0)
    drive.advance_to(3.3)
    assert drive.setpoint == (0.0, 0.0) and drive.watchdog_time == pytest.approx(3.21)


def test_link_delay_and_wheel_commands_by_the_robot_geometry():
    drive = DiffDrive(dataclasses.replace(ROBOT, transport_delay=0.05,
                                          lag_time_constant=0.0))
    omega_r, omega_l = 8.0, 4.0
    drive.send_command(0.0, omega_r, omega_l)
    drive.advance_to(0.045)
    assert drive.velocity == (0.0, 0.0)
    drive.advance_to(0.06)
    w, v = wheels_to_unicycle(omega_r, omega_l, ROBOT.wheel_radius, ROBOT.wheel_base)
    assert drive.velocity == pytest.approx((v, w))
    assert drive.wheel_speeds == pytest.approx((omega_r, omega_l))
    assert drive.wheel_positions[0] == pytest.approx(omega_r * 0.01)


def test_odometry_comes_at_its_rate_with_its_noise():
    params = dataclasses.replace(ROBOT, vision_rate=50.0, pose_noise_xy=0.002,
                                 pose_noise_theta=0.005, seed=3)
    drive, odom = DiffDrive(params), VisionSensor(params)
    poses = []
    while odom.next_event_time() < 40.0:
        t = odom.next_event_time()
        drive.advance_to(t)
        poses += odom.poll(t, drive.pose)
    stamps = np.array([m.stamp for m in poses])
    assert len(poses) == 2000 and np.allclose(np.diff(stamps), 0.02)
    err = np.array([(m.x, m.y, m.theta) for m in poses])
    assert np.std(err[:, :2]) == pytest.approx(0.002, rel=0.05)
    assert np.std(err[:, 2]) == pytest.approx(0.005, rel=0.05)
    assert np.abs(np.mean(err, axis=0)).max() < 3e-4


def test_the_experiment_file_chooses_the_plant():
    assert isinstance(make_drive(load_experiment(CONFIG / 'experiment1.yaml').drive),
                      Mtv3Drive)
    robot = load_experiment(CONFIG / 'robot_line_obstacle.yaml')
    drive = make_drive(robot.drive)
    assert isinstance(drive, DiffDrive)
    # the simulator sends what the controller node publishes: eq. (37) inverted with the
    # controller's wheel geometry (not the plant's)
    c = dataclasses.replace(robot.controller, wheel_radius=0.05, wheel_base=0.3)
    command_input(drive, c)(0.0, 6.0, 2.0)
    frame = drive.link.deliver_until(1.0)[0]
    w, v = wheels_to_unicycle(6.0, 2.0, 0.05, 0.3)
    assert (frame.omega_r, frame.omega_l) == (v, w)
    with pytest.raises(ValueError, match='plant must be one of'):
        from_mapping(DriveParams, {'plant': 'tank'})


@pytest.mark.parametrize('name', ['robot_line_obstacle', 'robot_circle'])
def test_the_robot_experiments_run_on_the_diff_drive_plant(name):
    exp = load_experiment(CONFIG / f'{name}.yaml')
    assert exp.drive.plant == 'diff_drive' and exp.drive.vision_rate == 50.0
    result = simulate(exp)
    tr = result.trace
    metrics = compute_metrics(tr, obstacle_table(exp.scenario),
                              omega_max=exp.controller.omega_wheel_max)
    assert metrics['collisions'] == 0 and result.truth.delta_entries == 0
    assert result.truth.steps == pytest.approx(exp.duration * exp.drive.drive_rate, abs=2)
    nominal = math.hypot(tr['x'][-1] - tr['xd_nominal'][-1], tr['y'][-1] - tr['yd_nominal'][-1])
    assert nominal < 0.01
    # the body limits hold on the commands the controller sent (v = u2, w = u1)
    assert np.max(np.abs(tr['u2'] / tr['s'])) <= exp.drive.v_max + 1e-9
