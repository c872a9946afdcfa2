"""Classic baselines for comparison campaigns (beyond the paper), same interface as the VFO.

``kanayama``: the tracking law of Kanayama, Kimura, Miyazaki and Noguchi, "A stable
tracking control method for an autonomous mobile robot" (ICRA 1990). With the error in
the robot frame

    x_e =  cos(theta) (x_d - x) + sin(theta) (y_d - y)
    y_e = -sin(theta) (x_d - x) + cos(theta) (y_d - y),     theta_e = theta_d - theta,

the commands are u2 = v_r cos(theta_e) + K_x x_e and
u1 = w_r + v_r K_y y_e + |v_r| K_theta sin(theta_e), with v_r = u_2d and w_r = u_1d of the
reference. For v_r > 0 this is the original law. The |v_r| makes it track the backward
references of Definition 1 (sigma_d = -1) too: with the original's Lyapunov function
V = (x_e^2 + y_e^2) / 2 + (1 - cos theta_e) / K_y, one gets
dV/dt = -K_x x_e^2 - |v_r| K_theta sin^2(theta_e) / K_y for either sign of v_r.

``vfo_stop``: the paper's VFO tracking law (eq. 8-12, ``vfo_controller``'s gains) without
the APF. The law is given no obstacles, so there is no w, no freezing and no saddle escape.

Neither law knows about obstacles. Both get the same stop-at-obstacle rule, the classic
safety stop. When the measured clearance l_i - r_i to an obstacle is at most
``stop_clearance`` and the commanded motion closes in on that obstacle (u2 along the
heading has a component toward its centre), u2 is set to zero; turning stays allowed.
Inside Delta the command is an exact zero, as the VFO controller's is. Both use the same
wheel map and scaling (eq. 37-39) as ``controller.VfoController`` and emit the same state
row (``state_row.STATE_FIELDS``). Columns a law does not have (e_a, theta_a, its rate) are
NaN, w is zero, and the reference is never frozen.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple

import numpy as np
from vfo_avoid_ros.config.params import ControllerParams, CONTROLLERS, LawParams
from vfo_avoid_ros.control.angles import wrap
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.controller import ControlOutput, VfoController, zero_output
from vfo_avoid_ros.control.freeze import ReferenceSchedule
from vfo_avoid_ros.control.reference_types import Reference
from vfo_avoid_ros.control.saddle import SaddleEvent
from vfo_avoid_ros.control.state_row import FIELD_INDEX, STATE_FIELDS
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.control.wheels import scale_wheels, unicycle_to_wheels
from vfo_avoid_ros.control.zones import in_delta, in_gamma

NAN = float('nan')


def stop_at_obstacle(x: float, y: float, theta: float, u2: float, obstacles: Obstacles,
                     clearance: float) -> Tuple[float, bool, bool]:
    """Return (u2, held, in_gamma): u2 zeroed when it closes in on a near obstacle.

    ``held``: the rule set u2 to zero. ``in_gamma``: p lies in Gamma of some obstacle
    (for the state row).
    """
    if len(obstacles) == 0:
        return u2, False, False
    dist = obstacles.distances(x, y)
    gamma = bool(np.any(in_gamma(dist, obstacles.r, obstacles.R)))
    near = np.flatnonzero(dist - obstacles.r <= clearance)
    if u2 == 0.0 or near.size == 0:
        return u2, False, gamma
    hx, hy = u2 * math.cos(theta), u2 * math.sin(theta)
    for i in near.tolist():
        if hx * (obstacles.x[i] - x) + hy * (obstacles.y[i] - y) > 0.0:
            return 0.0, True, gamma
    return u2, False, gamma


class _Baseline:
    """What both baselines share: the obstacles, the reference, the rule, the wheels."""

    def __init__(self, params: ControllerParams, law: LawParams) -> None:
        self.params = params
        self.law = law
        self.obstacles = Obstacles.empty()
        self.schedule: Optional[ReferenceSchedule] = None
        self.held_steps = 0   # steps at which the stop-at-obstacle rule held u2 at zero

    def set_obstacles(self, obstacles: np.ndarray) -> None:
        """Replace the obstacle list by an (M, 4) array of rows [x, y, r, R]."""
        self.obstacles = Obstacles.from_array(obstacles)

    def set_reference(self, reference: Reference, start_time: float = 0.0) -> None:
        """Track a reference whose time 0 is clock time ``start_time`` (never frozen)."""
        self.schedule = ReferenceSchedule(reference, start_time, 'none')

    def zero(self, t: float, pose: Tuple[float, float, float], reason: StopReason,
             detail: str = '') -> ControlOutput:
        """Return an exact zero command with a state row that says why."""
        return zero_output(t, pose, reason, detail)

    def between_steps(self) -> None:
        """Prepare the next step: nothing to do (no APF screening)."""

    @property
    def saddle_events(self) -> Sequence[SaddleEvent]:
        """Return the saddle-point stays: none (no APF, no saddle escape)."""
        return ()

    def _guarded(self, t: float, pose: Tuple[float, float, float]) -> Optional[ControlOutput]:
        """Return the zero command the pose calls for (no pose, no reference, Delta)."""
        x, y, theta = pose
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
            return self.zero(t, pose, StopReason.NON_FINITE_POSE)
        if self.schedule is None:
            return self.zero(t, pose, StopReason.NO_REFERENCE)
        if len(self.obstacles) and np.any(in_delta(self.obstacles.distances(x, y),
                                                   self.obstacles.r)):
            return self.zero(t, pose, StopReason.IN_DELTA)
        return None

    def _wheels(self, t: float, pose: Tuple[float, float, float], u1: float,
                u2: float) -> Tuple[list, float, float]:
        """Apply the rule and eq. (37-39); return the row (partly filled) and the commands."""
        p = self.params
        u2, held, gamma = stop_at_obstacle(*pose, u2, self.obstacles,
                                           self.law.stop_clearance)
        self.held_steps += held
        wR, wL = unicycle_to_wheels(u1, u2, p.wheel_radius, p.wheel_base)      # eq. (37)
        cR, cL, s = scale_wheels(wR, wL, p.omega_wheel_max)                    # eq. (38-39)
        row = [NAN] * len(STATE_FIELDS)
        row[0] = t
        row[1:4] = pose
        for name, value in (('u1', u1), ('u2', u2), ('omega_R', wR), ('omega_L', wL),
                            ('s', s), ('omega_R_cmd', cR), ('omega_L_cmd', cL),
                            ('wx', 0.0), ('wy', 0.0), ('w_norm', 0.0),
                            ('in_gamma', float(gamma)), ('in_delta', 0.0), ('frozen', 0.0),
                            ('saddle', 0.0), ('stopped', 0.0)):
            row[FIELD_INDEX[name]] = value
        return row, cR, cL


class KanayamaController(_Baseline):
    """Kanayama et al. (1990) tracking with the stop-at-obstacle rule."""

    def step(self, t: float, x: float, y: float, theta: float,
             now: Optional[float] = None) -> ControlOutput:
        """Compute the wheel commands for the pose (x, y, theta) measured at time t."""
        pose = (x, y, theta)
        stop = self._guarded(t, pose)
        if stop is not None:
            return stop
        law = self.law
        ref = self.schedule.nominal(t)
        dx, dy = ref.x - x, ref.y - y
        c, s = math.cos(theta), math.sin(theta)
        xe, ye = c * dx + s * dy, -s * dx + c * dy
        e_theta = wrap(ref.theta - theta)
        vr, wr = ref.u2d, ref.u1d
        u2 = vr * math.cos(e_theta) + law.kx * xe
        u1 = wr + vr * law.ky * ye + abs(vr) * law.ktheta * math.sin(e_theta)
        row, cR, cL = self._wheels(t, pose, u1, u2)
        for name, value in (('xd', ref.x), ('yd', ref.y), ('thetad', ref.theta),
                            ('ex', dx), ('ey', dy), ('e_theta', e_theta),
                            ('xd_nominal', ref.x), ('yd_nominal', ref.y),
                            ('xd_held', ref.x), ('yd_held', ref.y),
                            ('x_law', x), ('y_law', y), ('theta_law', theta)):
            row[FIELD_INDEX[name]] = value
        return ControlOutput(cR, cL, tuple(row), None)


class VfoStopController(_Baseline):
    """The VFO law without the APF, with the stop-at-obstacle rule."""

    def __init__(self, params: ControllerParams, law: LawParams) -> None:
        super().__init__(params, law)
        self.vfo = VfoController(params)   # never given the obstacles

    def set_reference(self, reference: Reference, start_time: float = 0.0) -> None:
        """Track a reference whose time 0 is clock time ``start_time``."""
        super().set_reference(reference, start_time)
        self.vfo.set_reference(reference, start_time)

    def step(self, t: float, x: float, y: float, theta: float,
             now: Optional[float] = None) -> ControlOutput:
        """Compute the wheel commands for the pose (x, y, theta) measured at time t."""
        now = t if now is None else now
        pose = (x, y, theta)
        out = self._guarded(t, pose)
        if out is None:
            out = self._vfo_step(t, pose, now)
        # the predictor (delay compensation) must know the command really sent
        self.vfo.delay.record(now, out.omega_R, out.omega_L)
        return out

    def _vfo_step(self, t: float, pose: Tuple[float, float, float],
                  now: float) -> ControlOutput:
        law = self.vfo._step(t, *pose, now)   # the step without its predictor record
        if law.stopped:
            return law
        u1, u2 = law.row[FIELD_INDEX['u1']], law.row[FIELD_INDEX['u2']]
        row, cR, cL = self._wheels(t, pose, u1, u2)
        keep = ('xd', 'yd', 'thetad', 'ex', 'ey', 'e_theta', 'e_a', 'theta_a', 'dtheta_a',
                'xd_nominal', 'yd_nominal', 'xd_held', 'yd_held', 'x_law', 'y_law',
                'theta_law')
        for name in keep:
            row[FIELD_INDEX[name]] = law.row[FIELD_INDEX[name]]
        return ControlOutput(cR, cL, tuple(row), None)


def make_baseline(law: LawParams, params: ControllerParams) -> _Baseline:
    """Return the baseline controller ``law.controller`` names (not 'vfo')."""
    if law.controller == 'kanayama':
        return KanayamaController(params, law)
    if law.controller == 'vfo_stop':
        return VfoStopController(params, law)
    raise ValueError(f'no baseline controller {law.controller!r}; the baselines are '
                     f'{list(CONTROLLERS[1:])}')
