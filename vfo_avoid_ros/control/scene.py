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
from typing import Iterator, List, Optional, Sequence, Tuple

import numpy as np
from scipy.spatial import cKDTree
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.reference_types import Reference
from vfo_avoid_ros.control.zones import in_d, in_delta, in_gamma

#: R - r must exceed this many times the distance covered in one period plus delay.
STOPPING_MARGIN = 3.0
#: reference samples per block of the checks that sample p_d (bounded memory)
SPEED_BLOCK = 100_000
#: the step at which A1 samples p_d [s]
A1_RESOLUTION = 0.01


@dataclass(frozen=True)
class SceneIssue:
    """One finding: ``level`` is 'error' or 'warning', ``code`` a short stable name."""

    level: str
    code: str
    message: str

    def __str__(self) -> str:
        return f'{self.level}: {self.code}: {self.message}'


def _listed(indices: Sequence, limit: int = 10, total: Optional[int] = None) -> str:
    """'3, 7, 9' or '3, 7, ... (1200 in all)': findings are summarised, never flooded.

    ``total``: how many there are in all, when ``indices`` holds only the first ones
    (None: len(indices)).
    """
    items = [str(i) for i in indices[:limit]]   # only those shown are made strings
    total = len(indices) if total is None else total
    return ', '.join(items) + (f', ... ({total} in all)' if total > limit else '')


def _zone_groups(R: np.ndarray) -> List[np.ndarray]:
    """Obstacle indices in two groups: small zones (R <= twice the median), large ones.

    A search within a group's largest R: one large zone among many small ones does not
    widen every search. Empty groups are left out.
    """
    bound = 2.0 * float(np.median(R))
    return [g for g in (np.flatnonzero(R <= bound), np.flatnonzero(R > bound)) if g.size]


def _large_zone_candidates(obstacles: Obstacles, large: np.ndarray) -> np.ndarray:
    """(K, 2) pairs [i, j], i large, j != i, with ||p_oi - p_oj|| <= R_i + max(R).

    Every zone that may overlap a large one: the k-d tree of all centres asked once per
    large zone (its own reach), the answers joined by numpy.
    """
    centres = np.column_stack([obstacles.x[large], obstacles.y[large]])
    reach = obstacles.R[large] + float(obstacles.R.max())
    near = obstacles.centre_tree().query_ball_point(centres, reach)
    counts = np.fromiter(map(len, near), dtype=np.intp, count=len(large))
    j = np.concatenate([np.asarray(n, dtype=np.intp) for n in near])
    i = np.repeat(large, counts)
    return np.column_stack([i, j])[i != j]


def overlapping_pairs(obstacles: Obstacles) -> np.ndarray:
    """(K, 2) index pairs i < j whose zones overlap: ||p_oi - p_oj|| < R_i + R_j, sorted.

    Rows in ascending (i, j). The k-d tree of the centres (Obstacles.centre_tree, the one
    the control step uses) finds the candidates, in two groups so that one large zone
    among many small ones does not widen every search: all pairs within twice the largest
    R of the small zones (R <= twice the median), and each large zone against all within
    R_large + max(R). 10,000 obstacles cost milliseconds, not the M^2 distances of a dense
    comparison.
    """
    M = len(obstacles)
    if M < 2:
        return np.zeros((0, 2), dtype=int)
    R = obstacles.R
    small, large = (_zone_groups(R) + [np.zeros(0, dtype=int)])[:2]
    candidates = [np.zeros((0, 2), dtype=np.intp)]
    if small.size > 1:
        reach = 2.0 * float(R[small].max())
        candidates.append(obstacles.centre_tree().query_pairs(reach, output_type='ndarray'))
    if large.size:
        candidates.append(_large_zone_candidates(obstacles, large))
    pairs = np.sort(np.vstack(candidates).astype(np.intp), axis=1)   # each row i < j
    i, j = pairs[:, 0], pairs[:, 1]
    d = np.hypot(obstacles.x[i] - obstacles.x[j], obstacles.y[i] - obstacles.y[j])
    keys = np.unique(pairs[d < R[i] + R[j]] @ np.array([M, 1], dtype=np.intp))
    return np.column_stack([keys // M, keys % M]).astype(int)   # a pair found twice: once


def check_disjoint(obstacles: Obstacles, limit: int = 10) -> List[SceneIssue]:
    """A3: D_i and D_j do not overlap (||p_oi - p_oj|| >= R_i + R_j).

    The first ``limit`` pairs (in ascending (i, j)) are named, with the count.
    """
    pairs = overlapping_pairs(obstacles)
    if len(pairs) == 0:
        return []
    names = [f'{i}-{j}' for i, j in pairs[:limit].tolist()]
    return [SceneIssue('warning', 'A3', f'zones D overlap for {len(pairs)} obstacle pair(s) '
                       f'({_listed(names, limit, len(pairs))}): the APF sum may have local '
                       'minima (deadlock)')]


def _reference_groups(obstacles: Obstacles) -> List[Tuple[np.ndarray, cKDTree, float]]:
    """Return the k-d trees A1 asks: (the obstacles indexed, their tree, its reach).

    The small zones are searched in the tree of every centre (Obstacles.centre_tree) within
    their largest R; a zone of the large group found there is found again in its own
    group's tree, at the same distance: the minima do not change.
    """
    R = obstacles.R
    groups = _zone_groups(R)
    out = [(np.arange(len(obstacles)), obstacles.centre_tree(), float(R[groups[0]].max()))]
    for group in groups[1:]:
        out.append((group, cKDTree(np.column_stack([obstacles.x[group],
                                                    obstacles.y[group]])),
                    float(R[group].max())))
    return out


class ReferenceBlocks:
    """The samples of p_d that A1 measures, in blocks of SPEED_BLOCK, with their k-d trees.

    Sampled every ``resolution`` s over [0, min(duration, horizon)]. A reference of one
    block keeps its tree, so every obstacle list checked against the same reference
    (nodes.input_prep) reuses it; a longer one is sampled again block by block (bounded
    memory).
    """

    def __init__(self, reference: Reference, horizon: float,
                 resolution: float = A1_RESOLUTION) -> None:
        self.reference, self.horizon, self.resolution = reference, horizon, resolution
        end = min(reference.duration, horizon)
        # len(np.arange(0, end + res, res))
        self.steps = math.ceil((end + resolution) / resolution)
        self._kept: Optional[Tuple[np.ndarray, cKDTree]] = None

    def serves(self, reference: Reference, horizon: float, resolution: float) -> bool:
        """Tell whether these are the samples of ``reference`` over ``horizon``."""
        return (reference is self.reference and horizon == self.horizon
                and resolution == self.resolution)

    def blocks(self) -> Iterator[Tuple[np.ndarray, cKDTree]]:
        """Yield (the times t [s], a k-d tree of p_d(t)) per block, in order."""
        if self._kept is not None:
            yield self._kept
            return
        for start in range(0, self.steps, SPEED_BLOCK):
            t = np.arange(start, min(start + SPEED_BLOCK, self.steps)) * self.resolution
            block = (t, cKDTree(self.reference.positions(t)))
            if len(t) == self.steps:
                self._kept = block
            yield block


def check_reference(obstacles: Obstacles, reference: Reference, horizon: float,
                    resolution: float = A1_RESOLUTION,
                    samples: Optional[ReferenceBlocks] = None
                    ) -> List[SceneIssue]:
    """A1: the reference stays outside every D_i over [0, min(duration, horizon)].

    The samples of p_d (in blocks of SPEED_BLOCK, ReferenceBlocks; ``samples``: those
    of an earlier check, used if they are this reference's) and the obstacle centres go
    into k-d trees; only pairs closer than the largest R of the zone's group
    (_zone_groups) are measured, so an hour of reference against 10,000 obstacles takes
    about a second and a bounded amount of memory.
    """
    if len(obstacles) == 0:
        return []
    if samples is None or not samples.serves(reference, horizon, resolution):
        samples = ReferenceBlocks(reference, horizon, resolution)
    R = obstacles.R
    groups = _reference_groups(obstacles)
    first = np.full(len(obstacles), np.inf)
    closest = np.full(len(obstacles), np.inf)
    for t, tree_t in samples.blocks():
        for group, tree, reach in groups:
            near = tree_t.sparse_distance_matrix(tree, reach, output_type='ndarray')
            j = group[near['j']]
            inside = in_d(near['v'], R[j])
            np.minimum.at(first, j[inside], t[near['i'][inside]])
            np.minimum.at(closest, j[inside], near['v'][inside])
    bad = np.flatnonzero(np.isfinite(first))
    if bad.size == 0:
        return []
    i = int(bad[np.argmin(first[bad])])
    return [SceneIssue(
        'warning', 'A1', f'the reference enters D of {bad.size} obstacle(s) ({_listed(bad)});'
        f' first obstacle {i} at t = {first[i]:.2f} s, passing {closest[i]:.3f} m from its '
        f'centre (R = {obstacles.R[i]:.3f} m): tracking error cannot converge there and a '
        'frozen reference may deadlock')]


def check_margin(obstacles: Obstacles, omega_wheel_max: float, wheel_radius: float,
                 control_rate: float, delay: float, pose_timeout: float = 0.0
                 ) -> List[SceneIssue]:
    """Check Sec. 5's R - r >> 0 against the distance the robot can cover blind.

    At full speed omega_max r_w the robot covers omega_max r_w (pose_timeout + delay +
    one control period) before a stale pose stops it and the stop takes effect; a warning
    is given where that eats more than 1 / STOPPING_MARGIN of R - r.
    """
    blind = pose_timeout + delay + 1.0 / control_rate
    reach = omega_wheel_max * wheel_radius * blind
    small = np.flatnonzero(obstacles.R - obstacles.r < STOPPING_MARGIN * reach)
    if small.size == 0:
        return []
    gap = float(np.min(obstacles.R[small] - obstacles.r[small]))
    return [SceneIssue(
        'warning', 'margin', f'{small.size} obstacle(s) ({_listed(small)}) have R - r down '
        f'to {gap:.3f} m, small against the {reach:.3f} m covered blind at omega_max = '
        f'{omega_wheel_max:g} rad/s in {blind * 1e3:.0f} ms (pose timeout {pose_timeout:g} s'
        f' + delay {delay:g} s + one control period): avoidance is not guaranteed')]


def check_start(obstacles: Obstacles, x: float, y: float) -> List[SceneIssue]:
    """Check the start pose: an error inside Delta, a warning inside Gamma."""
    if len(obstacles) == 0:
        return []
    dist = obstacles.distances(x, y)
    issues = []
    for i in np.flatnonzero(in_delta(dist, obstacles.r)):
        issues.append(SceneIssue('error', 'start-in-Delta',
                                 f'start ({x:.3f}, {y:.3f}) is inside obstacle {i}'))
    for i in np.flatnonzero(in_gamma(dist, obstacles.r, obstacles.R)):
        issues.append(SceneIssue('warning', 'start-in-Gamma',
                                 f'start ({x:.3f}, {y:.3f}) is in the APF zone of '
                                 f'obstacle {i}'))
    return issues


def check_reference_speed(reference: Reference, omega_wheel_max: float, wheel_radius: float,
                          horizon: float, resolution: float = 0.01) -> List[SceneIssue]:
    """Return an error when |p_d'| exceeds omega_max r_w (the robot's top speed).

    Sampled every ``resolution`` s over [0, min(duration, horizon)] in blocks of
    SPEED_BLOCK samples, so that an hour of reference takes a few MB.
    """
    top = omega_wheel_max * wheel_radius
    end = min(reference.duration, horizon)
    if not (math.isfinite(top) and top > 0.0 and math.isfinite(end) and end > 0.0):
        return []
    steps = int(math.ceil(end / resolution))
    peak, at = 0.0, 0.0
    for first in range(0, steps, SPEED_BLOCK):
        k = np.arange(first, min(first + SPEED_BLOCK, steps) + 1)
        t = k * resolution
        speed = np.hypot(*np.diff(reference.positions(t), axis=0).T) / resolution
        i = int(np.argmax(speed))
        if speed[i] > peak:
            peak, at = float(speed[i]), float(t[i])
    if peak <= top * (1.0 + 1e-6):
        return []
    return [SceneIssue('error', 'reference-speed',
                       f'the reference moves at {peak:.3g} m/s at t = {at:.2f} s, faster than '
                       f'the robot can drive (omega_max r_w = {omega_wheel_max:g} rad/s x '
                       f'{wheel_radius:g} m = {top:.3g} m/s): it cannot be tracked')]


def check_scene(obstacles: Obstacles, reference: Optional[Reference] = None,
                start: Optional[Sequence[float]] = None, omega_wheel_max: float = math.inf,
                wheel_radius: float = 0.0, control_rate: float = 45.0, delay: float = 0.0,
                horizon: float = 60.0, pose_timeout: float = 0.0,
                samples: Optional[ReferenceBlocks] = None) -> List[SceneIssue]:
    """Run every check that the given information allows (``samples``: check_reference)."""
    issues = check_disjoint(obstacles)
    if reference is not None:
        issues += check_reference(obstacles, reference, horizon, samples=samples)
    if math.isfinite(omega_wheel_max):
        issues += check_margin(obstacles, omega_wheel_max, wheel_radius, control_rate, delay,
                               pose_timeout)
    if start is not None:
        issues += check_start(obstacles, float(start[0]), float(start[1]))
    return issues


def check_moving(obstacles: Obstacles, speeds: np.ndarray, robot_speed: float,
                 blind: float) -> List[SceneIssue]:
    """Check moving obstacles (docs/moving_obstacles.md) against the robot's top speed.

    An obstacle at least as fast as the robot (||v_oi|| >= robot_speed) can catch it from
    behind or corner it: no law avoids it, and a warning says so. Closing at
    robot_speed + ||v_oi||, the pair covers that times ``blind`` (the delay and one control
    period) before a command reacts; a warning is given where that eats more than
    1 / STOPPING_MARGIN of R - r.
    """
    speeds = np.asarray(speeds, dtype=float)
    issues = []
    faster = np.flatnonzero(speeds >= robot_speed)
    if faster.size:
        issues.append(SceneIssue(
            'warning', 'faster-obstacle', f'{faster.size} obstacle(s) ({_listed(faster)}) '
            f'move at up to {float(np.max(speeds[faster])):.3f} m/s, not slower than the '
            f"robot's top speed {robot_speed:.3f} m/s: avoidance is not possible (it can "
            'catch the robot)'))
    reach = (robot_speed + speeds) * blind
    small = np.flatnonzero((speeds > 0.0) & (obstacles.R - obstacles.r < STOPPING_MARGIN * reach))
    if small.size:
        issues.append(SceneIssue(
            'warning', 'moving-margin', f'{small.size} moving obstacle(s) ({_listed(small)})'
            f' have R - r small against the {float(np.max(reach[small])):.3f} m the robot '
            f'and the obstacle close in {blind * 1e3:.0f} ms: avoidance is not guaranteed'))
    return issues
