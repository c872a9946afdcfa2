"""The reference sample q_d(t), its derivatives and u_d, shared by every reference."""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np


class ReferenceSample(NamedTuple):
    """q_d = [theta_d, x_d, y_d] at one instant with p_d' and p_d'' (Definition 1).

    ``sigma`` is sigma_d = sgn(u_2d) of eq. (11): +1 when the reference moves along its
    orientation, -1 when it moves backward. At rest (the end of a finite reference, or a
    frozen reference) the derivatives are zero and sigma and theta keep their last values.
    """

    x: float
    y: float
    dx: float
    dy: float
    ddx: float
    ddy: float
    theta: float
    sigma: float

    @property
    def u2d(self) -> float:
        """Reference longitudinal velocity u_2d (signed)."""
        return self.sigma * math.hypot(self.dx, self.dy)

    @property
    def u1d(self) -> float:
        """Reference angular velocity u_1d = (x' y'' - y' x'') / ||p'||^2 (0 at rest)."""
        v2 = self.dx * self.dx + self.dy * self.dy
        if v2 < 1e-18:
            return 0.0
        return (self.dx * self.ddy - self.dy * self.ddx) / v2

    def at_rest(self) -> 'ReferenceSample':
        """Return the same point with zero derivatives (assumption A2, a held reference)."""
        return ReferenceSample(self.x, self.y, 0.0, 0.0, 0.0, 0.0, self.theta, self.sigma)

    def shifted(self, ox: float, oy: float) -> 'ReferenceSample':
        """Return the same sample moved by (ox, oy) (the saddle-point perturbation)."""
        return ReferenceSample(self.x + ox, self.y + oy, self.dx, self.dy, self.ddx,
                               self.ddy, self.theta, self.sigma)


class Reference(Protocol):
    """A time-parameterised reference trajectory, t in seconds from its start."""

    #: length in time [s]; math.inf for a periodic reference. After it, the reference
    #: rests at its final point; before 0 it rests at its first point.
    duration: float

    def sample(self, t: float) -> ReferenceSample:
        """q_d, p_d', p_d'' and sigma_d at time t."""
        ...

    def positions(self, t: np.ndarray) -> np.ndarray:
        """p_d at many times, shape (N, 2) (for A1 checks, Paths and figures)."""
        ...


@runtime_checkable
class VelocityReference(Reference, Protocol):
    """A Reference that gives its velocity in bulk, for the excitation scan.

    ``control.excitation.check_speed`` reads it; every curve of ``control.references``
    is one, and ``excitation.SampledVelocities`` makes one of any Reference.
    """

    def velocities(self, t: np.ndarray) -> np.ndarray:
        """p_d' of the moving reference at times t, shape (N, 2) (no rest at the ends)."""
        ...

    def speed_step(self) -> float:
        """Return the step [s] to sample its speed at (math.inf: constant speed)."""
        ...
