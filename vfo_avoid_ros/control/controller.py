"""One control step of the VFO+APF controller, from a measured pose to wheel commands.

This is the object both the offline simulator and the ROS controller node call: it owns
the controller's state (the previous theta_a, the unwrapped orientation, the reference
schedule of A2, the saddle-point escape) and turns each pose into saturated wheel speeds
[omega_R, omega_L] (eq. 37-39) plus the row of quantities in ``state_row.STATE_FIELDS``.
Anything the law cannot handle (no reference, a non-finite pose, the robot inside Delta
where the APF is undefined) yields exact zeros with ``stopped`` set and a reason
(``stop_reason.StopReason``).

The step is the paper's chain: APF terms (eq. 10), the reference as scheduled by the
freezing (A2), the VFO law (eq. 8-12), the saddle escape (Remark 4.1), the wheel map and
scaling (eq. 37-39). The options beyond the paper enter through named hooks, each a small
object of its own module that returns its input unchanged while disabled; the stateless
ones are not even asked while their option (``ControllerParams``) is off, so an option
that is off costs the step one test:
``pose_filter`` (``pose_filter.PoseFilter``: the estimated pose the law and the delay
compensation use, fusing the measured poses with the commands sent), ``delay``
(``predictor.DelayCompensation``: when and where the law is evaluated), ``gamma``
(``zones.GammaLatch``: the in-Gamma test that decides the freezing, with hysteresis on
the rim), ``apf_limit`` (``sampled.SampledApfLimit``: a factor on u2), ``theta_a_rate``
(``sampled.SampledThetaARate``: the feed-forward of theta_a) and the schedule's
``advance`` (``advance.AdvanceOutOfD``: deadlock-free freezing), ``heading``
(``heading.HeadingBound``: at most half a turn to go) and ``rest`` (``rest.RestHold``: the
goal tolerance; with ``rest_hold`` wherever the reference rests). The pose filter and the
delay compensation share one command history (``delay.predictor``).
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np
from vfo_avoid_ros.config.params import ControllerParams, effective_pose_timeout
from vfo_avoid_ros.control.angles import unwrap_towards
from vfo_avoid_ros.control.apf import apf_terms, ApfTerms, Obstacles
from vfo_avoid_ros.control.freeze import ReferenceSchedule, ScheduledSample
from vfo_avoid_ros.control.heading import HeadingBound
from vfo_avoid_ros.control.moving import MovingObstacles
from vfo_avoid_ros.control.pose_filter import PoseFilter
from vfo_avoid_ros.control.predictor import DelayCompensation
from vfo_avoid_ros.control.records import record
from vfo_avoid_ros.control.reference_types import Reference, ReferenceSample
from vfo_avoid_ros.control.rest import at_rest, Rest, RestHold
from vfo_avoid_ros.control.saddle import SaddleEscape, SaddleEvent
from vfo_avoid_ros.control.sampled import SampledApfLimit, SampledThetaARate
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.control.stop_reason import reason_text, StopReason
from vfo_avoid_ros.control.vfo import vfo_law, VfoOutput
from vfo_avoid_ros.control.wheels import scale_wheels, unicycle_to_wheels
from vfo_avoid_ros.control.zones import GammaLatch

NAN = float('nan')


class ControlOutput(NamedTuple):
    """Wheel commands of one step, the state row and why the robot was stopped, if so.

    ``detail``: the value a reason carries (the error of a failed step), else ''.
    A NamedTuple: immutable, and made at every step for the cost of a tuple.
    """

    omega_R: float
    omega_L: float
    row: Tuple[float, ...]
    reason: Optional[StopReason] = None
    detail: str = ''

    @property
    def stopped(self) -> bool:
        return self.reason is not None

    @property
    def reason_text(self) -> str:
        """Return the written form of the reason ('' while running)."""
        return reason_text(self.reason, self.detail)


def zero_output(t: float, pose: Tuple[float, float, float], reason: StopReason,
                detail: str = '') -> ControlOutput:
    """Return an exact zero command with a state row that says why (any controller).

    The row's in_delta flag is set when the reason is StopReason.IN_DELTA.
    """
    in_delta = reason is StopReason.IN_DELTA
    row = [NAN] * len(STATE_FIELDS)
    row[0] = t
    row[1:4] = pose
    for name, value in (('omega_R', 0.0), ('omega_L', 0.0), ('s', 1.0),
                        ('omega_R_cmd', 0.0), ('omega_L_cmd', 0.0), ('u1', 0.0),
                        ('u2', 0.0), ('in_delta', float(in_delta)), ('stopped', 1.0)):
        row[STATE_FIELDS.index(name)] = value
    return ControlOutput(0.0, 0.0, tuple(row), reason, detail)


def look_ahead(reference: Reference, scheduled: ScheduledSample,
               ref: ReferenceSample) -> Callable[[float], ReferenceSample]:
    """Return the reference ``dt`` ahead of ``ref`` (held: ``ref``; shifted like ``ref``).

    ``scheduled``: the schedule's sample of ``reference`` at this step; ``ref``: the
    sample the law tracks (shifted by the saddle escape).
    """
    def ahead(dt: float) -> ReferenceSample:
        if scheduled.frozen:
            return ref
        later = reference.sample(scheduled.tau + dt)
        return later.shifted(ref.x - scheduled.sample.x, ref.y - scheduled.sample.y)
    return ahead


def goal_stop(rest: RestHold, p: ControllerParams, saddle_active: bool, t: float,
              theta: float, law: VfoOutput,
              scheduled: ScheduledSample) -> Tuple[float, float, Optional[StopReason]]:
    """Return (u1, u2, reason): the law's command, or the rest hold's (control.rest).

    At the end of a finite reference, rest at its final point (hysteresis 2x on
    goal_tolerance). With ``rest_hold`` the same wherever the reference is at rest
    (before its start, at its end, held; not while ``saddle_active``), with
    goal_tolerance_xy and goal_tolerance_yaw, positioning along the heading near it.
    """
    goal = scheduled.finished and not scheduled.frozen
    if p.rest_hold:
        resting = at_rest(scheduled.sample) and not saddle_active
    else:
        resting = goal
    if not resting:   # as rest.update(False, ...) decides, without the error it needs
        rest.reset()
        return law.u1, law.u2, None
    # a point beside the robot is left to the law at the goal only: held by the
    # freezing, the robot is in Gamma and the fine positioning turned less there
    # (the noisy Monte-Carlo of issue 23 item 7: 0.08 against 0.57 turns)
    across = law.ey * math.cos(theta) - law.ex * math.sin(theta) if goal else 0.0
    decision = rest.update(resting, math.hypot(law.ex, law.ey), law.e_theta, t, across)
    if decision is Rest.RUN:
        return law.u1, law.u2, None
    if decision is Rest.HOLD:
        return 0.0, 0.0, StopReason.GOAL_REACHED if goal else StopReason.AT_REST
    return (p.k1 * law.e_theta,                                            # Rest.ALIGN
            p.kp * (law.ex * math.cos(theta) + law.ey * math.sin(theta)), None)


class VfoController:
    """The VFO tracking controller with APF obstacle avoidance (paper Sec. 3 and 5)."""

    def __init__(self, params: ControllerParams) -> None:
        self.params = params
        self.obstacles = Obstacles.empty()
        self.motion = MovingObstacles.static(self.obstacles)   # the zones over time
        self.schedule: Optional[ReferenceSchedule] = None
        self.saddle = SaddleEscape()
        # beyond the paper, each configured by set_params
        self.delay = DelayCompensation(params.delay_compensation, params.expected_delay,
                                       params.wheel_radius, params.wheel_base)
        self.pose_filter = PoseFilter(self.delay.predictor)   # shares the command history
        self.gamma = GammaLatch()
        self.apf_limit = SampledApfLimit()
        self.theta_a_rate = SampledThetaARate()
        self.heading = HeadingBound()
        self._theta_a: Optional[float] = None
        self._theta: Optional[float] = None
        self.rest = RestHold(params.goal_tolerance)
        self._screened_at: Optional[Tuple[float, ...]] = None   # p of the last screening
        self.set_params(params)

    # -- configuration -------------------------------------------------------------------
    def set_params(self, params: ControllerParams) -> None:
        """Apply new gains and limits; the controller state is kept (live retuning)."""
        self.params = params
        # the commands sent go into the history of the delay predictor and the filter
        self._keeps_history = params.delay_compensation or params.pose_filter
        self.saddle.speed = params.saddle_speed
        self.saddle.hold_time = params.saddle_time
        self.saddle.offset = params.saddle_offset
        self.saddle.enabled = params.saddle_escape
        self.saddle.preempt = params.saddle_preempt
        if params.rest_hold:
            self.rest.configure(params.goal_tolerance_xy, params.goal_tolerance_yaw,
                                params.goal_release, params.goal_settle_time)
        else:
            self.rest.configure(params.goal_tolerance)
        self._configure_schedule()
        # keep every command that can still act on the oldest pose the law accepts
        delay = max(params.expected_delay,
                    params.pose_filter_delay if params.pose_filter else 0.0)
        history = max(2.0, effective_pose_timeout(params) + delay + 0.5)
        self.delay.configure(params.delay_compensation, params.expected_delay,
                             params.wheel_radius, params.wheel_base, history)
        self.delay.keep_history = params.pose_filter
        # the filter replays late frames over half the command history
        self.pose_filter.configure(
            params.pose_filter, params.pose_filter_delay, params.pose_filter_process_xy,
            params.pose_filter_process_theta, params.pose_filter_process_step,
            params.pose_filter_noise_xy, params.pose_filter_noise_theta,
            params.pose_filter_gate, 0.5 * history)
        self.gamma.band = params.zone_hysteresis
        self.apf_limit.enabled = params.sampled_apf_limit
        self.theta_a_rate.enabled = params.sampled_theta_a_rate
        self.heading.enabled = params.bounded_e_a

    def set_reference(self, reference: Reference, start_time: float = 0.0,
                      new_mission: bool = False) -> None:
        """Track a reference whose time 0 is clock time ``start_time``.

        A later call continues the same schedule (see ReferenceSchedule.retarget), unless
        ``new_mission``: then the freezing starts afresh (no pause, nothing held), and the
        saddle escape and the delay predictor's history are kept (they follow the robot).
        """
        if self.schedule is None or new_mission:
            self.schedule = ReferenceSchedule(reference, start_time, self.params.freeze_mode)
        else:
            self.schedule.retarget(reference, start_time)
        self.rest.reset()
        self._configure_schedule()

    def _configure_schedule(self) -> None:
        if self.schedule is not None:
            self.schedule.mode = self.params.freeze_mode
            self.schedule.advance.obstacles = (self.obstacles if self.params.advance_out_of_d
                                               else None)

    def set_obstacles(self, obstacles: Union[np.ndarray, Obstacles, MovingObstacles],
                      t0: float = 0.0) -> None:
        """Replace the obstacle list: rows, Obstacles or MovingObstacles (``control.moving``).

        Rows are [x, y, r, R] or [x, y, r, R, vx, vy], valid at clock time ``t0``.
        ``obstacles`` stays the zones as received; each step extrapolates moving ones to
        the time of its pose. With ``obstacle_velocity`` off the velocities are dropped.
        State tied to an obstacle (the saddle escape) is dropped when its obstacle is gone.
        """
        if isinstance(obstacles, Obstacles):
            motion = MovingObstacles.static(obstacles)
        elif isinstance(obstacles, MovingObstacles):
            motion = obstacles
        else:
            motion = MovingObstacles.from_rows(np.atleast_2d(obstacles), t0)
        if not self.params.obstacle_velocity and motion.moving:
            motion = MovingObstacles.static(motion.obstacles)
        self.motion = motion
        self.obstacles = motion.obstacles
        self.saddle.keep_only(self.obstacles.x, self.obstacles.y)
        self._configure_schedule()
        self.between_steps()   # the new list's short list: made now, not in the next step

    # -- the step ------------------------------------------------------------------------
    def zero(self, t: float, pose: Tuple[float, float, float], reason: StopReason,
             detail: str = '') -> ControlOutput:
        """Return an exact zero command with a state row that says why."""
        return zero_output(t, pose, reason, detail)

    def step(self, t: float, x: float, y: float, theta: float,
             now: Optional[float] = None) -> ControlOutput:
        """Compute the wheel commands for the pose (x, y, theta) measured at time t.

        ``now`` is the time the command is computed and sent (default: t). With
        ``delay_compensation`` the law is evaluated at the pose predicted for
        now + expected_delay, the time the command will act (control.predictor), and
        every command sent, zeros included, goes into the predictor's history.
        """
        now = t if now is None else now
        out = self._step(t, x, y, theta, now)
        if self._keeps_history:
            self.delay.record(now, out.omega_R, out.omega_L)
        return out

    def between_steps(self) -> None:
        """Prepare the next step; call it once a step's command is out.

        Remakes the APF screening's short list round the last screened point when p has
        moved far enough (Obstacles.refresh): the pass over every obstacle then runs here,
        not inside a step. No command changes.
        """
        if self._screened_at is not None:
            self.obstacles.refresh(self._screened_at[0], self._screened_at[1])

    @property
    def saddle_events(self) -> Sequence[SaddleEvent]:
        """Return the stays at the saddle point detected so far (Remark 4.1)."""
        return self.saddle.events

    def _step(self, t: float, x: float, y: float, theta: float, now: float) -> ControlOutput:
        """Run one step.

        The row holds the measured pose (x, y, theta) and the pose the law used (x_law,
        y_law, theta_law): with the pose filter the estimate, with delay compensation the
        one predicted for when the command acts (ex, ey are the error of that pose).
        """
        pose = (x, y, theta)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
            return self.zero(t, pose, StopReason.NON_FINITE_POSE)
        p = self.params
        t_law, estimate = t, pose     # (x, y, theta) stay the estimate from here on
        if p.pose_filter:
            t_law, estimate = self.pose_filter.estimate(t, pose)              # hook
            x, y, theta = estimate
        if self.schedule is None:
            return self.zero(t, pose, StopReason.NO_REFERENCE)
        obstacles, velocity = self.obstacles, None
        if self.motion.moving:
            obstacles, velocity = self._moving_zones_at(t)                     # moving
        apf = apf_terms(x, y, obstacles, velocity)                             # eq. (10)
        self._screened_at = estimate
        if apf.in_delta:
            return self.zero(t, pose, StopReason.IN_DELTA)
        if p.delay_compensation:
            t_law, (x, y, theta), apf = self.delay.law_inputs(                 # hook
                t_law, now, estimate, apf, obstacles, velocity)
        theta_c = unwrap_towards(theta, self._theta)
        in_gamma = self.gamma.update_at(apf.in_gamma, obstacles, x, y)         # hook
        scheduled = self.schedule(t_law, in_gamma, velocity is not None)       # A2
        ref = scheduled.sample
        held = ref if t_law == t else self.schedule.peek(t, scheduled.frozen)
        nominal = self.schedule.nominal(t, scheduled)
        factor = 1.0
        if p.sampled_apf_limit:
            factor = self.apf_limit.u2_factor(theta_c, apf, p.kp, 1.0 / p.control_rate)  # hook
        law = vfo_law(x, y, theta_c, ref, apf, p.k1, p.kp, self._theta_a,      # eq. (8-12)
                      p.h_epsilon, factor)
        ref, law = self._saddle_escape(t_law, x, y, theta_c, ref, apf, law, factor)
        if p.sampled_theta_a_rate:
            law = self.theta_a_rate.refine(law, x, y, theta_c,                 # hook
                                           look_ahead(self.schedule.reference, scheduled,
                                                      ref), apf, obstacles, p, factor)
        if p.bounded_e_a:
            law = self.heading.bound(law, p.k1)                                # hook
        saddle_active = self.saddle.active
        u1, u2, reason = goal_stop(self.rest, p, saddle_active, t_law, theta_c, law,
                                   scheduled)
        wR, wL = unicycle_to_wheels(u1, u2, p.wheel_radius, p.wheel_base)       # eq. (37)
        cR, cL, s = scale_wheels(wR, wL, p.omega_wheel_max)                     # eq. (38-39)
        if not (math.isfinite(cR) and math.isfinite(cL)):
            return self.zero(t, pose, StopReason.NON_FINITE_CONTROL)
        # the row (STATE_FIELDS) from unpacked records, flags as 1.0 / 0.0, in two parts:
        # on 3.11 one unpacking costs less than six field lookups, a test less than
        # float(), and a tuple display of over 30 items is built through a list
        _, _, theta_a, dtheta_a, e_a, e_theta, ex, ey, _, _ = law
        self._theta = theta_c
        self._theta_a = theta_a
        x_m, y_m, theta_m = pose
        wx, wy = apf.wx, apf.wy
        row = ((t, x_m, y_m, theta_m, ref.x, ref.y, ref.theta, ex, ey, e_theta, e_a,
                theta_a, dtheta_a, u1, u2, wR, wL, s, cR, cL)
               + (wx, wy, math.hypot(wx, wy), 1.0 if in_gamma else 0.0, 0.0,
                  1.0 if scheduled.frozen else 0.0, 1.0 if saddle_active else 0.0,
                  0.0 if reason is None else 1.0, nominal.x, nominal.y, held.x, held.y,
                  x, y, theta))
        return record(ControlOutput, (cR, cL, row, reason, ''))

    def _moving_zones_at(self, t: float) -> Tuple[Obstacles, Tuple[np.ndarray, np.ndarray]]:
        """Return the moving zones at the pose's time t and their velocities.

        They are also what the deadlock-free freezing tests its held point on.
        """
        obstacles = self.motion.at(t)
        if self.params.advance_out_of_d and self.schedule is not None:
            self.schedule.advance.obstacles = obstacles
        return obstacles, self.motion.velocity

    def _saddle_escape(self, t: float, x: float, y: float, theta: float,
                       ref: ReferenceSample, apf: ApfTerms, law: VfoOutput,
                       factor: float) -> Tuple[ReferenceSample, VfoOutput]:
        """Remark 4.1: the reference shifted sideways at a saddle point, and the law again."""
        active = None
        if apf.in_gamma:
            active = apf.active[0][:3]   # (index, x, y) of the first Candidate
            if self.motion.moving:   # a moving obstacle is known by where it was received
                i = active[0]
                active = (i, float(self.obstacles.x[i]), float(self.obstacles.y[i]))
        ox, oy = self.saddle.update(t, x, y, apf.in_gamma, law.h_norm, active, ref.x, ref.y)
        if ox or oy:
            p = self.params
            ref = ref.shifted(ox, oy)
            law = vfo_law(x, y, theta, ref, apf, p.k1, p.kp, self._theta_a, p.h_epsilon,
                          factor)
        return ref, law
