"""Deadlock-free freezing (beyond the paper): a held reference never rests inside D.

When A1 is violated the point q_d held by the freezing (A2) can lie inside an obstacle's
zone D, where the robot would rest for ever at an equilibrium in Gamma. With
``advance_out_of_d`` the schedule asks this piece for the first trajectory point at least
``margin`` outside every D_i and holds that one instead; on release the reference never
goes back behind it (``freeze.ReferenceSchedule`` keeps that floor). No effect while the
reference keeps ``margin`` outside every D, which A1 asks for.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.reference_types import Reference, ReferenceSample
from vfo_avoid_ros.control.zones import in_d

#: reference points in the first batch of a search (each next batch is twice as long)
SEARCH_BATCH = 64
#: nearest obstacle centres looked at per point by the batch pre-test
NEIGHBOURS = 8
#: slack of the pre-test [m]: a point is skipped only when it is this far inside a D
FILTER_SLACK = 1e-6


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
        tau + k search_step are pre-tested in growing batches (vectorised positions, the
        nearest obstacle centres from a k-d tree): a point found well inside some D is
        skipped, every other one is tested exactly as ``inside_d`` tests it, in order. So
        the answer is the one-by-one search's, at a fraction of its cost along thousands
        of zones.
        """
        end = min(reference.duration, tau + self.search_horizon)
        step = self.search_step
        k, size = 1, SEARCH_BATCH
        while tau + k * step <= end:
            ks = np.arange(k, k + size)
            ks = ks[tau + ks * step <= end]
            for kk in ks[~self._surely_inside(reference.positions(tau + ks * step))]:
                candidate = tau + int(kk) * step
                if not self.inside_d(reference.sample(candidate)):
                    return candidate
            k, size = k + size, 2 * size
        return tau

    def _surely_inside(self, points: np.ndarray) -> np.ndarray:
        """Tell, per point, whether it lies more than FILTER_SLACK inside some widened D."""
        obs = self.obstacles
        if obs is None or len(obs) == 0:
            return np.zeros(len(points), dtype=bool)
        k = min(NEIGHBOURS, len(obs))
        reach = float(obs.R.max()) + self.margin
        dist, index = obs.centre_tree().query(points, k=k, distance_upper_bound=reach)
        dist, index = dist.reshape(len(points), k), index.reshape(len(points), k)
        found = index < len(obs)
        radius = np.where(found, obs.R[np.minimum(index, len(obs) - 1)], -np.inf)
        return np.any(found & in_d(dist, radius, self.margin - FILTER_SLACK), axis=1)

    def held_time(self, reference: Reference, tau: float) -> float:
        """Return the reference time to hold when freezing at tau (tau unless inside D)."""
        if not self.inside_d(reference.sample(tau)):
            return tau
        moved = self.first_outside(reference, tau)
        if moved > tau:
            self.advances += 1
        return moved
