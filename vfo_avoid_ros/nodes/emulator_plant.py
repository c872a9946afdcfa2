"""The drive emulator's running plant: the drive, the camera and their epoch.

``EmulatorPlant`` holds what the clock modes start and restart: the plant that
``plant`` names (plant.simulator.make_drive), the camera (plant.vision.VisionSensor) and
the clock time of their drive time 0. The ground truth's monitor spans restarts (a clock
jump keeps what was seen). No ROS here: the node and its collaborators share one.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.conversion.messages import seconds_to_ns
from vfo_avoid_ros.plant.ground_truth import ClearanceMonitor
from vfo_avoid_ros.plant.simulator import make_drive
from vfo_avoid_ros.plant.vision import VisionSensor


class EmulatorPlant:
    """The drive and the camera, None until a clock mode starts them."""

    def __init__(self) -> None:
        self.drive: Any = None      # plant.drive.Mtv3Drive or plant.diff_drive.DiffDrive
        self.vision: Optional[VisionSensor] = None
        self.epoch_ns = 0           # stamps = epoch + drive time

    @property
    def started(self) -> bool:
        """Whether a drive runs."""
        return self.drive is not None

    @property
    def time(self) -> float:
        """Drive time since the epoch [s] (-1 before the start)."""
        return -1.0 if self.drive is None else self.drive.time

    def start(self, params: DriveParams, epoch_ns: int, obstacles: np.ndarray,
              pose: Optional[tuple] = None) -> None:
        """Start a new drive and camera at time 0 = ``epoch_ns`` (at ``pose`` if given).

        ``obstacles``: the rows [x, y, r, R] of a first ground-truth monitor (a restart
        keeps the monitor it had).
        """
        self.epoch_ns = int(epoch_ns)
        monitor = self.drive.monitor if self.drive is not None else None
        self.drive = make_drive(params)
        if pose is not None:
            self.drive.reset(pose=pose)
        self.drive.monitor = monitor or ClearanceMonitor(obstacles)
        self.vision = VisionSensor(params)

    def set_faults(self, params: DriveParams) -> None:
        """Take the live link and camera faults of ``params`` (nothing before the start)."""
        if self.drive is None:
            return
        link = self.drive.link
        link.delay, link.jitter, link.loss = (params.transport_delay, params.delay_jitter,
                                              params.frame_loss)
        self.drive.params = params
        self.vision.params = params

    def clock_ns(self, t: float) -> int:
        """Return the clock time [ns] of drive time ``t`` [s]."""
        return self.epoch_ns + seconds_to_ns(t)

    def drive_time(self, clock_ns: int) -> float:
        """Return the drive time [s] of the clock time ``clock_ns``."""
        return (clock_ns - self.epoch_ns) * 1e-9
