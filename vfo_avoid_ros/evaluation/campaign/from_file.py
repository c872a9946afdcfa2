"""A campaign file run into a folder, with its report: what ``vfo_avoid campaign`` does."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

from vfo_avoid_ros.evaluation.campaign.engine import CampaignResult, Progress, run_campaign
from vfo_avoid_ros.evaluation.campaign.report import write_report
from vfo_avoid_ros.evaluation.campaign.spec import load_campaign


def run_file(path: Path, out: Path, scenes: Optional[int] = None,
             workers: Optional[int] = None, scheduler: Any = None, overwrite: bool = False,
             progress: Optional[Progress] = None, figures: bool = True) -> CampaignResult:
    """Run a campaign file into ``out``: results.csv, summary.json, table.md, figures, seeds.

    Resumes a run of the same file there; refuses another campaign without ``overwrite``.
    ``scenes`` overrides the file's scene count; ``progress`` as in ``run_campaign``.
    """
    path = Path(path)
    campaign = load_campaign(path, scenes)
    result = run_campaign(campaign, Path(out), workers, scheduler, overwrite,
                          spec_text=path.read_text(encoding='utf-8'), progress=progress)
    result.summary = write_report(result, figures)
    return result
