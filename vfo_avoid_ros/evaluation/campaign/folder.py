"""The output folder of a campaign: made ready, resumed, or refused.

A folder holding the same campaign (``Campaign.identity``, in DIR/campaign.json) resumes;
``overwrite`` removes the campaign outputs first; any other non-empty folder is refused.
"""

from __future__ import annotations

import json
from pathlib import Path
import shutil

from vfo_avoid_ros.evaluation.campaign.spec import Campaign
from vfo_avoid_ros.evaluation.campaign.values import CampaignError

#: the files a campaign folder holds (what ``overwrite`` removes)
OUTPUTS = ('results.csv', 'summary.json', 'campaign.json', 'campaign.yaml', 'table.md',
           'figures', 'seeds')


def prepare_folder(out: Path, campaign: Campaign, overwrite: bool) -> bool:
    """Make ``out`` ready for the campaign; return True when it resumes one there.

    A folder holding the same campaign (``Campaign.identity``) resumes; with
    ``overwrite`` the campaign outputs are removed first. Any other non-empty folder is
    refused (CampaignError) without ``overwrite``.
    """
    out = Path(out)
    marker = out / 'campaign.json'
    if out.exists() and not out.is_dir():
        raise CampaignError(f'{out} is a file, not a folder')
    if out.exists() and any(out.iterdir()):
        if overwrite:
            for name in OUTPUTS:
                target = out / name
                if target.is_dir():
                    shutil.rmtree(target)
                elif target.exists():
                    target.unlink()
        else:
            same = False
            if marker.exists():
                try:
                    same = json.loads(marker.read_text())['identity'] == campaign.identity()
                except (ValueError, KeyError):
                    same = False
            if not same:
                what = 'another campaign' if marker.exists() else 'files of something else'
                raise CampaignError(f'{out} holds {what}; give --overwrite to replace it, '
                                    'or another --out')
            return True
    out.mkdir(parents=True, exist_ok=True)
    marker.write_text(json.dumps({'name': campaign.name, 'identity': campaign.identity()},
                                 indent=1) + '\n')
    return False
