"""Scene checks (A1, A3, R - r, start pose), the experiment files and `vfo_avoid simulate`."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.config.experiment import obstacle_table
from vfo_avoid_ros.config.params import ScenarioParams
from vfo_avoid_ros.config.params_file import load_experiment, parse_experiment
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.scene import check_scene
from vfo_avoid_ros.evaluation.metrics import SUMMARY_KEYS
from vfo_avoid_ros.plant.simulator import build_controller, scene_issues, simulate
import yaml

CONFIG = Path(__file__).resolve().parents[2] / 'config'
EXPERIMENTS = sorted(CONFIG.glob('experiment[1-5].yaml'))


def codes(issues):
    return sorted({i.code for i in issues})


def test_overlapping_zones_violate_a3():
    obs = Obstacles.from_array(np.array([[0, 0, 0.1, 0.3], [0.5, 0, 0.1, 0.3]]))
    assert codes(check_scene(obs)) == ['A3']
    apart = Obstacles.from_array(np.array([[0, 0, 0.1, 0.3], [0.61, 0, 0.1, 0.3]]))
    assert check_scene(apart) == []


def test_reference_through_a_zone_violates_a1():
    ref = make_reference(ScenarioParams(trajectory='circle', amplitude=(0.5, 0.0),
                                        frequency=(0.2, 0.0)))
    crossing = Obstacles.from_array(np.array([[0.5, 0.0, 0.05, 0.2]]))
    issues = check_scene(crossing, ref, horizon=40.0)
    assert codes(issues) == ['A1'] and 'obstacle 0' in issues[0].message
    clear = Obstacles.from_array(np.array([[2.0, 0.0, 0.05, 0.2]]))
    assert check_scene(clear, ref, horizon=40.0) == []


def test_small_margin_and_start_positions_are_reported():
    obs = Obstacles.from_array(np.array([[0, 0, 0.1, 0.12]]))
    assert 'margin' in codes(check_scene(obs, omega_wheel_max=40, wheel_radius=0.026,
                                         delay=0.022))
    assert [i.level for i in check_scene(obs, start=(0.05, 0))] == ['error']
    assert [i.code for i in check_scene(obs, start=(0.11, 0))] == ['start-in-Gamma']


@pytest.mark.parametrize('path', EXPERIMENTS, ids=lambda p: p.stem)
def test_experiment_files_load_and_respect_a1_a3(path):
    exp = load_experiment(path)
    assert exp.controller.k1 == 2.0 and exp.controller.kp == 1.0
    table = obstacle_table(exp.scenario)
    assert np.allclose(table[0], [0.48, -0.3, 0.1, 0.3])
    issues = scene_issues(exp, build_controller(exp), exp.duration)
    assert not [i for i in issues if i.code in ('A1', 'A3') or i.level == 'error'], issues
    doc = yaml.safe_load(path.read_text())
    # wildcard keys: the sections apply to the nodes in any namespace (-r __ns:=/robot1)
    nodes = {'/**/vfo_controller', '/**/mtv3_emulator', '/**/scenario'}
    assert nodes <= set(doc)
    assert all('ros__parameters' in doc[k] for k in nodes)


def test_paper_settings_per_experiment():
    exps = {p.stem: load_experiment(p) for p in EXPERIMENTS}
    assert [exps[f'experiment{n}'].controller.freeze_mode for n in range(1, 6)] == \
        ['jump', 'none', 'jump', 'none', 'jump']
    assert [len(exps[f'experiment{n}'].scenario.obstacles) // 4 for n in range(1, 6)] == \
        [1, 1, 2, 2, 2]
    assert exps['experiment5'].controller.omega_wheel_max == 40.0
    assert all(exps[f'experiment{n}'].controller.omega_wheel_max == 10.0 for n in range(1, 5))


def test_unknown_or_invalid_parameters_are_refused():
    good = yaml.safe_load((CONFIG / 'experiment1.yaml').read_text())
    typo = dict(good, vfo_controller={'ros__parameters': {'kq': 1.0}})
    with pytest.raises(ValueError, match='kq'):
        parse_experiment(typo)
    bad = dict(good, vfo_controller={'ros__parameters': {'k1': -1.0}})
    with pytest.raises(ValueError, match='k1'):
        parse_experiment(bad)


def test_freeze_modes_in_closed_loop():
    """jump: the desired point jumps on leaving Gamma; resume: it continues; none: no hold."""
    base = load_experiment(CONFIG / 'experiment1.yaml')
    jumps = {}
    for mode in ('jump', 'resume', 'none'):
        exp = dataclasses.replace(
            base, controller=dataclasses.replace(base.controller, freeze_mode=mode),
            duration=20.0)
        tr = simulate(exp).trace
        step = np.hypot(np.diff(tr['xd']), np.diff(tr['yd']))
        frozen = tr['frozen'].astype(bool)
        jumps[mode] = step.max()
        if mode == 'none':
            assert not frozen.any()
        else:
            assert frozen.any() and np.all(step[frozen[1:] & frozen[:-1]] == 0.0)
    typical = 0.2 / 45  # top reference speed times one control period
    assert jumps['jump'] > 10 * typical
    assert jumps['resume'] < 1.5 * typical and jumps['none'] < 1.5 * typical


def test_simulate_command_writes_summary_and_figures(tmp_path):
    out = tmp_path / 'sim'
    assert main(['simulate', str(CONFIG / 'experiment1.yaml'), '--out', str(out),
                 '--duration', '8']) == 0
    summary = json.loads((out / 'summary.json').read_text())
    assert set(SUMMARY_KEYS) <= set(summary)
    assert summary['duration_s'] == pytest.approx(8.0, abs=0.05)
    assert summary['collisions'] == 0
    names = {p.name for p in (out / 'figures').glob('*.png')}
    assert {'xy.png', 'position_errors.png', 'angle_errors.png', 'controls.png',
            'avoidance.png'} <= names


def test_simulate_command_reports_bad_file(tmp_path, capsys):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('vfo_controller:\n  ros__parameters:\n    k1: -2.0\n')
    assert main(['simulate', str(bad), '--out', str(tmp_path / 'o')]) == 2
    assert 'k1' in capsys.readouterr().err


def test_readme_documents_every_parameter():
    from vfo_avoid_ros.app.docs import node_parameter_sets

    readme = (CONFIG.parent / 'docs' / 'parameters.md').read_text()
    for _, classes in node_parameter_sets():
        for cls in classes:
            for f in dataclasses.fields(cls):
                if f.init:
                    assert f'`{f.name}`' in readme, f.name


def test_scene_checks_summarise_large_obstacle_lists():
    rng = np.random.default_rng(0)
    rows = np.column_stack([rng.uniform(0, 10, (3000, 2)), np.full(3000, 0.1),
                            np.full(3000, 0.3)])
    obstacles = Obstacles.from_array(rows)
    ref = make_reference(ScenarioParams(trajectory='circle', amplitude=(3.0, 0.0),
                                        center=(5.0, 5.0), frequency=(0.05, 0.0)))
    issues = check_scene(obstacles, ref, horizon=3600.0, omega_wheel_max=40.0,
                         wheel_radius=0.026, delay=0.022)
    assert sorted(i.code for i in issues) == ['A1', 'A3']   # one summary per finding
    a3 = next(i for i in issues if i.code == 'A3')
    d = np.hypot(rows[:, None, 0] - rows[None, :, 0], rows[:, None, 1] - rows[None, :, 1])
    pairs = int(np.sum(np.triu(d < 0.6, k=1)))
    assert f'for {pairs} obstacle pair(s)' in a3.message


def test_overlapping_pairs_agree_with_brute_force_on_mixed_zone_sizes():
    """One large zone among small ones (the two-group search) finds exactly the pairs."""
    from vfo_avoid_ros.control.apf import Obstacles
    from vfo_avoid_ros.control.scene import overlapping_pairs

    rng = np.random.default_rng(7)
    for _ in range(200):
        m = int(rng.integers(2, 40))
        r = rng.uniform(0.01, 0.05, m)
        table = np.column_stack([rng.uniform(-1, 1, (m, 2)), r,
                                 r + rng.choice([0.02, 0.05, 0.4], m, p=[0.5, 0.4, 0.1])])
        got = {tuple(p) for p in overlapping_pairs(Obstacles.from_array(table)).tolist()}
        want = {(i, j) for i in range(m) for j in range(i + 1, m)
                if np.hypot(*(table[i, :2] - table[j, :2])) < table[i, 3] + table[j, 3]}
        assert got == want


def test_reference_checks_in_blocks_find_what_one_block_finds(monkeypatch):
    """A1 and the speed check sample p_d in blocks (bounded memory): same findings."""
    from vfo_avoid_ros.control import scene

    reference = make_reference(ScenarioParams(), 120.0)
    on_path = reference.positions(np.array([5.0, 61.3, 90.0]))   # centres on p_d
    obstacles = Obstacles.from_array(np.column_stack([on_path, np.full(3, 0.02),
                                                      np.full(3, 0.05)]))
    whole = (scene.check_reference(obstacles, reference, 120.0),
             scene.check_reference_speed(reference, 1.0, 0.026, 120.0))
    monkeypatch.setattr(scene, 'SPEED_BLOCK', 97)
    blocks = (scene.check_reference(obstacles, reference, 120.0),
              scene.check_reference_speed(reference, 1.0, 0.026, 120.0))
    assert whole == blocks and whole[0] and whole[1]
    assert whole[1][0].code == 'reference-speed'


def test_a1_agrees_with_brute_force_on_mixed_zone_sizes():
    """One large zone among small ones (the two-group search): the same zones entered."""
    from vfo_avoid_ros.control.scene import check_reference

    reference = make_reference(ScenarioParams(), 20.0)
    t = np.arange(0.0, 20.0 + 0.01, 0.01)
    p = reference.positions(t)
    rng = np.random.default_rng(3)
    for _ in range(20):
        m = int(rng.integers(2, 60))
        r = rng.uniform(0.01, 0.03, m)
        centres = p[rng.integers(0, len(t), m)] + rng.normal(0.0, 0.3, (m, 2))
        widths = rng.choice([0.02, 0.05, 0.6], m, p=[0.5, 0.4, 0.1])
        table = np.column_stack([centres, r, r + widths])
        d = np.hypot(p[:, None, 0] - table[None, :, 0], p[:, None, 1] - table[None, :, 1])
        entered = np.flatnonzero(np.any(d < table[None, :, 3], axis=0))
        issues = check_reference(Obstacles.from_array(table), reference, 20.0)
        if entered.size == 0:
            assert issues == []
            continue
        first = int(entered[np.argmin([np.argmax(d[:, j] < table[j, 3]) for j in entered])])
        assert f'enters D of {entered.size} obstacle(s)' in issues[0].message
        assert f'first obstacle {first} ' in issues[0].message
