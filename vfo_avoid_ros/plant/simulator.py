"""Offline multi-rate closed loop of Sec. 5: 45 Hz vision and control, 512 Hz drive, delays.

Event order per vision frame (as on the MTV3 set-up, Fig. 5b): the drive runs its PI
loops up to the frame's release time; the frame (captured from the true pose, with noise
and latency as configured) reaches the controller, which computes [omega_R, omega_L]
at once and sends them over the radio link; the link delivers them ``transport_delay``
later, unless the frame is lost. The same controller object runs in the ROS node.
The plant is the experiment's ``plant`` (DriveParams): the MTV3 drive level, or the
generic diff-drive robot of ``plant.diff_drive``, commanded by (v, w) as the controller
node's TwistStamped output carries them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.experiment import Experiment, obstacle_table
from vfo_avoid_ros.config.params import ControllerParams, effective_pose_timeout
from vfo_avoid_ros.control.baselines import make_baseline
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.controller_types import Controller
from vfo_avoid_ros.control.excitation import check_speed
from vfo_avoid_ros.control.footprint import inflate
from vfo_avoid_ros.control.kinematics import integrate_unicycle
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.saddle import SaddleEvent
from vfo_avoid_ros.control.scene import check_moving, check_scene, SceneIssue
from vfo_avoid_ros.control.state_row import rows_to_trace
from vfo_avoid_ros.control.wheels import wheels_to_unicycle
from vfo_avoid_ros.plant.diff_drive import DiffDrive
from vfo_avoid_ros.plant.drive import Mtv3Drive
from vfo_avoid_ros.plant.ground_truth import ClearanceMonitor, TruthSummary
from vfo_avoid_ros.plant.obstacle_motion import ObstacleMotion, scene_motion
from vfo_avoid_ros.plant.vision import VisionSensor


class IdealDrive:
    """A drive that realises every command at once and exactly: no delay, loss or lag."""

    def __init__(self, params: DriveParams) -> None:
        self.params = params
        self._pose = tuple(float(v) for v in params.initial_pose)
        self._time = 0.0
        self._omega = (0.0, 0.0)
        self.monitor: Optional[ClearanceMonitor] = None

    def send_command(self, t: float, omega_r: float, omega_l: float) -> float:
        self.advance_to(t)
        self._omega = (omega_r, omega_l)
        return t

    def advance_to(self, t: float) -> None:
        dt = t - self._time
        if dt > 0.0:
            u1, u2 = wheels_to_unicycle(*self._omega, self.params.wheel_radius,
                                        self.params.wheel_base)
            if self.monitor is not None:   # the arc at the drive rate, for the ground truth
                n = max(1, int(round(dt * self.params.drive_rate)))
                points = [integrate_unicycle(*self._pose, u1, u2, dt * (j + 1) / n)
                          for j in range(n)]
                self.monitor.observe(self._time, dt / n, [q[0] for q in points],
                                     [q[1] for q in points])
            self._pose = integrate_unicycle(*self._pose, u1, u2, dt)
            self._time = t

    @property
    def pose(self) -> Tuple[float, float, float]:
        return self._pose


@dataclass
class SimResult:
    """Time series of one run (one row per control step) and what happened."""

    trace: Dict[str, np.ndarray]
    true_pose: np.ndarray           # (N, 4): t, x, y, theta: the true pose each row measured
    obstacles: np.ndarray           # (M, 4)
    truth: TruthSummary             # true clearance and Delta entries at the drive rate
    issues: List[SceneIssue] = field(default_factory=list)
    saddle_events: List[SaddleEvent] = field(default_factory=list)
    frames_sent: int = 0
    frames_lost: int = 0
    motion: Optional[ObstacleMotion] = None   # the obstacles' true motion (None: static)


def build_controller(experiment: Experiment, horizon: Optional[float] = None) -> Controller:
    """Build a controller configured with the experiment's gains, reference and obstacles.

    ``horizon`` (default: the experiment's duration) is the span over which a reference
    without a common period must keep moving (control.excitation.check_speed).

    The VfoController, or the baseline of ``control.baselines`` that the experiment's
    ``law.controller`` names.
    """
    controller: Controller
    if experiment.law.controller == 'vfo':
        controller = VfoController(experiment.controller)
    else:
        controller = make_baseline(experiment.law, experiment.controller)
    motion = scene_motion(experiment.scenario)
    if motion is None:
        controller.set_obstacles(inflate(obstacle_table(experiment.scenario),
                                         experiment.controller.robot_radius))
    else:
        send_obstacles(controller, motion, 0.0, experiment.controller.robot_radius)
    span = experiment.duration if horizon is None else horizon
    controller.set_reference(make_reference(experiment.scenario, span),
                             experiment.scenario.start_time)
    return controller


def send_obstacles(controller: Controller, motion: ObstacleMotion, t: float,
                   robot_radius: float) -> None:
    """Give the controller the obstacles as a perception node sees them at time t.

    Rows [x, y, r, R, vx, vy] valid at t to the VFO controller; a baseline takes the
    positions only.
    """
    rows = inflate(motion.rows(t), robot_radius)
    if isinstance(controller, VfoController):
        controller.set_obstacles(rows, t)
    else:
        controller.set_obstacles(rows[:, :4])


def scene_issues(experiment: Experiment, controller: Controller,
                 duration: float) -> List[SceneIssue]:
    """Run the scene checks of control.scene for an experiment and its configured controller."""
    c, d = experiment.controller, experiment.drive
    if controller.schedule is None:
        raise ValueError('the controller has no reference: give it one (set_reference)')
    reference = controller.schedule.reference
    issues = check_scene(controller.obstacles, reference, d.initial_pose,
                         c.omega_wheel_max, c.wheel_radius, d.vision_rate, d.transport_delay,
                         horizon=duration, pose_timeout=effective_pose_timeout(c))
    motion = scene_motion(experiment.scenario)
    if motion is not None:
        issues += check_moving(controller.obstacles, motion.speeds(),
                               c.omega_wheel_max * c.wheel_radius,
                               d.transport_delay + d.pose_latency + 1.0 / d.vision_rate)
    try:
        return issues + check_speed(reference, duration)
    except ValueError as err:   # the reference stops within the run
        return issues + [SceneIssue('error', 'PE', str(err))]


def make_drive(params: DriveParams) -> Union[Mtv3Drive, DiffDrive]:
    """Return the plant that ``params.plant`` names, at rest at its initial pose."""
    return DiffDrive(params) if params.plant == 'diff_drive' else Mtv3Drive(params)


def command_input(drive: Any, controller: ControllerParams) -> Callable[[float, float, float],
                                                                        Any]:
    """Return how a wheel-speed command (t, omega_R, omega_L) reaches ``drive``.

    The diff-drive robot takes (v, w): the wheel speeds mapped by eq. (37) with the
    controller's wheel geometry, exactly as the controller node fills its TwistStamped
    (``command_output: twist``). Every other drive takes the wheel speeds.
    """
    if not isinstance(drive, DiffDrive):
        return drive.send_command
    radius, base = controller.wheel_radius, controller.wheel_base

    def send(t: float, omega_r: float, omega_l: float) -> Optional[float]:
        w, v = wheels_to_unicycle(omega_r, omega_l, radius, base)
        return drive.send_twist(t, v, w)
    return send


def simulate(experiment: Experiment, duration: Optional[float] = None, ideal: bool = False,
             progress: Optional[Callable[[float], None]] = None,
             controller: Optional[Controller] = None) -> SimResult:
    """Run the closed loop for ``duration`` seconds (default: the experiment's).

    ``ideal`` replaces the plant (``make_drive``) by :class:`IdealDrive` (the paper's theory: no
    delay, no motor dynamics). ``progress`` is called with the simulated time now and
    then (for a progress bar). ``controller`` replaces the one ``build_controller``
    makes: a ``control.controller_types.Controller``, configured with the experiment's
    reference and obstacles.
    """
    T = experiment.duration if duration is None else float(duration)
    controller = build_controller(experiment, T) if controller is None else controller
    issues = scene_issues(experiment, controller, T)
    drive = IdealDrive(experiment.drive) if ideal else make_drive(experiment.drive)
    send = command_input(drive, experiment.controller)
    vision = VisionSensor(experiment.drive)
    monitor = ClearanceMonitor(obstacle_table(experiment.scenario))   # centre to true r
    motion = scene_motion(experiment.scenario)
    if motion is not None:
        monitor.set_motion(motion)
    period = 1.0 / experiment.scenario.obstacle_rate
    next_list = period   # the list of t = 0 is the controller's already
    drive.monitor = monitor
    rows: List[tuple] = []
    truth: List[tuple] = []
    step = controller.step
    between_steps = controller.between_steps
    next_report = 1.0
    while True:
        t = vision.next_event_time()
        if t > T + 1e-9:
            break
        drive.advance_to(t)
        true = drive.pose
        if motion is not None and t >= next_list:   # the list republished, as it is now
            send_obstacles(controller, motion, t, experiment.controller.robot_radius)
            next_list += period * max(1.0, float(np.floor((t - next_list) / period)) + 1.0)
        for m in vision.poll(t, true):
            out = step(m.stamp, m.x, m.y, m.theta, t)
            send(t, out.omega_R, out.omega_L)
            between_steps()
            rows.append(out.row)
            truth.append((m.stamp,) + m.true)
        if progress is not None and t >= next_report:
            progress(t)
            next_report += 1.0
    link = getattr(drive, 'link', None)
    return SimResult(
        trace=rows_to_trace(rows), true_pose=np.asarray(truth, dtype=float).reshape(-1, 4),
        obstacles=obstacle_table(experiment.scenario), truth=monitor.summary(), issues=issues,
        saddle_events=list(controller.saddle_events),
        frames_sent=getattr(link, 'sent', len(rows)), frames_lost=getattr(link, 'lost', 0),
        motion=motion)
