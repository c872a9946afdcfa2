"""Checks of a scene against the paper's assumptions, reported, never silent.

A1 (lost from the OCR text of Definition 1, restored from the sentence after it: "the
planned trajectory does not intersect APF regions"): p_d(t) never enters any D_i.
A3: the D_i are pairwise disjoint. Sec. 5: R - r must be large compared with the distance
the robot covers at full wheel speed during one control period plus the loop delay, or
the scaled controls (eq. 38) cannot stop it before Delta. A start inside Delta is an
error (the APF is undefined there); a start inside Gamma is allowed but reported.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import List, Optional, Sequence

import numpy as np

from .apf import Obstacles
from .reference_types import Reference

#: R - r must exceed this many times the distance covered in one period plus delay.
STOPPING_MARGIN = 3.0


@dataclass(frozen=True)
class SceneIssue:
    """One finding: ``level`` is 'error' or 'warning', ``code`` a short stable name."""

    level: str
    code: str
    message: str

    def __str__(self) -> str:
        return f'{self.level}: {self.code}: {self.message}'


def check_disjoint(obstacles: Obstacles) -> List[SceneIssue]:
    """A3: D_i and D_j do not overlap (||p_oi - p_oj|| >= R_i + R_j)."""
    issues = []
    if len(obstacles) < 2:
        return issues
    table = obstacles.as_array()
    d = np.hypot(table[:, None, 0] - table[None, :, 0], table[:, None, 1] - table[None, :, 1])
    gap = d - (table[:, None, 3] + table[None, :, 3])
    for i, j in zip(*np.nonzero(np.triu(gap < 0.0, k=1))):
        issues.append(SceneIssue(
            'warning', 'A3', f'zones D of obstacles {i} and {j} overlap by '
            f'{-gap[i, j]:.3f} m: the APF sum may have local minima (deadlock)'))
    return issues


def check_reference(obstacles: Obstacles, reference: Reference, horizon: float,
                    resolution: float = 0.01) -> List[SceneIssue]:
    """A1: the reference stays outside every D_i over [0, min(duration, horizon)]."""
    if len(obstacles) == 0:
        return []
    end = min(reference.duration, horizon)
    t = np.arange(0.0, end + resolution, resolution)
    pts = reference.positions(t)
    l = np.hypot(pts[:, None, 0] - obstacles.x[None, :], pts[:, None, 1] - obstacles.y[None, :])
    inside = l < obstacles.R[None, :]
    issues = []
    for i in np.flatnonzero(inside.any(axis=0)):
        first = t[np.argmax(inside[:, i])]
        issues.append(SceneIssue(
            'warning', 'A1', f'the reference enters D of obstacle {i} (first at t = '
            f'{first:.2f} s, closest {l[:, i].min():.3f} m from its centre, R = '
            f'{obstacles.R[i]:.3f} m): tracking error cannot converge there and a frozen '
            'reference may deadlock'))
    return issues


def check_margin(obstacles: Obstacles, omega_wheel_max: float, wheel_radius: float,
                 control_rate: float, delay: float) -> List[SceneIssue]:
    """Sec. 5: R - r >> 0 compared with the distance covered in one loop at full speed."""
    reach = omega_wheel_max * wheel_radius * (1.0 / control_rate + delay)
    issues = []
    for i in np.flatnonzero(obstacles.R - obstacles.r < STOPPING_MARGIN * reach):
        issues.append(SceneIssue(
            'warning', 'margin', f'obstacle {i}: R - r = {obstacles.R[i] - obstacles.r[i]:.3f}'
            f' m is small against {reach:.3f} m covered per control period plus delay at '
            f'omega_max = {omega_wheel_max:g} rad/s: avoidance is not guaranteed'))
    return issues


def check_start(obstacles: Obstacles, x: float, y: float) -> List[SceneIssue]:
    """The start pose: an error inside Delta, a warning inside Gamma."""
    if len(obstacles) == 0:
        return []
    l = obstacles.distances(x, y)
    issues = []
    for i in np.flatnonzero(l <= obstacles.r):
        issues.append(SceneIssue('error', 'start-in-Delta',
                                 f'start ({x:.3f}, {y:.3f}) is inside obstacle {i}'))
    for i in np.flatnonzero((l > obstacles.r) & (l < obstacles.R)):
        issues.append(SceneIssue('warning', 'start-in-Gamma',
                                 f'start ({x:.3f}, {y:.3f}) is in the APF zone of '
                                 f'obstacle {i}'))
    return issues


def check_scene(obstacles: Obstacles, reference: Optional[Reference] = None,
                start: Optional[Sequence[float]] = None, omega_wheel_max: float = math.inf,
                wheel_radius: float = 0.0, control_rate: float = 45.0, delay: float = 0.0,
                horizon: float = 60.0) -> List[SceneIssue]:
    """Every check that the given information allows."""
    issues = check_disjoint(obstacles)
    if reference is not None:
        issues += check_reference(obstacles, reference, horizon)
    if math.isfinite(omega_wheel_max):
        issues += check_margin(obstacles, omega_wheel_max, wheel_radius, control_rate, delay)
    if start is not None:
        issues += check_start(obstacles, float(start[0]), float(start[1]))
    return issues
