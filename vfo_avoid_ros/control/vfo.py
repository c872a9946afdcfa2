"""The VFO tracking law extended with the APF term (paper eq. 8, 9, 11, 12).

d(theta_a)/dt is computed exactly, not by differencing theta_a: with
h* = [h2, h3] = kp E + p_d' and E = e - w(p) (eq. 9),

    dh*/dt = kp (p_d' - p' - (dw/dp) p') + p_d'',    p' = u2 [cos theta, sin theta]  (eq. 1),
    d(theta_a)/dt = (h2 h3' - h3 h2') / ||h*||^2     (sigma_d^2 = 1 in eq. 11),

where dw/dp is the sum of the APF Hessians. With moving zones (``control.moving``) w also
depends on t and dE/dt gains -dw/dt = sum_i Hess V_i v_oi (docs/moving_obstacles.md).
u2 does not depend on theta_a, so the chain
has no algebraic loop.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional

from vfo_avoid_ros.control.angles import atan2c, wrap
from vfo_avoid_ros.control.apf import ApfTerms
from vfo_avoid_ros.control.records import record
from vfo_avoid_ros.control.reference_types import ReferenceSample


class VfoOutput(NamedTuple):
    """Controls and every intermediate quantity of one evaluation of the law."""

    u1: float
    u2: float
    theta_a: float
    dtheta_a: float
    e_a: float
    e_theta: float
    ex: float
    ey: float
    h2: float
    h3: float

    @property
    def h_norm(self) -> float:
        """||h*|| (Remark 4.2)."""
        return math.hypot(self.h2, self.h3)


def vfo_law(x: float, y: float, theta: float, ref: ReferenceSample, apf: ApfTerms,
            k1: float, kp: float, theta_a_prev: Optional[float],
            h_epsilon: float = 1e-9, u2_factor: float = 1.0) -> VfoOutput:
    """Evaluate u = [u1, u2] of eq. (12) at the pose (x, y, theta).

    ``theta`` must be continuous (unwrapped) so that e_a = theta_a - theta never jumps by
    2 pi. ``theta_a_prev`` is the previous theta_a (None on the first step: then theta_a is
    taken within pi of theta). When ||h*|| <= h_epsilon, theta_a keeps its previous value
    and its derivative is 0 (Remark 4.2). ``u2_factor`` (beyond the paper, see
    :func:`control.sampled.sampled_gain_factor`) scales u2; d(theta_a)/dt then follows the motion
    actually commanded.
    """
    xd, yd, dxd, dyd, ddxd, ddyd, theta_d, sigma_d = ref
    wx, wy, hxx, hxy, hyy, _, _, _, _, wtx, wty = apf
    ex = xd - x
    ey = yd - y
    h2 = kp * (ex - wx) + dxd   # eq. (8) with E of eq. (9)
    h3 = kp * (ey - wy) + dyd
    n2 = h2 * h2 + h3 * h3
    c = math.cos(theta)
    s = math.sin(theta)
    u2 = u2_factor * (h2 * c + h3 * s)  # eq. (12)
    if n2 > h_epsilon * h_epsilon:
        previous = theta if theta_a_prev is None else theta_a_prev
        theta_a = atan2c(sigma_d * h3, sigma_d * h2, previous)  # eq. (11)
        vx = u2 * c
        vy = u2 * s
        dEx = dxd - vx - (hxx * vx + hxy * vy) - wtx   # moving zones: dw/dt
        dEy = dyd - vy - (hxy * vx + hyy * vy) - wty
        dh2 = kp * dEx + ddxd
        dh3 = kp * dEy + ddyd
        dtheta_a = (h2 * dh3 - h3 * dh2) / n2
    else:
        theta_a = theta if theta_a_prev is None else theta_a_prev
        dtheta_a = 0.0
    e_a = theta_a - theta
    u1 = k1 * e_a + dtheta_a
    return record(VfoOutput, (u1, u2, theta_a, dtheta_a, e_a, wrap(theta_d - theta), ex, ey,
                              h2, h3))
