"""Write what every run produces: summary.json, a printed table and the figures."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Dict, Mapping, Optional

import numpy as np
from vfo_avoid_ros.evaluation.metrics import compute_metrics, format_table


def summarise(trace: Mapping[str, np.ndarray], obstacles: np.ndarray,
              omega_max: Optional[float] = None,
              extra: Optional[Mapping[str, Any]] = None,
              true_pose: Optional[np.ndarray] = None,
              truth: Optional[Mapping[str, Any]] = None,
              robot_radius: float = 0.0) -> Dict[str, Any]:
    """Return the compute_metrics of one run plus any extra entries (JSON-safe)."""
    summary = compute_metrics(trace, obstacles, omega_max=omega_max, true_pose=true_pose,
                              truth=truth, robot_radius=robot_radius)
    if extra:
        summary.update(extra)
    return summary


def write_run(out: Path, trace: Mapping[str, np.ndarray], obstacles: np.ndarray,
              omega_max: Optional[float], title: str,
              extra: Optional[Mapping[str, Any]] = None, figures: bool = True,
              true_pose: Optional[np.ndarray] = None,
              truth: Optional[Mapping[str, Any]] = None,
              robot_radius: float = 0.0) -> Dict[str, Any]:
    """Write out/summary.json and out/figures/*.png; return the summary."""
    from vfo_avoid_ros.evaluation.figures import (
        make_figures,  # matplotlib only when figures are made
    )

    out.mkdir(parents=True, exist_ok=True)
    summary = summarise(trace, obstacles, omega_max, extra, true_pose, truth, robot_radius)
    (out / 'summary.json').write_text(json.dumps(summary, indent=2, allow_nan=False) + '\n')
    if figures:
        make_figures(trace, obstacles, out / 'figures', omega_max=omega_max, title=title)
    return summary


def print_table(label: str, summary: Mapping[str, Any]) -> None:
    """Print one run's metrics as an aligned table (nested entries stay in the JSON)."""
    flat = {k: v for k, v in summary.items() if not isinstance(v, (dict, list))
            or k == 'min_clearance_per_obstacle_m'}
    print(format_table({label: flat}))
