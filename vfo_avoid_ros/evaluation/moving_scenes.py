"""Random moving-obstacle scenes (issue 27): an obstacle crossing the path or coming head-on.

Scene k of a campaign with seed S is drawn from ``numpy.random.default_rng([S, k, 27])``
on the campaign's base experiment (a straight line reference, the robot plant): the
reference speed, the obstacle's speed, the command delay and the zone width R - r, each
uniform in its range, and where the obstacle meets the path (``MEET_TIME`` after the
start, up to ``OFFSET`` off it). ``MovingScene`` is what was drawn, so an analysis can
relate a run's outcome to it (``scene_values``).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple, Sequence

import numpy as np
from vfo_avoid_ros.config.experiment import Experiment

#: when p_d reaches the meeting point [s]: a range drawn from
MEET_TIME = (8.0, 12.0)
#: largest lateral offset of the meeting point from the path [m]
OFFSET = 0.05
#: the obstacle's own radius r [m]
RADIUS = 0.1
#: the run goes on this long after the meeting [s]
AFTER = 20.0


class MovingScene(NamedTuple):
    """What one scene drew."""

    robot_speed: float      # the reference's speed [m/s]
    obstacle_speed: float   # ||v_o|| [m/s]
    delay: float            # command transport delay [s]
    zone_width: float       # R - r [m]
    meet_time: float        # when p_d passes the meeting point [s]
    offset: float           # the meeting point's distance off the path [m]
    seed: int               # the drive's seed (noise)


def draw_scene(seed: int, index: int, robot_speed: Sequence[float],
               obstacle_speed: Sequence[float], delay: Sequence[float],
               zone_width: Sequence[float]) -> MovingScene:
    """Draw scene ``index`` of campaign ``seed`` (each range [low, high])."""
    rng = np.random.default_rng([seed, index, 27])
    return MovingScene(float(rng.uniform(*robot_speed)), float(rng.uniform(*obstacle_speed)),
                       float(rng.uniform(*delay)), float(rng.uniform(*zone_width)),
                       float(rng.uniform(*MEET_TIME)), float(rng.uniform(-OFFSET, OFFSET)),
                       int(rng.integers(2**31)))


def moving_experiment(base: Experiment, motion: str, scene: MovingScene) -> Experiment:
    """Return ``base`` with one obstacle moving as ``motion`` says ('crossing', 'head_on').

    The base's reference is a line; its speed, duration and the obstacle follow ``scene``.
    """
    s = base.scenario
    distance = scene.robot_speed * scene.meet_time
    heading = s.line_heading
    along = np.array([np.cos(heading), np.sin(heading)])
    normal = np.array([-along[1], along[0]])
    meet = np.asarray(s.center) + distance * along + scene.offset * normal
    duration = scene.meet_time + AFTER
    scenario = dataclasses.replace(
        s, line_speed=scene.robot_speed, duration=duration, obstacle_motion=motion,
        obstacle_speed=scene.obstacle_speed,
        obstacles=(float(meet[0]), float(meet[1]), RADIUS, RADIUS + scene.zone_width))
    drive = dataclasses.replace(base.drive, seed=scene.seed, transport_delay=scene.delay)
    return dataclasses.replace(base, scenario=scenario, drive=drive, duration=duration)
