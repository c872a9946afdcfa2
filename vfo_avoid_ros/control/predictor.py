"""Delay compensation (beyond the paper): predict the pose at the time a command acts.

The paper blames the loop delay for the chattering and the close approaches of
experiments 1 and 5 (Sec. 5.2, 5.6). A command computed now from a pose measured at
``stamp`` acts only after the transport delay. The predictor rolls the measured pose
forward over [stamp, now + delay] with the kinematics (1), applying each wheel command
already sent over the interval in which it acts (sent at t_k, it acts from t_k + delay
until the next one takes over), so the law sees where the robot will be.
"""

from __future__ import annotations

from bisect import bisect_right
from collections import deque
from typing import Deque, Iterator, Optional, Tuple

from vfo_avoid_ros.control.apf import apf_terms, ApfTerms, Obstacles
from vfo_avoid_ros.control.kinematics import integrate_unicycle
from vfo_avoid_ros.control.wheels import wheels_to_unicycle

Pose = Tuple[float, float, float]
#: (duration [s], (u1 [rad/s], u2 [m/s]) of the command acting, or None: none yet)
Segment = Tuple[float, Optional[Tuple[float, float]]]


class DelayPredictor:
    """Dead reckoning from the last pose through the commands still in the pipeline."""

    def __init__(self, delay: float, wheel_radius: float, wheel_base: float,
                 history: float = 2.0) -> None:
        self.delay = float(delay)
        self.wheel_radius = wheel_radius
        self.wheel_base = wheel_base
        self.history = history
        self._times: Deque[float] = deque()
        self._commands: Deque[Tuple[float, float]] = deque()

    def record(self, t_sent: float, omega_R: float, omega_L: float) -> None:
        """Remember a command sent at ``t_sent`` (it acts from t_sent + delay)."""
        if self._times and t_sent < self._times[-1]:
            self.clear()
        self._times.append(t_sent)
        self._commands.append((omega_R, omega_L))
        while self._times and self._times[0] < t_sent - self.history:
            self._times.popleft()
            self._commands.popleft()

    def __len__(self) -> int:
        """Return how many sent commands the history holds."""
        return len(self._times)

    def clear(self) -> None:
        self._times.clear()
        self._commands.clear()

    def segments(self, start: float, end: float,
                 delay: Optional[float] = None) -> Iterator[Segment]:
        """Yield the pieces of [start, end] over which one recorded command acts.

        Each piece is (duration, (u1, u2)) with the unicycle controls of eq. (37) of the
        command acting then, or (duration, None) where no recorded command acts yet. A
        command sent at t_k acts from t_k + ``delay`` (default: the predictor's). The
        pose predictor and the pose filter (``control.pose_filter``) both roll a pose
        through these pieces with the kinematics (1).
        """
        delay = self.delay if delay is None else delay
        t = start
        times = list(self._times)
        commands = list(self._commands)
        # the command acting at t was sent at or before t - delay
        k = bisect_right(times, t - delay) - 1
        while t < end:
            t_next = end
            if k + 1 < len(times):
                t_next = min(end, times[k + 1] + delay)
            if k >= 0:
                yield t_next - t, wheels_to_unicycle(*commands[k], self.wheel_radius,
                                                     self.wheel_base)
            else:
                yield t_next - t, None
            t = t_next
            k += 1

    def predict(self, stamp: float, pose: Pose, t_act: float) -> Pose:
        """Predict the pose at ``t_act`` given the pose measured at ``stamp``."""
        x, y, theta = pose
        for dt, u in self.segments(stamp, t_act):
            if u is not None:
                x, y, theta = integrate_unicycle(x, y, theta, u[0], u[1], dt)
        return x, y, theta


class DelayCompensation:
    """The hook the controller calls: where and when the law is evaluated.

    Disabled (the paper): the law runs at the measurement time on the measured pose.
    Enabled: at ``now + delay`` on the pose the predictor expects then; if that pose falls
    inside Delta, where the APF is undefined, the measured pose is used. Every command
    sent, zeros included, goes into the predictor's history, which the pose filter
    (``control.pose_filter``) shares: ``keep_history`` records it while only the filter
    needs it.
    """

    def __init__(self, enabled: bool, delay: float, wheel_radius: float,
                 wheel_base: float) -> None:
        self.enabled = enabled
        self.keep_history = False
        self.predictor = DelayPredictor(delay, wheel_radius, wheel_base)

    def configure(self, enabled: bool, delay: float, wheel_radius: float, wheel_base: float,
                  history: float) -> None:
        """Apply new settings; the command history is kept."""
        self.enabled = enabled
        self.predictor.delay = delay
        self.predictor.wheel_radius = wheel_radius
        self.predictor.wheel_base = wheel_base
        self.predictor.history = history

    def law_inputs(self, t: float, now: float, pose: Pose, apf: ApfTerms,
                   obstacles: Obstacles) -> Tuple[float, Pose, ApfTerms]:
        """Return the time, pose and APF terms at which to evaluate the law."""
        if not self.enabled:
            return t, pose, apf
        t_law = now + self.predictor.delay
        predicted = self.predictor.predict(t, pose, t_law)
        terms = apf_terms(predicted[0], predicted[1], obstacles)
        if terms.in_delta:
            return t_law, pose, apf
        return t_law, predicted, terms

    def record(self, t_sent: float, omega_R: float, omega_L: float) -> None:
        """Remember a command sent (only while enabled or ``keep_history``)."""
        if self.enabled or self.keep_history:
            self.predictor.record(t_sent, omega_R, omega_L)
