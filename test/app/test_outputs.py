"""No verb replaces recorded results silently: --overwrite or a clear refusal."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.app.outputs import claim_outputs, OutputExistsError

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def test_claim_refuses_occupied_outputs_and_overwrite_removes_nothing(tmp_path):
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
    assert (bag / 'x.mcap').read_bytes() == b'data'   # replaced only by a finished run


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


def _simulated(tmp_path, capsys):
    """Run simulate into tmp_path/sim; return the folder, its summary and figures."""
    out = tmp_path / 'sim'
    assert main(['simulate', str(CONFIG / 'experiment1.yaml'), '--out', str(out),
                 '--duration', '0.5']) == 0
    capsys.readouterr()
    return out, (out / 'summary.json').read_text(), sorted((out / 'figures').iterdir())


def _no_leftovers(folder: Path) -> None:
    assert [p.name for p in folder.iterdir() if p.name.startswith('.')] == []


def test_a_refused_config_with_overwrite_leaves_the_earlier_run(tmp_path, capsys):
    out, summary, figures = _simulated(tmp_path, capsys)
    bad = tmp_path / 'bad.yaml'
    bad.write_text('vfo_controller:\n  ros__parameters:\n    k_p: -1.0\n')
    for verb in ('simulate', 'experiment'):
        assert main([verb, str(bad), '--out', str(out), '--overwrite']) == 2
        assert capsys.readouterr().err.count('\n') == 1
        assert (out / 'summary.json').read_text() == summary
        assert sorted((out / 'figures').iterdir()) == figures
    _no_leftovers(tmp_path)


@pytest.mark.parametrize('failure, code', [(KeyboardInterrupt, 130), (RuntimeError, 1),
                                           (MemoryError, 1)])
def test_a_failed_or_interrupted_run_leaves_the_earlier_one(tmp_path, capsys, monkeypatch,
                                                            failure, code):
    out, summary, figures = _simulated(tmp_path, capsys)
    from vfo_avoid_ros.evaluation import report

    def broken(*args, **kwargs):
        (args[0] / 'summary.json').write_text('half written')
        raise failure('stop')

    monkeypatch.setattr(report, 'write_run', broken)
    assert main(['simulate', str(CONFIG / 'experiment1.yaml'), '--out', str(out),
                 '--duration', '0.5', '--overwrite']) == code
    assert capsys.readouterr().err.count('\n') == 1
    assert (out / 'summary.json').read_text() == summary
    assert sorted((out / 'figures').iterdir()) == figures
    _no_leftovers(tmp_path)


def _bag_folder(path: Path) -> bytes:
    path.mkdir(parents=True)
    (path / 'metadata.yaml').write_text('recorded: yes\n')
    (path / 'x_0.mcap').write_bytes(b'\x89MCAP0\r\n')
    return (path / 'x_0.mcap').read_bytes()


@pytest.mark.parametrize('verb', ['compare', 'analyse', 'recover'])
def test_an_output_that_is_holds_or_lies_inside_an_input_is_refused(tmp_path, capsys, verb):
    a, b = tmp_path / 'D' / 'a' / 'bag', tmp_path / 'D' / 'b' / 'bag'
    content = _bag_folder(a)
    _bag_folder(b)
    inputs = [str(a), str(b)] if verb == 'compare' else [str(a)]
    for out in (tmp_path / 'D', a, a / 'inside', tmp_path / 'D' / 'a'):
        assert main([verb, *inputs, '--out', str(out), '--overwrite']) == 2
        assert 'overlaps the input' in capsys.readouterr().err
    assert (a / 'x_0.mcap').read_bytes() == content and (b / 'x_0.mcap').exists()


def test_campaign_overwrite_with_an_unreachable_scheduler_keeps_the_results(tmp_path,
                                                                            capsys):
    import dask

    out = tmp_path / 'campaign'
    out.mkdir()
    (out / 'results.csv').write_text('run,finished\n1,yes\n')
    (out / 'campaign.json').write_text('{"name": "earlier", "identity": "x"}\n')
    files = sorted((CONFIG / 'campaigns').glob('*.yaml'))
    with dask.config.set({'distributed.comm.timeouts.connect': '1s'}):
        code = main(['campaign', str(files[0]), '--out', str(out), '--overwrite',
                     '--scheduler', 'tcp://127.0.0.1:9', '--scenes', '1'])
    assert code in (1, 2)
    assert capsys.readouterr().err.count('\n') == 1
    assert (out / 'results.csv').read_text() == 'run,finished\n1,yes\n'
    _no_leftovers(tmp_path)
