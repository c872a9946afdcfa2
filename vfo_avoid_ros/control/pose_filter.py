"""Pose estimation under measurement noise (beyond the paper): a Kalman filter on eq. (1).

The paper's vision system measures the pose with noise; the law differentiates it (the
exact d(theta_a)/dt carries the APF Hessian), so next to an obstacle the noise reaches the
wheels amplified. With ``pose_filter`` the controller runs on an estimate instead: an
extended Kalman filter on the unicycle state (x, y, theta) whose inputs are the wheel
commands already sent. Between two frames the estimate is rolled with the kinematics (1)
through the commands acting over the interval, from the command history the delay
predictor keeps (``control.predictor.DelayPredictor.segments``; a command sent at t_k acts
from t_k + ``pose_filter_delay``, the transport delay plus the wheel loops' lag); each
frame then corrects it (the measurement is the pose itself, H = I).

- Noise levels: white process noise of density ``pose_filter_process_xy`` [m/sqrt(s)] on
  x and y and ``pose_filter_process_theta`` [rad/sqrt(s)] on theta; measurement noise
  std ``pose_filter_noise_xy`` [m] and ``pose_filter_noise_theta`` [rad].
- Command steps: the drive realises a change of command only after its wheel loops'
  response, longer while the motors saturate, so the motion after a step is uncertain in
  proportion to the step. Where a new command takes over, the variance along the
  heading grows by (``pose_filter_process_step`` |delta u2|)^2 and that of theta by
  (``pose_filter_process_step`` |delta u1|)^2: the filter follows the model while the
  commands are smooth and the measurements while they jump (the full-speed reversals of
  experiment 5, where the motors saturate and the model is centimetres off per frame).
- Outliers: a frame whose innovation has a squared Mahalanobis distance d2 above
  ``pose_filter_gate`` is not fused. Once ``MAX_REJECTED`` frames in a row disagree, the
  next ones are down-weighted instead: fused with their noise covariance scaled by
  d2 / gate, so that each sits on the gate. So a single outlier or a short burst of them
  (a misdetection, a few frames of model error) leaves the estimate alone, while a
  camera noisier than ``pose_filter_noise_*`` says is still averaged rather than thrown
  away. A frame beyond ``RESTART_FACTOR`` x the gate is never fused, and
  ``MAX_REJECTED`` of those in a row restart the filter from the measurement (the robot
  really is elsewhere: lifted, slipped).
- Dropped frames: the next frame is fused after a prediction over the whole gap.
- Late (out-of-order) frames: the filter keeps the frames and estimates of the last
  ``horizon`` seconds. A frame older than the newest is fused at its own stamp, rolled
  from the estimate before it, and the newer frames are fused again after it; the
  estimate returned is the newest one. A frame older than everything kept is dropped.
  A gap (or a clock jump back) longer than the command history restarts the filter from
  the measurement.
- A repeated frame (same stamp and values: a timer step re-using the latest pose) is
  fused once.

Disabled, :meth:`PoseFilter.estimate` returns the measurement unchanged (the paper).
"""

from __future__ import annotations

from bisect import bisect_right
from collections import deque
import math
from typing import Deque, NamedTuple, Optional, Tuple

from vfo_avoid_ros.control.angles import wrap
from vfo_avoid_ros.control.kinematics import integrate_unicycle
from vfo_avoid_ros.control.predictor import DelayPredictor

Pose = Tuple[float, float, float]
#: a symmetric 3x3 matrix in (x, y, theta) as its upper triangle: xx, xy, xt, yy, yt, tt
Sym = Tuple[float, float, float, float, float, float]

#: frames beyond the gate in a row after which the next ones are down-weighted, not
#: rejected; frames beyond RESTART_FACTOR x the gate in a row that restart the filter
MAX_REJECTED = 5
RESTART_FACTOR = 10.0


class Estimate(NamedTuple):
    """The filter's state after one frame: its stamp, the frame, the pose and covariance.

    ``command`` is the (u1, u2) acting at ``stamp`` by the model ((0, 0): none yet).
    """

    stamp: float
    measured: Pose
    pose: Pose
    cov: Sym
    command: Tuple[float, float] = (0.0, 0.0)


def _sym_inverse(m: Sym) -> Optional[Sym]:
    """Return the inverse of a symmetric 3x3 matrix, or None if it is singular."""
    a, b, c, d, e, f = m
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    det = a * A + b * B + c * C
    if not det or not math.isfinite(det):
        return None
    inv = 1.0 / det
    return (A * inv, B * inv, C * inv, (a * f - c * c) * inv, (b * c - a * e) * inv,
            (a * d - b * b) * inv)


def _sym_apply(m: Sym, v: Pose) -> Pose:
    """Return m v."""
    a, b, c, d, e, f = m
    return (a * v[0] + b * v[1] + c * v[2], b * v[0] + d * v[1] + e * v[2],
            c * v[0] + e * v[1] + f * v[2])


def _sym_sandwich(p: Sym, q: Sym) -> Sym:
    """Return p q p (symmetric when p and q are)."""
    a, b, c, d, e, f = p
    # columns of q p
    c0, c1, c2 = _sym_apply(q, (a, b, c)), _sym_apply(q, (b, d, e)), _sym_apply(q, (c, e, f))
    return (a * c0[0] + b * c0[1] + c * c0[2], a * c1[0] + b * c1[1] + c * c1[2],
            a * c2[0] + b * c2[1] + c * c2[2], b * c1[0] + d * c1[1] + e * c1[2],
            b * c2[0] + d * c2[1] + e * c2[2], c * c2[0] + e * c2[1] + f * c2[2])


class PoseFilter:
    """The hook the controller calls first: the pose the law and the predictor use.

    ``history`` is the delay predictor whose recorded commands are the filter's inputs
    (the controller shares its own, so both see the same commands).
    """

    def __init__(self, history: DelayPredictor) -> None:
        self.enabled = False
        self.commands = history
        self.delay = 0.033           # command to motion [s]
        self.process_xy = 0.0        # [m/sqrt(s)]
        self.process_theta = 0.0     # [rad/sqrt(s)]
        self.process_step = 0.0      # response time uncertainty after a command step [s]
        self.noise_xy = 0.005        # [m]
        self.noise_theta = 0.01      # [rad]
        self.gate = 0.0              # squared Mahalanobis distance; 0: no gating
        self.horizon = 2.0           # frames kept for late ones [s]
        self._kept: Deque[Estimate] = deque()
        self._rejected = 0
        self._far = 0
        self.fused = 0
        self.rejected = 0
        self.starts = 0              # first frame, restarts after outliers or a gap
        self.late = 0                # frames fused out of order
        self.too_late = 0            # frames older than everything kept, dropped

    def configure(self, enabled: bool, delay: float, process_xy: float,
                  process_theta: float, process_step: float, noise_xy: float,
                  noise_theta: float, gate: float, horizon: float) -> None:
        """Apply new settings; the estimate is kept while enabled, dropped when disabled."""
        if not enabled:
            self.reset()
        self.enabled = enabled
        self.delay = delay
        self.process_xy = process_xy
        self.process_theta = process_theta
        self.process_step = process_step
        self.noise_xy = noise_xy
        self.noise_theta = noise_theta
        self.gate = gate
        self.horizon = horizon

    def reset(self) -> None:
        """Forget the estimate (the next frame starts the filter afresh)."""
        self._kept.clear()
        self._rejected = 0

    @property
    def latest(self) -> Optional[Estimate]:
        """Return the newest estimate (None before the first frame)."""
        return self._kept[-1] if self._kept else None

    def estimate(self, stamp: float, pose: Pose) -> Tuple[float, Pose]:
        """Fuse the frame (``pose`` measured at ``stamp``); return the newest (stamp, pose).

        Disabled: (stamp, pose) unchanged.
        """
        if not self.enabled:
            return stamp, pose
        kept = self._kept
        if not kept or abs(stamp - kept[-1].stamp) > self.commands.history:
            self._restart(stamp, pose)      # the first frame, a long gap or a clock jump
        elif stamp >= kept[-1].stamp:
            if not (stamp == kept[-1].stamp and pose == kept[-1].measured):
                kept.append(self._fuse(kept[-1], stamp, pose))
        elif stamp >= kept[0].stamp:
            self._fuse_late(stamp, pose)
        else:
            self.too_late += 1              # older than every frame kept: dropped
        while kept[0].stamp < kept[-1].stamp - self.horizon:
            kept.popleft()
        newest = kept[-1]
        return newest.stamp, newest.pose

    # -- the filter ----------------------------------------------------------------------
    def _measurement_cov(self) -> Sym:
        xy = self.noise_xy ** 2
        return (xy, 0.0, 0.0, xy, 0.0, self.noise_theta ** 2)

    def _restart(self, stamp: float, pose: Pose) -> None:
        self._kept.clear()
        self._kept.append(Estimate(stamp, pose, pose, self._measurement_cov()))
        self._rejected = 0
        self.starts += 1

    def _fuse_late(self, stamp: float, pose: Pose) -> None:
        """Fuse a frame older than the newest, then the newer frames again after it."""
        kept = list(self._kept)
        k = bisect_right([e.stamp for e in kept], stamp) - 1   # kept[k].stamp <= stamp
        if kept[k].stamp == stamp and kept[k].measured == pose:
            return
        self.late += 1
        chain = kept[:k + 1]
        chain.append(self._fuse(chain[-1], stamp, pose))
        for later in kept[k + 1:]:
            chain.append(self._fuse(chain[-1], later.stamp, later.measured))
        self._kept.clear()
        self._kept.extend(chain)

    def _fuse(self, prior: Estimate, stamp: float, pose: Pose) -> Estimate:
        """Predict ``prior`` to ``stamp`` through the commands, then fuse the frame."""
        state, cov, command = self._predict(prior, stamp)
        x, y, theta = state
        S_inv = _sym_inverse(tuple(p + r for p, r in zip(  # type: ignore[arg-type]
            cov, self._measurement_cov(), strict=True)))
        if S_inv is None:
            return Estimate(stamp, pose, pose, self._measurement_cov(), command)
        nu = (pose[0] - x, pose[1] - y, wrap(pose[2] - theta))
        w = _sym_apply(S_inv, nu)
        d2 = nu[0] * w[0] + nu[1] * w[1] + nu[2] * w[2]
        if self.gate > 0.0 and not d2 <= self.gate:
            self.rejected += 1
            self._rejected += 1
            far = not d2 <= RESTART_FACTOR * self.gate
            self._far = self._far + 1 if far else 0
            if self._far >= MAX_REJECTED:
                self._rejected = self._far = 0
                self.starts += 1
                return Estimate(stamp, pose, pose, self._measurement_cov(), command)
            if far or self._rejected < MAX_REJECTED:
                return Estimate(stamp, pose, state, cov, command)
            # down-weighted: the frame's noise scaled so that it sits on the gate
            scale = d2 / self.gate
            S_inv = _sym_inverse(tuple(p + scale * r for p, r in zip(  # type: ignore[arg-type]
                cov, self._measurement_cov(), strict=True)))
            if S_inv is None:
                return Estimate(stamp, pose, state, cov, command)
            w = _sym_apply(S_inv, nu)
        else:
            self._rejected = self._far = 0
        self.fused += 1
        dx, dy, dtheta = _sym_apply(cov, w)             # K nu with K = P S^-1
        shrink = _sym_sandwich(cov, S_inv)             # K P = P S^-1 P
        posterior = tuple(p - q for p, q in zip(cov, shrink, strict=True))
        return Estimate(stamp, pose, (x + dx, y + dy, theta + dtheta),
                        posterior, command)  # type: ignore[arg-type]

    def _predict(self, prior: Estimate,
                 stamp: float) -> Tuple[Pose, Sym, Tuple[float, float]]:
        """Roll the estimate to ``stamp`` with eq. (1) through the commands acting.

        Return the pose, its covariance and the command acting at ``stamp``.
        """
        x, y, theta = prior.pose
        pxx, pxy, pxt, pyy, pyt, ptt = prior.cov
        qxy, qt, step = self.process_xy ** 2, self.process_theta ** 2, self.process_step
        command = prior.command
        for dt, u in self.commands.segments(prior.stamp, stamp, self.delay):
            u = (0.0, 0.0) if u is None else u
            if u != command:
                d1, d2 = step * (u[0] - command[0]), step * (u[1] - command[1])
                c, s = math.cos(theta), math.sin(theta)     # along the heading
                pxx += d2 * d2 * c * c
                pxy += d2 * d2 * c * s
                pyy += d2 * d2 * s * s
                ptt += d1 * d1
                command = u
            if u != (0.0, 0.0):
                nx, ny, theta = integrate_unicycle(x, y, theta, u[0], u[1], dt)
                # F = d(pose')/d(pose) = [[1, 0, -(y' - y)], [0, 1, x' - x], [0, 0, 1]]
                a, b = y - ny, nx - x
                x, y = nx, ny
                pxx, pxy, pyy = (pxx + 2.0 * a * pxt + a * a * ptt,
                                 pxy + a * pyt + b * pxt + a * b * ptt,
                                 pyy + 2.0 * b * pyt + b * b * ptt)
                pxt, pyt = pxt + a * ptt, pyt + b * ptt
            pxx += qxy * dt
            pyy += qxy * dt
            ptt += qt * dt
        return (x, y, theta), (pxx, pxy, pxt, pyy, pyt, ptt), command
