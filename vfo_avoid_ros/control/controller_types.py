"""The ``Controller`` protocol: what the offline simulator (and a comparison) drives.

``controller.VfoController`` (the paper's law) and the baselines of ``control.baselines``
satisfy it: configured with obstacles and a reference, stepped once per measured pose,
told when a step's command is out, and asked for the saddle-point stays it detected.
"""

from __future__ import annotations

from typing import Optional, Protocol, runtime_checkable, Sequence

import numpy as np
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.controller import ControlOutput
from vfo_avoid_ros.control.freeze import ReferenceSchedule
from vfo_avoid_ros.control.reference_types import Reference
from vfo_avoid_ros.control.saddle import SaddleEvent


@runtime_checkable
class Controller(Protocol):
    """A tracking law with its obstacles and reference schedule (None before a reference)."""

    obstacles: Obstacles
    schedule: Optional[ReferenceSchedule]

    def set_obstacles(self, obstacles: np.ndarray) -> None:
        """Replace the obstacle list by an (M, 4) array of rows [x, y, r, R]."""
        ...

    def set_reference(self, reference: Reference, start_time: float = 0.0) -> None:
        """Track a reference whose time 0 is clock time ``start_time``."""
        ...

    def step(self, t: float, x: float, y: float, theta: float,
             now: Optional[float] = None) -> ControlOutput:
        """Compute the wheel commands for the pose (x, y, theta) measured at time t."""
        ...

    def between_steps(self) -> None:
        """Prepare the next step once a step's command is out (no command changes)."""
        ...

    @property
    def saddle_events(self) -> Sequence[SaddleEvent]:
        """Return the stays at the saddle point of Remark 4.1 detected so far."""
        ...
