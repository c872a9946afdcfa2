"""Monte-Carlo runs of the offline simulator over random scenes, with and without faults.

Scene k of a campaign with seed S is drawn from ``numpy.random.default_rng([S, k])``, so
any failure is reproduced by ``scene_experiment(S, k, ...)`` alone.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Tuple

import numpy as np
from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.config.params import FREEZE_MODES
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.zones import gamma_mask
from vfo_avoid_ros.evaluation.metrics import compute_metrics
from vfo_avoid_ros.evaluation.random_scenes import random_experiment
from vfo_avoid_ros.plant.simulator import SimResult, simulate

#: ||e|| below this within ``CONVERGE_WINDOW`` s of the last exit from Gamma = converged.
CONVERGE_EPS = 0.01
CONVERGE_WINDOW = 20.0
#: a run that ends after this long without leaving Gamma is a deadlock [s]
DEADLOCK_TIME = 10.0


@dataclass
class SceneOutcome:
    """What one random scene did."""

    seed: int
    index: int
    freeze_mode: str
    obstacles: int
    collisions: int          # drive steps inside Delta (true motion at the drive rate)
    min_clearance: float     # true minimum of l_i - r_i over the drive steps [m]
    converged: bool          # true pose within CONVERGE_EPS of the scheduled reference
    ends_in_gamma: bool
    deadlocked: bool         # in Gamma for the last DEADLOCK_TIME seconds of the run
    saddle_events: int
    converged_nominal: bool = False   # ... of the nominal reference p_d(t)
    final_error_m: float = float('nan')   # true distance to p_d(t) at the end [m]


@dataclass
class CampaignReport:
    """All outcomes of a campaign and their totals."""

    outcomes: List[SceneOutcome] = field(default_factory=list)

    @property
    def scenes(self) -> int:
        return len(self.outcomes)

    @property
    def collisions(self) -> int:
        return sum(o.collisions for o in self.outcomes)

    @property
    def converged_fraction(self) -> float:
        return sum(o.converged for o in self.outcomes) / max(1, self.scenes)

    @property
    def deadlocks(self) -> int:
        """Runs stuck in Gamma for their last DEADLOCK_TIME seconds (held inside D)."""
        return sum(o.deadlocked for o in self.outcomes)

    @property
    def min_clearance(self) -> float:
        return min((o.min_clearance for o in self.outcomes), default=float('inf'))

    def failures(self) -> List[Dict[str, Any]]:
        """Every scene that collided or did not converge, with what reproduces it."""
        return [dataclasses.asdict(o) for o in self.outcomes
                if o.collisions or not o.converged]


def scene_experiment(seed: int, index: int, base: Optional[Experiment] = None,
                     max_obstacles: int = 10, duration: float = 60.0,
                     start_outside_d: bool = False) -> Experiment:
    """Scene ``index`` of campaign ``seed``; freeze modes cycle none, jump, resume."""
    rng = np.random.default_rng([seed, index])
    mode = FREEZE_MODES[index % len(FREEZE_MODES)]
    return random_experiment(rng, base, max_obstacles, duration, mode, start_outside_d)


def crossing_experiment(seed: int, index: int, base: Optional[Experiment] = None,
                        max_obstacles: int = 3, duration: float = 40.0) -> Experiment:
    """Scene ``index`` of campaign ``seed`` with an obstacle on the reference (A1 violated).

    A random scene whose reference passes through one obstacle's zone D (placed on
    p_d(t) for a t drawn in 5-15 s); freeze modes alternate jump, resume.
    """
    exp = scene_experiment(seed, index, base, max_obstacles, duration)
    rng = np.random.default_rng([seed, index, 7])
    ref = make_reference(exp.scenario)
    p = ref.sample(float(rng.uniform(5.0, 15.0)))
    rows = np.asarray(exp.scenario.obstacles).reshape(-1, 4)
    keep = [row for row in rows if np.hypot(row[0] - p.x, row[1] - p.y) > row[3] + 0.35]
    obstacles = np.vstack([[p.x, p.y, 0.1, 0.3]] + keep)
    scenario = dataclasses.replace(exp.scenario, obstacles=tuple(obstacles.ravel().tolist()))
    mode = ('jump', 'resume')[index % 2]
    return dataclasses.replace(exp, scenario=scenario, controller=dataclasses.replace(
        exp.controller, freeze_mode=mode))


def window_flags(result: SimResult, m: Mapping[str, Any]) -> Tuple[bool, bool, bool]:
    """Return (converged, ends_in_gamma, deadlocked) of a run from its compute_metrics ``m``.

    Converged: the error to the scheduled reference stays below CONVERGE_EPS from a step
    within CONVERGE_WINDOW s of the last exit from Gamma to the end of the run (on the
    true pose). Deadlocked: in Gamma for the last DEADLOCK_TIME seconds.
    """
    truth = result.true_pose
    t = truth[:, 0]
    in_gamma = gamma_mask(truth[:, 1], truth[:, 2], result.obstacles)
    last = int(np.flatnonzero(in_gamma)[-1]) + 1 if in_gamma.any() else 0
    left_gamma = t[min(last, len(t) - 1)] - t[0]
    converged = bool(m['converged'] and m['convergence_time_s'] - left_gamma
                     <= CONVERGE_WINDOW)
    outside = np.flatnonzero(~in_gamma)
    stuck_since = t[outside[-1] + 1] if outside.size and outside[-1] + 1 < len(t) else t[0]
    deadlocked = bool(in_gamma[-1] and t[-1] - stuck_since >= DEADLOCK_TIME)
    return converged, bool(in_gamma[-1]), deadlocked


def evaluate(experiment: Experiment, seed: int = 0, index: int = 0) -> SceneOutcome:
    """Simulate one experiment and judge it on the ground truth.

    Collisions and clearance come from the drive-rate monitor; the tracking errors and
    the zones from the true pose at each control step; convergence as ``window_flags``.
    """
    result = simulate(experiment)
    m = compute_metrics(result.trace, result.obstacles, CONVERGE_EPS,
                        true_pose=result.true_pose, truth=result.truth.as_dict())
    converged, ends_in_gamma, deadlocked = window_flags(result, m)
    clearance = result.truth.min_clearance
    final = m['final_error_m']
    return SceneOutcome(seed, index, experiment.controller.freeze_mode,
                        len(result.obstacles), int(m['collisions']), float(clearance),
                        converged, ends_in_gamma, deadlocked, len(result.saddle_events),
                        bool(m['converged_nominal']),
                        float('nan') if final is None else float(final))


def run_campaign(scenes: int, seed: int = 1, base: Optional[Experiment] = None,
                 modify: Optional[Callable[[Experiment], Experiment]] = None,
                 max_obstacles: int = 10, duration: float = 60.0,
                 progress: Optional[Callable[[int], None]] = None,
                 start_outside_d: bool = False) -> CampaignReport:
    """Simulate ``scenes`` random scenes; ``modify`` may inject faults into each."""
    report = CampaignReport()
    for k in range(scenes):
        experiment = scene_experiment(seed, k, base, max_obstacles, duration,
                                      start_outside_d)
        if modify is not None:
            experiment = modify(experiment)
        report.outcomes.append(evaluate(experiment, seed, k))
        if progress is not None:
            progress(k + 1)
    return report


def with_drive(**changes: Any) -> Callable[[Experiment], Experiment]:
    """Return a ``modify`` that changes drive (fault) parameters of every scene."""
    def modify(experiment: Experiment) -> Experiment:
        return dataclasses.replace(experiment,
                                   drive=dataclasses.replace(experiment.drive, **changes))
    return modify


#: Fault sweeps: parameter of DriveParams and the levels tried.
FAULT_LEVELS: Dict[str, Iterable[float]] = {
    'transport_delay': (0.0, 0.022, 0.05, 0.075, 0.1),
    'frame_loss': (0.0, 0.01, 0.05, 0.1, 0.2),
    'pose_noise_xy': (0.0, 0.002, 0.005, 0.01, 0.02),
    'pose_noise_theta': (0.0, 0.005, 0.01, 0.02, 0.05),
    'pose_latency': (0.0, 0.02, 0.05, 0.1),
    'pose_drop': (0.0, 0.05, 0.1, 0.2, 0.4),
}
