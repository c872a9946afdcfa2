"""Deadlock-free freezing (beyond the paper): a held reference never rests inside D.

When A1 is violated the point q_d held by the freezing (A2) can lie inside an obstacle's
zone D, where the robot would rest for ever at an equilibrium in Gamma. With
``advance_out_of_d`` the schedule asks this piece for the first trajectory point at least
``margin`` outside every D_i and holds that one instead; on release the reference never
goes back behind it (``freeze.ReferenceSchedule`` keeps that floor). No effect while the
reference keeps ``margin`` outside every D, which A1 asks for.
"""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.reference_types import Reference, ReferenceSample
from vfo_avoid_ros.control.zones import in_d

#: reference points in the first batch of a search (each next batch is twice as long)
SEARCH_BATCH = 64
#: slack of the pre-test [m]: a point is skipped only when it is this far inside a D
FILTER_SLACK = 1e-6
#: widening of a batch's obstacle search [m]: a point from ``Reference.sample`` may lie an
#: ulp off the vectorised position it had in the batch
BATCH_SLACK = 1e-6


class AdvanceOutOfD:
    """Finds where a held reference point inside D should move to; disabled without obstacles."""

    def __init__(self, margin: float = 0.05, search_step: float = 0.02,
                 search_horizon: float = 120.0) -> None:
        self.obstacles: Optional[Obstacles] = None   # None: disabled
        self.margin = margin                        # required distance beyond R_i [m]
        self.search_step = search_step              # trajectory search step [s]
        self.search_horizon = search_horizon        # how far ahead to search [s]
        self.advances = 0                           # held points moved out of D

    def inside_d(self, sample: ReferenceSample) -> bool:
        """Tell whether p_d is inside some D_i, or closer than ``margin`` to one.

        A point on the rim of D holds the robot in Gamma as surely as one inside, since
        w -> 0 at R.
        """
        obs = self.obstacles
        return obs is not None and len(obs) > 0 and obs.in_any_d(sample.x, sample.y,
                                                                 self.margin)

    def first_outside(self, reference: Reference, tau: float) -> float:
        """Return the first reference time >= tau whose point lies outside every D_i.

        ``tau`` itself when there is none within the search horizon. The candidates
        tau + k search_step go in growing batches. Per batch, the obstacles that can hold
        one of its points are found once (``Obstacles.around`` the batch's centre, widened
        by its radius); the points found well inside some D on them (vectorised
        positions) are skipped, and every other one is tested, in order, exactly as
        ``inside_d`` tests it, on those obstacles. So the answer is the one-by-one
        search's, at a fraction of its cost along thousands of zones.
        """
        end = min(reference.duration, tau + self.search_horizon)
        step = self.search_step
        k, size = 1, SEARCH_BATCH
        while tau + k * step <= end:
            ks = np.arange(k, k + size)
            ks = ks[tau + ks * step <= end]
            points = reference.positions(tau + ks * step)
            x, y, R = self._local(points)
            surely = np.any(in_d(np.hypot(points[:, :1] - x, points[:, 1:] - y), R,
                                 self.margin - FILTER_SLACK), axis=1)
            for kk in ks[~surely]:
                candidate = tau + int(kk) * step
                p = reference.sample(candidate)
                if not in_d(np.hypot(p.x - x, p.y - y), R, self.margin).any():
                    return candidate
            k, size = k + size, 2 * size
        return tau

    def _local(self, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return x, y, R of the obstacles whose widened D may hold one of ``points``.

        Rows (1, M): every obstacle whose l_i < R_i + margin at some point lies within
        the batch's radius of its centre, hence in ``around`` that centre with the radius
        added (BATCH_SLACK covers the sampled points' rounding).
        """
        obs = self.obstacles
        if obs is None or len(obs) == 0:
            empty = np.zeros((1, 0))
            return empty, empty, empty
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        radius = float(np.max(np.hypot(points[:, 0] - centre[0], points[:, 1] - centre[1])))
        x, y, R = obs.columns(obs.around(float(centre[0]), float(centre[1]),
                                         self.margin + radius + BATCH_SLACK))
        return x[None, :], y[None, :], R[None, :]

    def clearest(self, reference: Reference, tau: float) -> float:
        """Return the reference time in [tau, end] whose point lies farthest out of every D.

        The end is the reference's (its last point included) or ``search_horizon`` after
        tau; the candidates are tau + k search_step and that end. The clearance of a
        point is min_i (l_i - R_i) over the obstacles near it (``_local``); tau itself
        unless a candidate is strictly clearer.
        """
        end = min(reference.duration, tau + self.search_horizon)
        if not end > tau:
            return tau
        n = int(np.floor((end - tau) / self.search_step + 1e-9))
        times = np.append(tau + self.search_step * np.arange(n + 1), end)
        best, best_clearance = tau, -np.inf
        for i0 in range(0, times.size, SEARCH_BATCH):
            chunk = times[i0:i0 + SEARCH_BATCH]
            points = reference.positions(chunk)
            x, y, R = self._local(points)
            if x.size == 0:
                return float(chunk[0])
            clearance = np.min(np.hypot(points[:, :1] - x, points[:, 1:] - y) - R, axis=1)
            i = int(np.argmax(clearance))
            if clearance[i] > best_clearance:
                best, best_clearance = float(chunk[i]), float(clearance[i])
        return best

    def held_time(self, reference: Reference, tau: float) -> float:
        """Return the reference time to hold when freezing at tau (tau unless inside D).

        Inside D: the first point ``margin`` outside every D (``first_outside``); when
        the rest of the reference has none (it ends, or stays within the search horizon,
        within ``margin`` of some D), its point farthest out of every D (``clearest``):
        holding the point inside D would rest the robot in Gamma for good.
        """
        if not self.inside_d(reference.sample(tau)):
            return tau
        moved = self.first_outside(reference, tau)
        if moved == tau:
            moved = self.clearest(reference, tau)
        if moved > tau:
            self.advances += 1
        return moved
