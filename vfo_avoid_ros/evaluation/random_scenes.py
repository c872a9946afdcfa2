"""Random scenes that satisfy the paper's assumptions, for property tests and Monte-Carlo.

A scene is a Lissajous-type reference (figure eights and ellipses, top speed below the
wheel limit), 1 to N circular obstacles placed so that the reference stays outside every
D_i (A1) and the D_i are pairwise disjoint (A3), and a start pose outside Delta.

Scene k of a campaign with seed S is drawn from ``numpy.random.default_rng([S, k])``
(``scene_experiment``), so any failure is reproduced by its seed and index alone;
``crossing_experiment`` puts an obstacle on the reference (A1 violated). A finite
``reference_duration`` ends the reference at rest there (a run longer than it judges
whether the robot arrives at the end); the default, inf, keeps it periodic. A
``reference_ramp`` > 0 slows it to that rest over its last seconds
(``control.end_ramp``), as a Path a robot is given does; 0 stops it at once.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Optional, Sequence

import numpy as np
from scipy.spatial import cKDTree
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.config.params import ControllerParams, FREEZE_MODES, ScenarioParams
from vfo_avoid_ros.control.reference_types import Reference
from vfo_avoid_ros.control.references import make_reference

#: (frequency ratio, phase of y) of the reference families drawn from.
FAMILIES = (((1.0, 2.0), 0.0), ((2.0, 1.0), 0.0), ((1.0, 1.0), np.pi / 2))
#: r and R of the obstacle a crossing scene puts on its reference [m]
CROSSING_r, CROSSING_R = 0.1, 0.3
#: draws of the crossing time before the last one is kept
CROSSING_TRIES = 100


def random_reference(rng: np.random.Generator, top_speed: float,
                     direction: int = 1) -> ScenarioParams:
    """Draw a periodic reference centred near the origin with speed at most ``top_speed``."""
    (a, b), phase = FAMILIES[rng.integers(len(FAMILIES))]
    ax, ay = rng.uniform(0.3, 0.9, size=2)
    peak = np.hypot(a * ax, b * ay)          # |p'| <= w * hypot(a ax, b ay)
    w = rng.uniform(0.5, 1.0) * top_speed / peak
    return ScenarioParams(trajectory='lissajous', center=(0.0, 0.0),
                          amplitude=(float(ax), float(ay)),
                          frequency=(float(a * w), float(b * w)),
                          phase=(0.0, float(phase + rng.uniform(-0.3, 0.3))),
                          direction=direction)


def place_obstacles(rng: np.random.Generator, scenario: ScenarioParams, count: int,
                    horizon: float, margin: float = 0.02, tries: int = 2000) -> np.ndarray:
    """Up to ``count`` obstacles off the reference (A1) and apart from each other (A3)."""
    ref = make_reference(scenario)
    pts = ref.positions(np.arange(0.0, horizon, 0.05))
    lo, hi = pts.min(axis=0) - 0.4, pts.max(axis=0) + 0.4
    rows = []
    for _ in range(tries):
        if len(rows) == count:
            break
        r = rng.uniform(0.05, 0.15)
        R = r + rng.uniform(0.15, 0.3)
        c = rng.uniform(lo, hi)
        if np.min(np.hypot(*(pts - c).T)) < R + margin:
            continue
        if any(np.hypot(*(c - row[:2])) < R + row[3] for row in rows):
            continue
        rows.append(np.array([c[0], c[1], r, R]))
    return np.array(rows).reshape(-1, 4)


def random_start(rng: np.random.Generator, scenario: ScenarioParams,
                 obstacles: np.ndarray, outside_d: bool = False) -> tuple:
    """Draw a start pose outside every Delta_i, mostly behind an obstacle seen from p_d(0).

    Starting behind the obstacle nearest to the reference's first point (as experiment 1
    does near the saddle point) makes the robot pass through Gamma on its way.
    ``outside_d`` keeps the start out of every D_i, so the closest approach is the
    controller's doing and not the start's.
    """
    p0 = make_reference(scenario).sample(0.0)
    while True:
        if len(obstacles) and rng.random() < 0.8:
            ox, oy, r, R = obstacles[np.argmin(np.hypot(obstacles[:, 0] - p0.x,
                                                        obstacles[:, 1] - p0.y))]
            away = np.arctan2(oy - p0.y, ox - p0.x) + rng.uniform(-0.6, 0.6)
            dist = rng.uniform(R if outside_d else r + 0.02, R + 0.25)
            x, y = ox + dist * np.cos(away), oy + dist * np.sin(away)
        else:
            x, y = p0.x + rng.uniform(-0.5, 0.5), p0.y + rng.uniform(-0.5, 0.5)
        dists = np.hypot(obstacles[:, 0] - x, obstacles[:, 1] - y)
        if np.all(dists > (obstacles[:, 3] if outside_d else obstacles[:, 2] + 0.01)):
            return (float(x), float(y), float(rng.uniform(-np.pi, np.pi)))


def random_experiment(rng: np.random.Generator, base: Optional[Experiment] = None,
                      max_obstacles: int = 3, duration: float = 25.0,
                      freeze_mode: Optional[str] = None,
                      start_outside_d: bool = False,
                      reference_duration: float = math.inf,
                      reference_ramp: float = 0.0) -> Experiment:
    """Draw a random experiment satisfying A1 and A3, built on ``base``'s gains and drive.

    The reference ends at rest at ``reference_duration`` (inf: periodic), slowing to it
    over the last ``reference_ramp`` seconds (0: at once); A1 is kept over ``duration``,
    the end point included.
    """
    base = base or Experiment(ControllerParams(), DriveParams(), ScenarioParams())
    c = base.controller
    top_speed = 0.7 * c.omega_wheel_max * c.wheel_radius
    scenario = dataclasses.replace(random_reference(rng, top_speed, int(rng.choice([-1, 1]))),
                                   duration=reference_duration, end_ramp=reference_ramp)
    obstacles = place_obstacles(rng, scenario, int(rng.integers(1, max_obstacles + 1)),
                                duration)
    scenario = dataclasses.replace(scenario, obstacles=tuple(obstacles.ravel().tolist()))
    drive = dataclasses.replace(base.drive, initial_pose=random_start(rng, scenario, obstacles,
                                                                      start_outside_d),
                                seed=int(rng.integers(2**31)))
    if freeze_mode is not None:
        c = dataclasses.replace(c, freeze_mode=freeze_mode)
    return Experiment(c, drive, scenario, duration)


def obstacle_field(reference: Reference, count: int, horizon: float,
                   keep: Optional[np.ndarray] = None, start: Optional[Sequence[float]] = None,
                   r: float = 0.01, R: float = 0.025, clearance: float = 0.02,
                   gap: float = 0.005, resolution: float = 0.02) -> np.ndarray:
    """Return ``count`` small obstacles packed as densely as A1 and A3 allow round a path.

    A load for the controller that is as hard as a perception node's obstacle list can be:
    a square grid of spacing 2 R + ``gap`` (disjoint zones D_i, A3) centred on the
    reference's bounding box, from which every cell is dropped whose D_i comes within
    ``clearance`` of the reference over ``horizon`` (A1), of ``start`` or of the D of an
    obstacle in ``keep`` (those come first in the table). The cells nearest the path are
    kept, so the robot's path runs through the field. ValueError if the box cannot hold
    ``count`` obstacles, which only happens for absurd counts.
    """
    kept = np.zeros((0, 4)) if keep is None else np.asarray(keep, dtype=float).reshape(-1, 4)
    end = min(reference.duration, horizon)
    path = reference.positions(np.arange(0.0, end + resolution, resolution))
    lo, hi = path.min(axis=0), path.max(axis=0)
    spacing = 2.0 * R + gap
    side = int(np.ceil(np.sqrt(count * 4.0))) + 1        # room for what A1 takes away
    centre = (lo + hi) / 2.0
    offsets = (np.arange(side) - (side - 1) / 2.0) * spacing
    gx, gy = np.meshgrid(centre[0] + offsets, centre[1] + offsets)
    cells = np.column_stack([gx.ravel(), gy.ravel()])
    to_path, _ = cKDTree(path).query(cells)
    free = to_path >= R + clearance
    if start is not None:
        free &= np.hypot(*(cells - np.asarray(start[:2], dtype=float)).T) >= R + clearance
    for x, y, _, R_keep in kept:
        free &= np.hypot(cells[:, 0] - x, cells[:, 1] - y) >= R_keep + R + gap
    order = np.flatnonzero(free)[np.argsort(to_path[free], kind='stable')]
    if order.size < count:
        raise ValueError(f'obstacle_field: room for {order.size} obstacles, not {count}')
    chosen = cells[order[:count]]
    field = np.column_stack([chosen, np.full(count, r), np.full(count, R)])
    return np.vstack([kept, field])


def scene_experiment(seed: int, index: int, base: Optional[Experiment] = None,
                     max_obstacles: int = 10, duration: float = 60.0,
                     start_outside_d: bool = False,
                     reference_duration: float = math.inf,
                     reference_ramp: float = 0.0) -> Experiment:
    """Scene ``index`` of campaign ``seed``; freeze modes cycle none, jump, resume."""
    rng = np.random.default_rng([seed, index])
    mode = FREEZE_MODES[index % len(FREEZE_MODES)]
    return random_experiment(rng, base, max_obstacles, duration, mode, start_outside_d,
                             reference_duration, reference_ramp)


def crossing_experiment(seed: int, index: int, base: Optional[Experiment] = None,
                        max_obstacles: int = 3, duration: float = 40.0,
                        reference_duration: float = math.inf,
                        reference_ramp: float = 0.0) -> Experiment:
    """Scene ``index`` of campaign ``seed`` with an obstacle on the reference (A1 violated).

    A random scene whose reference passes through one obstacle's zone D (placed on
    p_d(t) for a t drawn in 5-15 s; with a finite ``reference_duration``, drawn again
    until the reference's end, where the robot is to arrive, lies outside that obstacle's
    R); freeze modes alternate jump, resume. The obstacle is
    placed after the start was drawn: a start that lies within any obstacle's R then is
    drawn again (``random_start`` outside every D, from the same generator), so the
    robot never starts inside Delta or Gamma, where the law would stop it for good.
    """
    exp = scene_experiment(seed, index, base, max_obstacles, duration,
                           reference_duration=reference_duration,
                           reference_ramp=reference_ramp)
    rng = np.random.default_rng([seed, index, 7])
    ref = make_reference(exp.scenario)
    end = ref.sample(ref.duration) if math.isfinite(ref.duration) else None
    for _ in range(CROSSING_TRIES):
        p = ref.sample(float(rng.uniform(5.0, 15.0)))
        if end is None or np.hypot(p.x - end.x, p.y - end.y) > CROSSING_R + 0.02:
            break
    rows = np.asarray(exp.scenario.obstacles).reshape(-1, 4)
    keep = [row for row in rows
            if np.hypot(row[0] - p.x, row[1] - p.y) > row[3] + CROSSING_R + 0.05]
    obstacles = np.vstack([[p.x, p.y, CROSSING_r, CROSSING_R]] + keep)
    scenario = dataclasses.replace(exp.scenario, obstacles=tuple(obstacles.ravel().tolist()))
    drive = exp.drive
    x, y = drive.initial_pose[:2]
    if np.any(np.hypot(obstacles[:, 0] - x, obstacles[:, 1] - y) <= obstacles[:, 3]):
        drive = dataclasses.replace(drive, initial_pose=random_start(rng, scenario, obstacles,
                                                                     outside_d=True))
    mode = ('jump', 'resume')[index % 2]
    return dataclasses.replace(exp, scenario=scenario, drive=drive,
                               controller=dataclasses.replace(exp.controller, freeze_mode=mode))
