"""Parameters of the MTV3 drive level and the vision system (the plant)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

from vfo_avoid_ros.config.schema import param

#: the plant models: the MTV3 of Sec. 5.1 (plant.drive) and a generic diff-drive robot
#: under ros2_control's diff_drive_controller (plant.diff_drive)
PLANTS = ('mtv3', 'diff_drive')


@dataclass(frozen=True)
class DriveParams:
    """The plant emulated by the simulator and the drive emulator node.

    ``plant: mtv3`` (default): the MTV3 drive level. The paper states the 512 Hz PI
    loops, the 22 ms delay bound and the 1 % frame loss; the motor constants are [chosen]
    for a small DC gear motor so that a 10 rad/s step settles in about 50 ms.
    ``plant: diff_drive``: a generic robot at the body level (plant.diff_drive): the
    v/w and acceleration limits and the lag below; the link, the watchdog (against the
    command stamp), the update rate (drive_rate) and the pose sensor (vision_rate: the
    odometry rate, with its noise, latency and drops) are shared; the motor constants
    are not used.
    """

    plant: str = param(
        'mtv3', "plant model: 'mtv3' (Sec. 5.1: link, PI wheel loops, DC motors) or "
        "'diff_drive' (body-level robot under diff_drive_controller)", choices=PLANTS)

    wheel_radius: float = param(0.026, 'wheel radius [m]; [chosen]', 1e-4, 10.0)
    wheel_base: float = param(0.066, 'distance between the wheels [m]; [chosen]', 1e-4, 10.0)
    drive_rate: float = param(
        512.0, 'PI wheel loop rate [Hz] (paper: 512 Hz); diff_drive: the update rate', 1.0, 1e5)
    motor_gain: float = param(
        8.0, 'DC motor steady-state speed per volt [rad/s/V]; [chosen]', 1e-3, 1e4)
    motor_time_constant: float = param(
        0.03, 'DC motor mechanical time constant [s]; [chosen]', 1e-5, 10.0)
    voltage_max: float = param(
        6.0, 'motor supply voltage limit [V]; [chosen]: 48 rad/s no-load speed', 1e-3, 1e3)
    pi_kp: float = param(
        0.35, 'PI proportional gain [V/(rad/s)]; [chosen]: closed-loop time constant '
        'tau/(K kp) = 11 ms', 0.0, 1e3)
    pi_ki: float = param(
        11.7, 'PI integral gain [V/rad]; [chosen] ki = kp/tau cancels the motor pole: a '
        'first-order loop, overshoot below 0.2 %', 0.0, 1e5)
    transport_delay: float = param(
        0.022, 'command link transport delay [s] (paper: upper bound 22 ms)', 0.0, 10.0)
    delay_jitter: float = param(0.0, 'uniform jitter added to the delay [s]', 0.0, 10.0)
    frame_loss: float = param(
        0.01, 'probability a command frame is lost; the drive keeps its last setpoint '
        '(paper: 99 % delivered)', 0.0, 1.0)
    command_timeout: float = param(
        0.5, 'drive watchdog: no command frame delivered for this long brings the wheel '
        'setpoints to zero (0: off) [s]; [chosen] as diff_drive_controller cmd_vel_timeout; '
        'diff_drive: a command whose stamp is older than this brakes to zero',
        0.0, 3600.0)
    v_max: float = param(
        0.5, 'diff_drive: |v| limit [m/s] (diff_drive_controller linear.x.max_velocity)',
        1e-6, 100.0)
    w_max: float = param(
        4.0, 'diff_drive: |w| limit [rad/s] (angular.z.max_velocity)', 1e-6, 1000.0)
    a_max: float = param(
        0.0, 'diff_drive: |dv/dt| limit on the command [m/s^2] (0: none)', 0.0, 1e4)
    alpha_max: float = param(
        0.0, 'diff_drive: |dw/dt| limit on the command [rad/s^2] (0: none)', 0.0, 1e5)
    lag_time_constant: float = param(
        0.05, 'diff_drive: first-order lag of the body velocity behind the limited '
        'command [s] (0: none)', 0.0, 10.0)
    vision_rate: float = param(
        45.0, 'pose measurement rate [Hz] (paper: 45 Hz); diff_drive: the odometry rate',
        1.0, 1e4)
    pose_noise_xy: float = param(0.0, 'pose noise standard deviation, x and y [m]', 0.0, 1.0)
    pose_noise_theta: float = param(0.0, 'pose noise standard deviation, theta [rad]',
                                    0.0, 3.2)
    pose_latency: float = param(0.0, 'pose measurement latency [s]', 0.0, 10.0)
    pose_drop: float = param(0.0, 'probability a pose frame is dropped', 0.0, 1.0)
    seed: int = param(0, 'random seed of delay jitter, frame loss and pose noise', 0, 2**31)
    initial_pose: Tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), 'initial pose [x m, y m, theta rad]', length=3)
