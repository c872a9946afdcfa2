"""One control step of the VFO+APF controller, from a measured pose to wheel commands.

This is the object both the offline simulator and the ROS controller node call: it owns
the controller's state (the previous theta_a, the unwrapped orientation, the reference
schedule of A2, the saddle-point escape) and turns each pose into saturated wheel speeds
[omega_R, omega_L] (eq. 37-39) plus the row of quantities in ``trace.STATE_FIELDS``.
Anything the law cannot handle (no reference, a non-finite pose, the robot inside Delta
where the APF is undefined) yields exact zeros with ``stopped`` set and a reason.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional, Tuple

import numpy as np

from vfo_avoid_ros.control.angles import unwrap_towards
from vfo_avoid_ros.control.apf import ApfTerms, Obstacles, apf_terms
from vfo_avoid_ros.control.freeze import ReferenceSchedule, ScheduledSample
from vfo_avoid_ros.control.kinematics import integrate_unicycle
from vfo_avoid_ros.control.params import ControllerParams
from vfo_avoid_ros.control.predictor import DelayPredictor
from vfo_avoid_ros.control.reference_types import Reference, ReferenceSample
from vfo_avoid_ros.control.saddle import SaddleEscape
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.control.vfo import VfoOutput, sampled_gain_factor, vfo_law
from vfo_avoid_ros.control.wheels import scale_wheels, unicycle_to_wheels, wheels_to_unicycle

NAN = float('nan')


@dataclass(frozen=True, slots=True)
class ControlOutput:
    """Wheel commands of one step, the state row and why the robot was stopped, if so."""

    omega_R: float
    omega_L: float
    row: Tuple[float, ...]
    reason: Optional[str] = None

    @property
    def stopped(self) -> bool:
        return self.reason is not None


class VfoController:
    """The VFO tracking controller with APF obstacle avoidance (paper Sec. 3 and 5)."""

    def __init__(self, params: ControllerParams) -> None:
        self.params = params
        self.obstacles = Obstacles.empty()
        self.schedule: Optional[ReferenceSchedule] = None
        self.saddle = SaddleEscape()
        self.predictor = DelayPredictor(params.expected_delay, params.wheel_radius,
                                        params.wheel_base)  # configured by set_params
        self._theta_a: Optional[float] = None
        self._theta: Optional[float] = None
        self._at_goal = False
        self.set_params(params)

    # -- configuration -------------------------------------------------------------------
    def set_params(self, params: ControllerParams) -> None:
        """Apply new gains and limits; the controller state is kept (live retuning)."""
        self.params = params
        self.saddle.speed = params.saddle_speed
        self.saddle.hold_time = params.saddle_time
        self.saddle.offset = params.saddle_offset
        self.saddle.enabled = params.saddle_escape
        self._configure_schedule()
        self.predictor.delay = params.expected_delay
        # keep every command that can still act on the oldest pose the law accepts
        self.predictor.history = max(2.0, params.pose_timeout + params.expected_delay + 0.5)
        self.predictor.wheel_radius = params.wheel_radius
        self.predictor.wheel_base = params.wheel_base

    def set_reference(self, reference: Reference, start_time: float = 0.0) -> None:
        """Track a reference whose time 0 is clock time ``start_time``.

        A later call continues the same schedule (see ReferenceSchedule.retarget).
        """
        if self.schedule is None:
            self.schedule = ReferenceSchedule(reference, start_time, self.params.freeze_mode)
        else:
            self.schedule.retarget(reference, start_time)
        self._at_goal = False
        self._configure_schedule()

    def _configure_schedule(self) -> None:
        if self.schedule is not None:
            self.schedule.mode = self.params.freeze_mode
            self.schedule.obstacles = (self.obstacles if self.params.advance_out_of_d
                                       else None)

    def set_obstacles(self, obstacles: np.ndarray) -> None:
        """Replace the obstacle list by an (M, 4) array of rows [x, y, r, R]."""
        self.obstacles = Obstacles.from_array(obstacles)
        self._configure_schedule()

    # -- the step ------------------------------------------------------------------------
    def zero(self, t: float, pose: Tuple[float, float, float], reason: str,
             in_delta: bool = False) -> ControlOutput:
        """An exact zero command with a state row that says why."""
        row = [NAN] * len(STATE_FIELDS)
        row[0] = t
        row[1:4] = pose
        for name, value in (('omega_R', 0.0), ('omega_L', 0.0), ('s', 1.0),
                            ('omega_R_cmd', 0.0), ('omega_L_cmd', 0.0), ('u1', 0.0),
                            ('u2', 0.0), ('in_delta', float(in_delta)), ('stopped', 1.0)):
            row[STATE_FIELDS.index(name)] = value
        return ControlOutput(0.0, 0.0, tuple(row), reason)

    def _predicted(self, t: float, pose: Tuple[float, float, float], t_law: float,
                   apf: ApfTerms) -> Tuple[float, float, float, ApfTerms]:
        """The pose predicted for t_law and its APF terms (the measured ones if the
        prediction falls inside Delta, where the APF is undefined)."""
        x, y, theta = self.predictor.predict(t, pose, t_law)
        predicted = apf_terms(x, y, self.obstacles)
        if predicted.in_delta:
            return (*pose, apf)
        return x, y, theta, predicted

    def _mean_theta_a_rate(self, law: VfoOutput, x: float, y: float, theta: float,
                           ref: ReferenceSample, scheduled: ScheduledSample,
                           factor: float) -> VfoOutput:
        """The law with d(theta_a)/dt replaced by theta_a's mean rate over one period.

        Beyond the paper. Next to an obstacle theta_a turns so fast that its derivative at
        the sampling instant is a poor feed-forward for the whole period the command is
        held, and the 45 Hz loop chatters. The command is rolled over one period T with
        the kinematics (1) (wheel speeds scaled by eq. 38-39), theta_a is evaluated at the
        pose reached against the reference of that time, and u1 = k1 e_a + (theta_a(t + T)
        - theta_a(t)) / T. The rollout only represents the coming motion while the robot is
        aligned with theta_a: where |e_a|, or the turn of theta_a over the period (h*
        flipping near ||h*|| = 0, Remark 4.2), exceeds ``max_theta_a_step`` the exact
        derivative is kept (without this guard 10 % of random scenes ended circling in
        Gamma). As T -> 0 this is the paper's law.
        """
        p = self.params
        period = 1.0 / p.control_rate
        wR, wL = unicycle_to_wheels(law.u1, law.u2, p.wheel_radius, p.wheel_base)
        cR, cL, _ = scale_wheels(wR, wL, p.omega_wheel_max)
        u1, u2 = wheels_to_unicycle(cR, cL, p.wheel_radius, p.wheel_base)
        nx, ny, nth = integrate_unicycle(x, y, theta, u1, u2, period)
        apf = apf_terms(nx, ny, self.obstacles)
        if apf.in_delta:
            return law
        nref = ref
        if not scheduled.frozen:
            nref = self.schedule.reference.sample(scheduled.tau + period)
            nref = nref.shifted(ref.x - scheduled.sample.x, ref.y - scheduled.sample.y)
        ahead = vfo_law(nx, ny, nth, nref, apf, p.k1, p.kp, law.theta_a, p.h_epsilon, factor)
        step = ahead.theta_a - law.theta_a
        if abs(step) > p.max_theta_a_step or abs(law.e_a) > p.max_theta_a_step:
            return law
        rate = step / period
        return law._replace(dtheta_a=rate, u1=p.k1 * law.e_a + rate)

    def step(self, t: float, x: float, y: float, theta: float,
             now: Optional[float] = None) -> ControlOutput:
        """Compute the wheel commands for the pose (x, y, theta) measured at time t.

        ``now`` is the time the command is computed and sent (default: t). With
        ``delay_compensation`` the law is evaluated at the pose predicted for
        now + expected_delay, the time the command will act (core.predictor), and every
        command sent, zeros included, goes into the predictor's history.
        """
        now = t if now is None else now
        out = self._step(t, x, y, theta, now)
        if self.params.delay_compensation:
            self.predictor.record(now, out.omega_R, out.omega_L)
        return out

    def _step(self, t: float, x: float, y: float, theta: float, now: float) -> ControlOutput:
        """One step; with delay compensation the row holds the measured pose and the
        error of the predicted one (the error expected when the command acts)."""
        pose = (x, y, theta)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
            return self.zero(t, pose, 'non-finite pose')
        if self.schedule is None:
            return self.zero(t, pose, 'no reference')
        p = self.params
        apf = apf_terms(x, y, self.obstacles)
        if apf.in_delta:
            return self.zero(t, pose, 'robot inside an obstacle collision area Delta',
                             in_delta=True)
        t_law = t
        if p.delay_compensation:
            t_law = now + p.expected_delay
            x, y, theta, apf = self._predicted(t, pose, t_law, apf)
        theta_c = unwrap_towards(theta, self._theta)
        scheduled = self.schedule(t_law, apf.in_gamma)
        ref = scheduled.sample
        active = None
        if apf.in_gamma:
            i = int(apf.active[0])
            active = (i, float(self.obstacles.x[i]), float(self.obstacles.y[i]))
        factor = 1.0
        if p.sampled_apf_limit and apf.in_gamma:
            factor = sampled_gain_factor(theta_c, apf, p.kp, 1.0 / p.control_rate)
        law = vfo_law(x, y, theta_c, ref, apf, p.k1, p.kp, self._theta_a, p.h_epsilon, factor)
        ox, oy = self.saddle.update(t_law, x, y, apf.in_gamma, law.h_norm, active, ref.x, ref.y)
        if ox or oy:
            ref = ref.shifted(ox, oy)
            law = vfo_law(x, y, theta_c, ref, apf, p.k1, p.kp, self._theta_a, p.h_epsilon,
                          factor)
        if p.sampled_theta_a_rate and apf.in_gamma:
            law = self._mean_theta_a_rate(law, x, y, theta_c, ref, scheduled, factor)
        u1, u2 = law.u1, law.u2
        reason = None
        if scheduled.finished and not scheduled.frozen:
            # End of a finite reference: come to rest at the final point (hysteresis 2x).
            e_norm = math.hypot(law.ex, law.ey)
            limit = p.goal_tolerance * (2.0 if self._at_goal else 1.0)
            self._at_goal = e_norm < limit
            if self._at_goal:
                u1 = u2 = 0.0
                reason = 'reference finished: at the final point'
        wR, wL = unicycle_to_wheels(u1, u2, p.wheel_radius, p.wheel_base)
        cR, cL, s = scale_wheels(wR, wL, p.omega_wheel_max)
        if not (math.isfinite(cR) and math.isfinite(cL)):
            return self.zero(t, pose, 'non-finite control')
        self._theta = theta_c
        self._theta_a = law.theta_a
        w_norm = math.hypot(apf.wx, apf.wy)
        row = (t, *pose, ref.x, ref.y, ref.theta, law.ex, law.ey, law.e_theta,
               law.e_a, law.theta_a, law.dtheta_a, u1, u2, wR, wL, s, cR, cL, apf.wx,
               apf.wy, w_norm, float(apf.in_gamma), 0.0, float(scheduled.frozen),
               float(self.saddle.active), float(reason is not None))
        return ControlOutput(cR, cL, row, reason)
