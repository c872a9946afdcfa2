"""docs/moving_obstacles.md: its table and figure come from the stamped moving results."""

from __future__ import annotations

from pathlib import Path

from benchmarks import tables

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / 'docs' / 'moving_obstacles.md'


def test_the_moving_table_is_generated_with_a_row_per_campaign():
    text = DOC.read_text()
    assert '<!-- BEGIN generated:moving -->' in text
    body = tables.moving()
    if tables.load('moving') is None:
        assert '_Not measured yet' in body
        return
    for campaign in ('crossing', 'head-on'):
        for law in ('with velocities', 'lists as static'):
            assert f'| {campaign} (' in body and law in body
    assert 'faster than the robot' in body


def test_the_crossing_figure_is_a_picture_the_document_shows():
    figure = ROOT / 'docs' / 'figures' / 'moving_crossing.png'
    assert '(figures/moving_crossing.png)' in DOC.read_text()
    data = figure.read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 20_000
