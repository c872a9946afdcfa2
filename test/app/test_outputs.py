"""No verb replaces recorded results silently: --overwrite or a clear refusal."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.app.outputs import claim_outputs, OutputExistsError

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def test_claim_refuses_occupied_outputs_and_overwrite_removes_them(tmp_path):
    bag = tmp_path / 'bag'
    bag.mkdir()
    (bag / 'x.mcap').write_bytes(b'data')
    empty = tmp_path / 'empty'
    empty.mkdir()
    with pytest.raises(OutputExistsError, match='--overwrite'):
        claim_outputs([empty, bag], overwrite=False)
    assert (bag / 'x.mcap').exists()
    claim_outputs([empty], overwrite=False)          # an empty folder holds nothing
    claim_outputs([bag], overwrite=True)
    assert not bag.exists()


def test_simulate_twice_is_refused_then_replaced_with_overwrite(tmp_path, capsys):
    out = tmp_path / 'sim'
    args = ['simulate', str(CONFIG / 'experiment1.yaml'), '--out', str(out),
            '--duration', '1']
    assert main(args) == 0
    first = (out / 'summary.json').read_text()
    (out / 'summary.json').write_text(json.dumps({'edited': True}))
    assert main(args) == 2
    assert 'already exists' in capsys.readouterr().err
    assert json.loads((out / 'summary.json').read_text()) == {'edited': True}
    assert main(args + ['--overwrite']) == 0
    assert (out / 'summary.json').read_text() == first


def test_experiment_refuses_an_existing_bag(tmp_path, capsys):
    out = tmp_path / 'exp'
    (out / 'bag').mkdir(parents=True)
    (out / 'bag' / 'metadata.yaml').write_text('recorded: yes\n')
    assert main(['experiment', str(CONFIG / 'experiment1.yaml'), '--out', str(out),
                 '--duration', '1']) == 2
    assert 'already exists' in capsys.readouterr().err
    assert (out / 'bag' / 'metadata.yaml').read_text() == 'recorded: yes\n'
