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

from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.reference_types import Reference, ReferenceSample
from vfo_avoid_ros.control.zones import in_d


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
        return obs is not None and len(obs) > 0 and bool(
            in_d(obs.distances(sample.x, sample.y), obs.R, self.margin).any())

    def first_outside(self, reference: Reference, tau: float) -> float:
        """Return the first reference time >= tau whose point lies outside every D_i.

        ``tau`` itself when there is none within the search horizon.
        """
        end = min(reference.duration, tau + self.search_horizon)
        k = 1
        while tau + k * self.search_step <= end:
            candidate = tau + k * self.search_step
            if not self.inside_d(reference.sample(candidate)):
                return candidate
            k += 1
        return tau

    def held_time(self, reference: Reference, tau: float) -> float:
        """Return the reference time to hold when freezing at tau (tau unless inside D)."""
        if not self.inside_d(reference.sample(tau)):
            return tau
        moved = self.first_outside(reference, tau)
        if moved > tau:
            self.advances += 1
        return moved
