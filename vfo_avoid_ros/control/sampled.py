"""Two sampled-data corrections of the law in Gamma (beyond the paper), each off by default.

The paper's law is continuous; the robot runs it at 45 Hz. Near an obstacle the APF
Hessian H grows like 1 / (l - r)^2, and two things then go wrong between samples:

- ``SampledApfLimit`` (``sampled_apf_limit``): the one-sample gain of the position loop
  along the heading passes 2 and the loop oscillates from sample to sample; the factor
  of :func:`sampled_gain_factor` on u2 keeps that gain <= 1.
- ``SampledThetaARate`` (``sampled_theta_a_rate``): theta_a turns so fast that its
  derivative at the sampling instant is a poor feed-forward for the whole period the
  command is held; it is replaced by theta_a's mean rate over the coming period.

Outside Gamma both leave the law untouched, and as the period tends to 0 both give the
paper's law.
"""

from __future__ import annotations

import math
from typing import Callable

from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.apf import apf_terms, ApfTerms, Obstacles
from vfo_avoid_ros.control.kinematics import integrate_unicycle
from vfo_avoid_ros.control.reference_types import ReferenceSample
from vfo_avoid_ros.control.vfo import vfo_law, VfoOutput
from vfo_avoid_ros.control.wheels import scale_wheels, unicycle_to_wheels, wheels_to_unicycle

#: reference sample a given time ahead of the one in use: (seconds ahead) -> sample
LookAhead = Callable[[float], ReferenceSample]


def sampled_gain_factor(theta: float, apf: ApfTerms, kp: float, period: float) -> float:
    """Return the factor (<= 1) on u2 that keeps the sampled position loop from overshooting.

    Along the heading n = [cos theta, sin theta], one control period of
    u2 = kp (E . n) + ... changes E . n by -period kp (1 + n^T H n) (E . n), with H the
    APF Hessian (the Jacobian of w). Once that one-sample gain passes 2 the loop
    oscillates from sample to sample: the chattering of experiments 1 and 5, which an
    ideal, delay-free drive shows too. Keeping the gain <= 1 (no overshoot within a
    sample) removes it; outside Gamma H = 0 and the factor is 1.
    """
    c, s = math.cos(theta), math.sin(theta)
    gain = period * kp * (1.0 + apf.hxx * c * c + 2.0 * apf.hxy * c * s + apf.hyy * s * s)
    return 1.0 / gain if gain > 1.0 else 1.0


class SampledApfLimit:
    """The u2 factor of :func:`sampled_gain_factor`, applied in Gamma when enabled."""

    def __init__(self, enabled: bool = False) -> None:
        self.enabled = enabled

    def u2_factor(self, theta: float, apf: ApfTerms, kp: float, period: float) -> float:
        """Return the factor on u2 for this step (1 when disabled or outside Gamma)."""
        if self.enabled and apf.in_gamma:
            return sampled_gain_factor(theta, apf, kp, period)
        return 1.0


class SampledThetaARate:
    """d(theta_a)/dt replaced by theta_a's mean rate over one period, in Gamma, if aligned.

    The command is rolled over one period T with the kinematics (1) (wheel speeds scaled
    by eq. 38-39), theta_a is evaluated at the pose reached against the reference of that
    time, and u1 = k1 e_a + (theta_a(t + T) - theta_a(t)) / T. The rollout only
    represents the coming motion while the robot is aligned with theta_a: where |e_a|, or
    the turn of theta_a over the period (h* flipping near ||h*|| = 0, Remark 4.2),
    exceeds ``max_theta_a_step`` the exact derivative is kept (without this guard 10 % of
    random scenes ended circling in Gamma).
    """

    def __init__(self, enabled: bool = False) -> None:
        self.enabled = enabled

    def refine(self, law: VfoOutput, x: float, y: float, theta: float,
               ref_ahead: LookAhead, apf: ApfTerms, obstacles: Obstacles,
               p: ControllerParams, u2_factor: float) -> VfoOutput:
        """Return ``law`` with the mean theta_a rate fed forward, or ``law`` unchanged."""
        if not (self.enabled and apf.in_gamma):
            return law
        period = 1.0 / p.control_rate
        wR, wL = unicycle_to_wheels(law.u1, law.u2, p.wheel_radius, p.wheel_base)
        cR, cL, _ = scale_wheels(wR, wL, p.omega_wheel_max)
        u1, u2 = wheels_to_unicycle(cR, cL, p.wheel_radius, p.wheel_base)
        nx, ny, nth = integrate_unicycle(x, y, theta, u1, u2, period)
        ahead_apf = apf_terms(nx, ny, obstacles)
        if ahead_apf.in_delta:
            return law
        ahead = vfo_law(nx, ny, nth, ref_ahead(period), ahead_apf, p.k1, p.kp, law.theta_a,
                        p.h_epsilon, u2_factor)
        step = ahead.theta_a - law.theta_a
        if abs(step) > p.max_theta_a_step or abs(law.e_a) > p.max_theta_a_step:
            return law
        rate = step / period
        return law._replace(dtheta_a=rate, u1=p.k1 * law.e_a + rate)
