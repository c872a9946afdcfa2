"""plant.planar_body: both plants show their time, pose and heading the same way."""

from __future__ import annotations

import math

import pytest
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.plant.diff_drive import DiffDrive
from vfo_avoid_ros.plant.drive import Mtv3Drive
from vfo_avoid_ros.plant.planar_body import PlanarBody


@pytest.mark.parametrize('kind', [Mtv3Drive, DiffDrive])
def test_a_plant_shows_the_wrapped_pose_and_the_unwrapped_heading(kind):
    drive = kind(DriveParams())
    assert isinstance(drive, PlanarBody)
    drive.reset(pose=(1.0, -2.0, 3.0 * math.pi), t=0.5)
    assert drive.time == 0.5
    assert drive.heading == pytest.approx(3.0 * math.pi)
    x, y, theta = drive.pose
    assert (x, y) == (1.0, -2.0) and theta == pytest.approx(math.pi)
