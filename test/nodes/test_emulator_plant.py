"""nodes.emulator_plant: the running drive and camera, their epoch, restarts and faults."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.nodes.emulator_plant import EmulatorPlant
from vfo_avoid_ros.plant.diff_drive import DiffDrive
from vfo_avoid_ros.plant.drive import Mtv3Drive

OBSTACLES = np.array([[1.0, 2.0, 0.1, 0.5]])


def test_nothing_runs_before_the_start():
    plant = EmulatorPlant()
    assert not plant.started and plant.drive is None and plant.vision is None
    assert plant.time == -1.0
    plant.set_faults(DriveParams(frame_loss=0.5))   # no drive yet: nothing to change


@pytest.mark.parametrize('name, kind', [('mtv3', Mtv3Drive), ('diff_drive', DiffDrive)])
def test_start_makes_the_named_plant_at_its_epoch(name, kind):
    plant = EmulatorPlant()
    plant.start(DriveParams(plant=name), 5 * 10**9, OBSTACLES)
    assert plant.started and isinstance(plant.drive, kind)
    assert plant.time == 0.0 and plant.vision is not None
    assert plant.clock_ns(1.25) == 6_250_000_000
    assert plant.drive_time(6_250_000_000) == pytest.approx(1.25)


def test_a_restart_keeps_the_ground_truth_and_takes_the_pose():
    plant = EmulatorPlant()
    plant.start(DriveParams(), 0, OBSTACLES)
    monitor = plant.drive.monitor
    plant.drive.advance_to(0.5)
    plant.start(DriveParams(), 10**9, np.zeros((0, 4)), pose=(0.3, -0.2, 1.0))
    assert plant.drive.monitor is monitor          # what was seen is kept
    assert plant.time == 0.0 and plant.epoch_ns == 10**9
    assert plant.drive.pose == pytest.approx((0.3, -0.2, 1.0))


def test_set_faults_changes_the_link_and_the_camera():
    plant = EmulatorPlant()
    plant.start(DriveParams(), 0, OBSTACLES)
    new = dataclasses.replace(DriveParams(), transport_delay=0.03, delay_jitter=0.01,
                              frame_loss=0.25, pose_drop=0.5)
    plant.set_faults(new)
    link = plant.drive.link
    assert (link.delay, link.jitter, link.loss) == (0.03, 0.01, 0.25)
    assert plant.drive.params is new and plant.vision.params is new
