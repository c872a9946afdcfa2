"""The moving-obstacle scene generator of campaigns (config/campaigns/moving_*.yaml)."""

from __future__ import annotations

from pathlib import Path

import pytest
from vfo_avoid_ros.evaluation.campaign import load_campaign
from vfo_avoid_ros.evaluation.campaign.spec import CampaignError, parse_campaign

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize('name', ['moving_crossing', 'moving_head_on'])
def test_the_moving_campaigns_draw_their_scenes_in_their_ranges(name):
    campaign = load_campaign(ROOT / 'config' / 'campaigns' / f'{name}.yaml', 30)
    assert set(campaign.variants) == {'velocity', 'static'}
    for k in range(30):
        s = campaign.moving_scene(k)
        assert 0.1 <= s.robot_speed <= 0.3 and 0.05 <= s.obstacle_speed <= 0.3
        assert 0.0 <= s.delay <= 0.1 and 0.1 <= s.zone_width <= 0.3
        exp = campaign.scene(k)
        assert exp.scenario.obstacle_motion == name[len('moving_'):]
        assert exp.scenario.line_speed == s.robot_speed
        assert exp.scenario.obstacles[3] - exp.scenario.obstacles[2] == pytest.approx(
            s.zone_width)
        assert exp.drive.transport_delay == s.delay and exp.drive.plant == 'diff_drive'
    assert campaign.moving_scene(3) == campaign.moving_scene(3)   # the seed says it all


def test_a_moving_generator_needs_a_base_and_ranges():
    doc = {'scenes': 2, 'scene': {'generator': 'moving'}}
    with pytest.raises(CampaignError, match='needs base'):
        parse_campaign(doc, 'x')
    base = load_campaign(ROOT / 'config' / 'campaigns' / 'moving_crossing.yaml', 1).base
    for bad in ({'motion': 'sideways'}, {'robot_speed': [0.3, 0.1]}, {'delay': 0.1}):
        with pytest.raises(CampaignError):
            parse_campaign({'scenes': 2, 'scene': {'generator': 'moving', **bad}}, 'x',
                           base=base)
