"""Parameters of the law: the controller, the reference it is given, the law choice.

Fields are declared with ``config.schema.param``: every field carries its unit in the
description. Values the paper does not give are marked ``[chosen]`` with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
import enum
from typing import Tuple

from vfo_avoid_ros.config.schema import INF, param


class PathTiming(enum.Enum):
    """Where a Path's schedule comes from (the ``path_timing`` parameter)."""

    STAMPS = 'stamps'   # the stamps (they must increase strictly)
    SPEED = 'speed'     # always timed here, the stamps ignored (the first gives the start)
    AUTO = 'auto'       # the stamps when they increase strictly, else timed here


PATH_TIMINGS = tuple(m.value for m in PathTiming)


FREEZE_MODES = ('none', 'jump', 'resume')
TRAJECTORY_TYPES = ('lissajous', 'circle', 'figure_eight', 'line')
OBSTACLE_MOTIONS = ('static', 'constant', 'crossing', 'head_on', 'bounce')
#: the laws the offline simulator can run: the paper's, then the baselines
CONTROLLERS = ('vfo', 'vfo_stop', 'kanayama')


@dataclass(frozen=True)
class ControllerParams:
    """Gains and limits of the VFO+APF controller (paper Sec. 3 and eq. 37-39)."""

    k1: float = param(2.0, 'orientation gain k1 of eq. (8) [1/s]', 1e-6, 1e3)
    kp: float = param(1.0, 'position gain kp of eq. (8) [1/s]', 1e-6, 1e3)
    wheel_radius: float = param(
        0.026, 'wheel radius r_w of eq. (37) [m]; [chosen] MTV3 value not in the paper',
        1e-4, 10.0)
    wheel_base: float = param(
        0.066, 'distance b between the wheels, eq. (37) [m]; [chosen] not in the paper',
        1e-4, 10.0)
    omega_wheel_max: float = param(
        10.0, 'wheel speed limit omega_wmax of eq. (39) [rad/s]', 1e-3, 1e4)
    control_rate: float = param(45.0, 'control loop rate [Hz] (paper: 45 Hz vision rate)',
                                1.0, 1000.0)
    freeze_mode: str = param(
        'jump', 'reference freezing in Gamma (assumption A2): none, jump (the paper) or '
        'resume (the reference clock pauses)', choices=FREEZE_MODES)
    pose_timeout: float = param(
        0.0, 'a pose older than this stops the robot [s]; 0: STALE_FRAMES (3) periods of '
        'pose_rate, so the robot runs blind for a few frames at most', 0.0, 60.0)
    pose_rate: float = param(
        45.0, 'rate of the pose source [Hz] (paper: the 45 Hz vision); sets the automatic '
        'pose_timeout', 0.1, 10000.0)
    goal_tolerance: float = param(
        0.005, 'at the end of a finite reference the robot stops within this distance [m]',
        1e-5, 1.0)
    rest_hold: bool = param(
        False, 'beyond the paper: wherever the reference is at rest (before its start, at '
        'its end, held by the freezing) and the robot within goal_tolerance_xy and '
        'goal_tolerance_yaw of it, send exact zeros; within goal_tolerance_xy only, turn on '
        'the spot to its heading; goal_release times a tolerance releases it (control.rest); '
        'off: only the rest at the end of a finite reference, by goal_tolerance')
    goal_tolerance_xy: float = param(
        0.005, 'position tolerance at rest [m]: the rest hold, and a FollowPath goal succeeds '
        'once the reference has ended and the robot is this close to its final point; '
        '[measured] on the diff-drive plant at 5 mm of noise with goal_release 4 the robot '
        'ends within 1 cm and turns < 0.5 turn (docs/robot.md)', 1e-5, 1.0)
    goal_tolerance_yaw: float = param(
        0.05, 'heading tolerance at rest [rad]: the rest hold and a FollowPath goal; '
        '[chosen] 5 times 0.01 rad of heading noise', 1e-4, 3.2)
    goal_release: float = param(
        4.0, 'rest hold: the robot at rest is released when its error exceeds this many '
        'times a tolerance [1]; [measured] 2 released the robot on 5 mm noise every few '
        'steps (1.0-2.5 turns in place at the goal), 4 does not (docs/robot.md)', 1.0, 100.0)
    goal_settle_time: float = param(
        0.2, 'rest hold: the position counts as within goal_tolerance_xy only after the '
        'error has stayed below it this long [s]: a robot that reaches the point at speed '
        'coasts on by its drive lag, and the fine positioning brings it back; [measured] 0 '
        'left the robot up to 1.2 cm past the end of a Path at 0.2 m/s, 0.2 within 6 mm '
        '(docs/robot.md); 0: at once', 0.0, 10.0)
    h_epsilon: float = param(
        1e-9, 'below this ||h*|| theta_a keeps its previous value, Remark 4.2 [m/s]',
        0.0, 1.0)
    saddle_escape: bool = param(True, 'detect the saddle point of Remark 4.1 and perturb '
                                'the reference to leave it')
    saddle_speed: float = param(
        0.01, 'saddle detection: robot in Gamma with ||h*|| below this [m/s]', 0.0, 10.0)
    saddle_time: float = param(
        0.5, 'saddle detection: condition held for this long [s]', 0.0, 60.0)
    saddle_offset: float = param(
        0.05, 'saddle escape: sideways shift of the held reference [m]', 0.0, 10.0)
    saddle_preempt: bool = param(
        False, 'beyond the paper, against pose noise: apply the saddle escape as soon as the '
        'robot is in Gamma within saddle_offset of the line from the held reference through '
        'the obstacle centre, past the obstacle (a head-on approach), instead of waiting '
        'for ||h*|| < saddle_speed, which the APF stiffness at the rim makes pose noise '
        'defeat (control.saddle)')
    bounded_e_a: bool = param(
        False, 'beyond the paper, against pose noise: whenever |e_a| = |theta_a - theta| '
        'exceeds pi + 0.5 rad, take whole turns off theta_a, so the robot never unwinds '
        'turns that a noisy h* wound into theta_a (control.heading)')
    advance_out_of_d: bool = param(
        True, 'deadlock-free freezing: a held reference inside a zone D, or within 5 cm of '
        'one, moves forward to the first trajectory point 5 cm outside every D (none before '
        'the end: the point farthest out of every D) (beyond the paper; no effect while the '
        'reference keeps 5 cm outside every D)')
    obstacle_velocity: bool = param(
        True, 'moving obstacles: rows [x, y, r, R, vx, vy] are extrapolated to the time of '
        "each pose and the law takes the zones' time derivative (docs/moving_obstacles.md); "
        'false: every list is static at its positions (4-column lists are static anyway)')
    sampled_apf_limit: bool = param(
        False, 'beyond the paper: in Gamma, scale u2 so that the one-sample gain '
        'T kp (1 + n^T H n) of the position loop along the heading stays <= 1 (H: APF '
        'Hessian), removing the chattering that the APF stiffness causes at 45 Hz')
    sampled_theta_a_rate: bool = param(
        False, 'beyond the paper: in Gamma, feed forward the mean rate of theta_a over the '
        'coming control period (theta_a at the pose the command will reach) instead of its '
        'instantaneous derivative, while the robot is aligned (see max_theta_a_step)')
    max_theta_a_step: float = param(
        0.5, 'sampled theta_a rate: used only while |e_a| and the change of theta_a over one '
        'period both stay below this; otherwise the exact derivative is kept [rad]',
        0.0, 3.2)
    delay_compensation: bool = param(
        False, 'predict the pose at the time the command acts (beyond the paper)')
    expected_delay: float = param(
        0.022, 'transport delay assumed by the delay compensation [s]', 0.0, 1.0)
    pose_filter: bool = param(
        False, 'beyond the paper: run the law and the delay compensation on a Kalman '
        'estimate of the pose that fuses the measured poses with the wheel commands sent '
        '(control.pose_filter) instead of the measured pose')
    pose_filter_delay: float = param(
        0.033, 'pose filter: time from sending a wheel command to the motion it causes [s]; '
        '[chosen] the 22 ms transport delay plus the 11 ms time constant of the wheel loops',
        0.0, 1.0)
    pose_filter_process_xy: float = param(
        0.003, 'pose filter: process noise density on x and y, how far the robot drifts '
        'from the commanded motion [m/sqrt(s)]; [chosen] tuned on experiments 1 and 5',
        0.0, 10.0)
    pose_filter_process_theta: float = param(
        0.01, 'pose filter: process noise density on theta [rad/sqrt(s)]; [chosen] tuned '
        'on experiments 1 and 5', 0.0, 100.0)
    pose_filter_process_step: float = param(
        0.01, 'pose filter: uncertainty of the time the drive takes to follow a change of '
        'command; each change adds (this x the change of u2)^2 to the variance along the '
        'heading and (this x the change of u1)^2 to that of theta [s]; [chosen] the model '
        'error of the MTV3 drive at full-speed reversals in experiment 5', 0.0, 1.0)
    pose_filter_noise_xy: float = param(
        0.005, 'pose filter: standard deviation of the measured x and y [m]; [chosen] the '
        'camera noise level of the noise benchmark', 1e-6, 1.0)
    pose_filter_noise_theta: float = param(
        0.01, 'pose filter: standard deviation of the measured theta [rad]; [chosen] as '
        'pose_filter_noise_xy', 1e-6, 3.2)
    pose_filter_gate: float = param(
        16.3, 'pose filter: a pose whose squared Mahalanobis distance from the prediction '
        'exceeds this is not fused; after 5 such poses in a row the next are fused '
        'down-weighted onto the gate, and 5 in a row beyond 10 times the gate restart the '
        'filter; 0: no gating; 16.3 is the 99.9 % point of chi-square with 3 degrees of '
        'freedom', 0.0, 1e6)
    zone_hysteresis: float = param(
        0.0, 'beyond the paper: width of a band centred on each rim R within which the '
        'in-Gamma test that decides the freezing (A2) keeps its previous value, so a noisy '
        'pose cannot toggle it; 0: the paper [m]', 0.0, 0.05)
    robot_radius: float = param(
        0.0, "radius of a circle around the robot's centre that holds its footprint [m]: "
        "added to every obstacle's r and R for the law and the scene checks, so r is the "
        'distance the centre keeps (docs/footprint.md); 0: the robot is a point (the '
        'paper); applies to the obstacle lists that arrive after a change', 0.0, 10.0)
    path_timing: str = param(
        'auto', "where a Path's schedule comes from: 'stamps': its stamps (they must "
        "increase strictly); 'speed': timed here (path_speed, path_accel, "
        'path_lateral_accel and the wheel limit), the stamps ignored; '
        "'auto': the stamps when they increase strictly, else timed here (a planner's "
        'Path, every stamp equal or zero). A Path timed here starts at rest at its first '
        'stamp, else at its header stamp, else when it arrives, and stops at rest at its '
        'end',
        choices=PATH_TIMINGS)
    path_speed: float = param(
        0.1, 'cruise speed of a Path timed here [m/s]; curvature and the wheels may cap it '
        '(control.path_timing)', 1e-3, 100.0)
    path_accel: float = param(
        0.2, 'along-path acceleration of a Path timed here, starting and stopping [m/s^2]',
        1e-3, 100.0)
    path_lateral_accel: float = param(
        0.2, 'lateral acceleration v^2 |kappa| of a Path timed here in its curves [m/s^2]; '
        'the faster wheel is also kept below 80 % of omega_wheel_max', 1e-3, 100.0)


#: the most obstacles a scene (a file, an obstacles message) may hold: the APF sums over
#: all of them at every control step, and the scene checks and figures scale with them
MAX_OBSTACLES = 10_000


@dataclass(frozen=True)
class ScenarioParams:
    """The reference trajectory and the obstacles (published by the scenario node)."""

    trajectory: str = param('lissajous', 'trajectory type', choices=TRAJECTORY_TYPES)
    center: Tuple[float, float] = param((0.0, 0.0), 'trajectory centre [m]', length=2)
    amplitude: Tuple[float, float] = param(
        (0.6, 0.6), 'Lissajous/figure-eight half widths ax, ay; circle radius = ax [m]',
        length=2)
    frequency: Tuple[float, float] = param(
        (0.2, 0.4), 'Lissajous angular frequencies wx, wy; circle and figure eight use wx '
        '[rad/s]', length=2)
    phase: Tuple[float, float] = param((0.0, 0.0), 'phases phi_x, phi_y [rad]', length=2)
    direction: int = param(1, 'motion along (+1) or against (-1) the orientation, sigma_d',
                           -1, 1)
    line_heading: float = param(0.0, 'line trajectory heading [rad]', -10.0, 10.0)
    line_speed: float = param(0.1, 'line trajectory speed [m/s]', 1e-6, 100.0)
    duration: float = param(
        INF, 'trajectory length in time [s]; inf for periodic ones; finite ones end at '
        'rest', 0.0, INF)
    end_ramp: float = param(
        0.0, 'a finite trajectory slows smoothly to rest over its last end_ramp seconds '
        '(a time warp of the curve: same path and heading, deceleration at most pi/2 x speed '
        '/ end_ramp, at rest at duration); 0: it stops at once at duration [s]', 0.0, INF)
    start_time: float = param(0.0, 'clock time at which the trajectory starts [s]', 0.0, INF)
    path_resolution: float = param(
        0.02, 'time step of the published nav_msgs/Path samples [s]', 1e-4, 10.0)
    path_horizon: float = param(
        60.0, 'time span of a periodic trajectory published as a Path [s]', 0.1, 1e5)
    obstacles: Tuple[float, ...] = param(
        (), 'obstacles, 4 values each: x [m], y [m], r [m], R [m]')
    obstacle_motion: str = param(
        'static', "how the obstacles move (docs/moving_obstacles.md): 'static'; 'constant' "
        "at obstacle_velocities; 'crossing' across the trajectory, 'head_on' against it, "
        'both at obstacle_speed and each where its row says when p_d passes closest to '
        "it; 'bounce' at obstacle_velocities, reflected by the walls of obstacle_box",
        choices=OBSTACLE_MOTIONS)
    obstacle_velocities: Tuple[float, ...] = param(
        (), "'constant' and 'bounce': 2 values per obstacle, vx [m/s], vy [m/s]")
    obstacle_speed: float = param(
        0.1, "'crossing' and 'head_on': the obstacles' speed [m/s]", 0.0, 100.0)
    obstacle_box: Tuple[float, ...] = param(
        (-2.0, -2.0, 2.0, 2.0), "'bounce': the box the centres stay in, x_min, y_min, "
        'x_max, y_max [m]', length=4)
    obstacle_rate: float = param(
        10.0, 'rate at which moving obstacles are republished with their current '
        'positions and velocities [Hz]', 0.1, 1000.0)

    def __post_init__(self) -> None:
        if len(self.obstacles) % 4:
            raise ValueError('obstacles needs 4 values per obstacle [x, y, r, R]')
        if len(self.obstacles) > 4 * MAX_OBSTACLES:
            raise ValueError(f'obstacles: {len(self.obstacles) // 4} obstacles, more than '
                             f'the {MAX_OBSTACLES} a scene may hold')
        moves = self.obstacle_motion in ('constant', 'bounce')
        if moves and len(self.obstacle_velocities) != len(self.obstacles) // 2:
            raise ValueError(f'obstacle_motion {self.obstacle_motion!r} needs 2 values of '
                             'obstacle_velocities per obstacle [vx, vy]')
        box = self.obstacle_box
        if not (box[0] < box[2] and box[1] < box[3]):
            raise ValueError('obstacle_box must be [x_min, y_min, x_max, y_max] with '
                             'x_min < x_max and y_min < y_max')
        if self.direction == 0:
            raise ValueError('direction must be +1 or -1')
        if self.end_ramp > 0.0 and not self.end_ramp <= self.duration < INF:
            raise ValueError(f'end_ramp {self.end_ramp:g} s needs a finite duration at least '
                             f'as long, got duration {self.duration:g} s')


@dataclass(frozen=True)
class LawParams:
    """Which law the offline simulator runs, and the baselines' parameters.

    The ``law`` section of an experiment file. Only the ``vfo_avoid`` tools read it; the
    ROS controller node always runs the VFO law.
    """

    controller: str = param(
        'vfo', "the law: 'vfo' the paper's VFO + APF (vfo_controller's parameters); "
        "'vfo_stop' the VFO law without the APF, with the stop-at-obstacle rule; "
        "'kanayama' Kanayama et al. (1990) tracking with the same rule", choices=CONTROLLERS)
    kx: float = param(1.0, 'Kanayama gain K_x on the longitudinal error [1/s]; [chosen] '
                      '= kp', 0.0, 1e3)
    ky: float = param(25.0, 'Kanayama gain K_y on the lateral error [1/m^2]; [chosen]',
                      0.0, 1e5)
    ktheta: float = param(10.0, 'Kanayama gain K_theta on the orientation error [1/m]; '
                          '[chosen] 2 sqrt(K_y): critically damped lateral error', 0.0, 1e4)
    stop_clearance: float = param(
        0.03, 'stop-at-obstacle rule: below this clearance l - r the robot may turn but '
        'not move toward the obstacle [m]; [chosen] 2.5 times the 1.2 cm covered at the '
        'wheel limit in one control period plus the 22 ms delay', 0.0, 10.0)


#: poses missed in a row before the robot is stopped (pose_timeout 0: automatic)
STALE_FRAMES = 3


def effective_pose_timeout(p: ControllerParams) -> float:
    """Return the pose age that stops the robot: pose_timeout, or STALE_FRAMES poses."""
    return p.pose_timeout if p.pose_timeout > 0.0 else STALE_FRAMES / p.pose_rate
