"""Campaigns: spec checks, runs on one machine and on a Dask cluster, resume, seed files."""

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.config.nodes import CONTROLLER_NODE, EMULATOR_NODE, SCENARIO_NODE
from vfo_avoid_ros.config.params import ControllerParams, LawParams, ScenarioParams
from vfo_avoid_ros.config.params_file import (
    LAW_SECTION,
    load_experiment,
    write_experiment,
)
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.baselines import KanayamaController, stop_at_obstacle
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.evaluation.campaign import (
    CampaignError,
    failures,
    load_campaign,
    parse_campaign,
    ROW_METRICS,
    run_campaign,
    run_file,
    SECTIONS,
)
from vfo_avoid_ros.evaluation.campaign.report import read_folder
from vfo_avoid_ros.evaluation.random_scenes import scene_experiment
from vfo_avoid_ros.plant.simulator import simulate
import yaml

ROOT = Path(__file__).resolve().parents[2]
CAMPAIGNS = ROOT / 'config' / 'campaigns'
#: short scenes: a campaign of a few of them takes a second
QUICK = {'generator': 'random', 'max_obstacles': 3, 'duration': 8.0}


def write_spec(path: Path, **spec) -> Path:
    path.write_text(yaml.safe_dump({'seed': 3, 'scenes': 2, 'scene': QUICK, **spec},
                                   sort_keys=False))
    return path


def metrics_of(row):
    return {k: row[k] for k in ROW_METRICS}


# -- the spec ------------------------------------------------------------------------------
@pytest.mark.parametrize('spec, words', [
    ({'scenes': 2, 'sweeep': {}}, ['unknown keys', 'sweeep']),
    ({'seed': 1}, ['scenes']),
    ({'scenes': 0}, ['scenes', '>= 1']),
    ({'scenes': 2, 'set': {'vfo_controller.k11': 2.0}}, ["'k11'", 'vfo_controller.k1']),
    ({'scenes': 2, 'set': {'k1': 2.0}}, ['section.key']),
    ({'scenes': 2, 'set': {'robot.k1': 2.0}}, ["no section 'robot'"]),
    ({'scenes': 2, 'set': {'vfo_controller.k1': -1.0}}, ['set', 'k1', '>=']),
    ({'scenes': 2, 'set': {'vfo_controller.freeze_mode': 'sometimes'}}, ['freeze_mode']),
    ({'scenes': 2, 'set': {'law.controller': 'pid'}}, ['controller', 'kanayama']),
    ({'scenes': 2, 'scene': {'generator': 'maze'}}, ['generator', 'random']),
    ({'scenes': 2, 'scene': {'generator': 'crossing', 'start_outside_d': True}},
     ['crossing generator takes']),
    ({'scenes': 2, 'sweep': {'mode': 'random', 'parameters': {'vfo_controller.k1': [1.0]}}},
     ['samples']),
    ({'scenes': 2, 'sweep': {'parameters': {'vfo_controller.k1': 2.0}}}, ['non-empty list']),
    ({'scenes': 2, 'sweep': {'mode': 'random', 'samples': 3,
                             'parameters': {'vfo_controller.k1': {'uniform': [3.0, 1.0]}}}},
     ['low <= high']),
    ({'scenes': 2, 'sweep': {'mode': 'spiral'}}, ['sweep.mode']),
    ({'scenes': 2, 'set': {'vfo_controller.k1': 2.0},
      'sweep': {'parameters': {'vfo_controller.k1': [1.0, 2.0]}}}, ['both in set and in sweep']),
    ({'scenes': 2, 'variants': {'a b': {}}}, ['label']),
    ({'scenes': 2, 'variants': {'a': {'mtv3_emulator.frame_loss': 2.0}}},
     ['variants.a', 'frame_loss']),
    ({'scenes': 2, 'failure_when': ['boredom']}, ['failure_when']),
    ({'scenes': 2, 'scene': {'generator': 'file'}}, ['base']),
    ({'scenes': 2, 'scene': {'reference_duration': 40.0, 'reference_ramp': -1.0}},
     ['scene.reference_ramp', '>= 0']),
    ({'scenes': 2, 'scene': {'generator': 'crossing', 'reference_ramp': 4.0}},
     ['scene.reference_ramp', 'finite reference_duration']),
    ({'scenes': 2, 'scene': {'reference_duration': 3.0, 'reference_ramp': 4.0}},
     ['scene.reference_ramp', 'at least as long']),
    # limits, checked before anything is expanded (a 10^9-point grid would not fit in memory)
    ({'scenes': 10**9}, ['scenes', 'at most 100,000']),
    ({'scenes': 1, 'sweep': {'parameters': {
        f'vfo_controller.{k}': [1.0 + i / 1000 for i in range(1000)]
        for k in ('k1', 'kp', 'omega_wheel_max')}}}, ['1,000,000,000 points', 'at most 100,000']),
    ({'scenes': 2, 'sweep': {'mode': 'random', 'samples': 10**9,
                             'parameters': {'vfo_controller.k1': {'uniform': [1.0, 3.0]}}}},
     ['sweep.samples', 'at most 100,000']),
    ({'scenes': 100_000, 'sweep': {'parameters': {'vfo_controller.k1': [1.0, 2.0, 3.0]}},
      'variants': {'a': {}, 'b': {}, 'c': {}, 'd': {}}},
     ['1,200,000 runs', 'at most 1,000,000']),
])
def test_a_bad_spec_is_refused_with_the_key_at_fault(spec, words):
    with pytest.raises(CampaignError) as err:
        parse_campaign(spec, 'bad', 'bad.yaml')
    message = str(err.value)
    assert message.startswith('bad.yaml')
    for word in words:
        assert word in message, message


def test_the_cli_refuses_a_bad_file_without_a_traceback(tmp_path, capsys):
    spec = write_spec(tmp_path / 'bad.yaml', set={'vfo_controler.k1': 2.0})
    assert main(['campaign', str(spec), '--out', str(tmp_path / 'o')]) == 2
    err = capsys.readouterr().err
    assert 'vfo_controler' in err and 'Traceback' not in err
    assert not (tmp_path / 'o').exists()


def test_sections_are_the_experiment_files_sections():
    assert {CONTROLLER_NODE, EMULATOR_NODE, SCENARIO_NODE, LAW_SECTION, 'experiment'} == \
        set(SECTIONS)


def test_runs_expand_grid_each_and_random_modes():
    grid = parse_campaign({'scenes': 3, 'sweep': {'parameters': {
        'vfo_controller.k1': [1.0, 2.0], 'mtv3_emulator.transport_delay': [0.0, 0.02, 0.05]}},
        'variants': {'a': {}, 'b': {'law.controller': 'kanayama'}}}, 'g')
    assert len(grid.points) == 6 and len(grid.runs()) == 3 * 6 * 2
    assert len({r.key for r in grid.runs()}) == len(grid.runs())
    run = grid.runs()[-1]
    exp = grid.experiment(run)
    assert exp.law.controller == 'kanayama' and exp.controller.k1 == 2.0
    assert exp.drive.transport_delay == 0.05
    # the same scene whatever the point and the variant
    first = next(r for r in grid.runs() if r.scene == run.scene)
    assert first != run and exp.scenario == grid.experiment(first).scenario
    each = parse_campaign({'scenes': 1, 'sweep': {'mode': 'each', 'parameters': {
        'mtv3_emulator.frame_loss': [0.0, 0.1], 'mtv3_emulator.pose_drop': [0.0, 0.2, 0.4]}}},
        'e')
    assert each.points == [{'mtv3_emulator.frame_loss': 0.0}, {'mtv3_emulator.frame_loss': 0.1},
                           {'mtv3_emulator.pose_drop': 0.0}, {'mtv3_emulator.pose_drop': 0.2},
                           {'mtv3_emulator.pose_drop': 0.4}]
    assert each.varied[3] == 'mtv3_emulator.pose_drop'
    spec = {'scenes': 1, 'seed': 9, 'sweep': {'mode': 'random', 'samples': 5, 'parameters': {
        'vfo_controller.k1': {'log_uniform': [0.5, 8.0]},
        'vfo_controller.freeze_mode': ['jump', 'resume'],
        'mtv3_emulator.seed': {'integers': [1, 3]}}}}
    a, b = parse_campaign(spec, 'r'), parse_campaign(spec, 'r')
    assert a.points == b.points and len(a.points) == 5
    assert all(0.5 <= p['vfo_controller.k1'] <= 8.0 and p['mtv3_emulator.seed'] in (1, 2, 3)
               for p in a.points)


def test_the_repository_campaign_files_are_valid():
    names = {p.stem for p in CAMPAIGNS.glob('*.yaml')}
    assert {'montecarlo', 'fault_sweep', 'deadlocks', 'controllers'} <= names
    for path in CAMPAIGNS.glob('*.yaml'):
        campaign = load_campaign(path)
        assert campaign.runs()
    sweep = load_campaign(CAMPAIGNS / 'fault_sweep.yaml')
    levels = {}
    for point in sweep.points:
        (name, value), = point.items()
        levels.setdefault(name.split('.')[1], []).append(value)
    assert levels == {'transport_delay': [0.0, 0.022, 0.05, 0.075, 0.1],
                      'frame_loss': [0.0, 0.01, 0.05, 0.1, 0.2],
                      'pose_noise_xy': [0.0, 0.002, 0.005, 0.01, 0.02],
                      'pose_noise_theta': [0.0, 0.005, 0.01, 0.02, 0.05],
                      'pose_latency': [0.0, 0.02, 0.05, 0.1],
                      'pose_drop': [0.0, 0.05, 0.1, 0.2, 0.4]}
    controllers = load_campaign(CAMPAIGNS / 'controllers.yaml')
    laws = {controllers.experiment(r).law.controller for r in controllers.runs()[:20]}
    assert laws == {'vfo', 'vfo_stop', 'kanayama'}


# -- running -------------------------------------------------------------------------------
def test_a_campaign_reports_the_clearance_to_the_hull_of_the_robot(tmp_path):
    """robot_radius inflates the obstacles for the law; the rows carry both clearances."""
    spec = write_spec(tmp_path / 'hull.yaml', scenes=1,
                      set={'vfo_controller.robot_radius': 0.04})
    result = run_file(spec, tmp_path / 'out', workers=1)
    (row,) = result.rows
    assert result.complete and not row.get('error')
    assert row['min_clearance_hull_m'] == pytest.approx(row['min_clearance_m'] - 0.04)


def test_campaign_writes_results_summary_figures(tmp_path):
    spec = write_spec(tmp_path / 'sweep.yaml', sweep={'parameters': {
        'mtv3_emulator.transport_delay': [0.0, 0.05]}})
    out = tmp_path / 'out'
    result = run_file(spec, out, workers=1)
    assert result.complete and len(result.rows) == 4
    with open(out / 'results.csv', newline='') as f:
        lines = list(csv.DictReader(f))
    assert len(lines) == 4
    assert {'run', 'scene', 'mtv3_emulator.transport_delay', 'drive_seed', 'min_clearance_m',
            'collisions', 'converged_in_window', 'u1_sign_changes_per_s'} <= set(lines[0])
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['runs'] == 4 and summary['complete']
    assert set(summary['groups']) == {'transport_delay=0', 'transport_delay=0.05'}
    assert summary['provenance']['machine']['cpus']
    figures = {p.name for p in (out / 'figures').glob('*.png')}
    assert {'clearance_histogram.png', 'convergence_cdf.png',
            'vs_transport_delay.png'} <= figures
    assert (out / 'table.md').read_text().startswith('| group |')


def test_local_processes_and_a_dask_cluster_give_the_same_rows(tmp_path):
    distributed = pytest.importorskip('distributed')
    spec = write_spec(tmp_path / 'c.yaml', scenes=3)
    serial = run_file(spec, tmp_path / 'one', workers=1)
    pool = run_file(spec, tmp_path / 'two', workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        dask = run_file(spec, tmp_path / 'dask', scheduler=cluster.scheduler_address)
    assert dask.summary['scheduler'] and pool.summary['workers'] == 2
    for other in (pool, dask):
        assert other.complete
        assert [metrics_of(r) for r in other.rows] == [metrics_of(r) for r in serial.rows]


def test_rerun_resumes_after_a_partial_results_file(tmp_path):
    spec = write_spec(tmp_path / 'c.yaml', scenes=3)
    out = tmp_path / 'out'
    full = run_file(spec, out, workers=1)
    results = out / 'results.csv'
    lines = results.read_text().splitlines(keepends=True)
    # a kill mid-write: two whole rows and half of the third
    results.write_text(''.join(lines[:3]) + lines[3][:len(lines[3]) // 2])
    again = run_file(spec, out, workers=1)
    assert again.resumed == 2 and again.complete and len(again.rows) == 3
    assert [metrics_of(r) for r in again.rows] == [metrics_of(r) for r in full.rows]
    assert len(results.read_text().splitlines()) == 4      # header + 3 rows, no debris
    # --scenes is not part of the identity: more scenes resume the first ones
    more = run_file(spec, out, scenes=4, workers=1)
    assert more.resumed == 3 and len(more.rows) == 4


def test_an_interrupt_keeps_what_finished(tmp_path):
    campaign = load_campaign(write_spec(tmp_path / 'c.yaml', scenes=4))

    def stop_after_two(done, total):
        if done == 2:
            raise KeyboardInterrupt

    out = tmp_path / 'out'
    part = run_campaign(campaign, out, workers=1, progress=stop_after_two)
    assert not part.complete and len(part.rows) == 2
    rest = run_campaign(campaign, out, workers=1)
    assert rest.complete and rest.resumed == 2 and len(rest.rows) == 4


def test_another_campaign_into_the_folder_is_refused_without_overwrite(tmp_path, capsys):
    first = write_spec(tmp_path / 'a.yaml', scenes=1)
    second = write_spec(tmp_path / 'b.yaml', scenes=1, seed=4)
    out = tmp_path / 'out'
    assert main(['campaign', str(first), '--out', str(out), '--workers', '1']) == 0
    assert main(['campaign', str(first), '--out', str(out), '--workers', '1']) == 0  # resumes
    assert '1 resumed' in capsys.readouterr().out
    assert main(['campaign', str(second), '--out', str(out), '--workers', '1']) == 2
    assert 'another campaign' in capsys.readouterr().err
    (tmp_path / 'other').mkdir()
    (tmp_path / 'other' / 'notes.txt').write_text('mine')
    assert main(['campaign', str(second), '--out', str(tmp_path / 'other')]) == 2
    assert main(['campaign', str(second), '--out', str(out), '--workers', '1',
                 '--overwrite']) == 0
    rows, _ = read_folder(out)
    assert [r['campaign_seed'] for r in rows] == [4]


def test_the_seed_file_of_a_failure_replays_its_metrics(tmp_path):
    """A dead radio link fails every scene; `vfo_avoid simulate SEED` gives the same row."""
    spec = write_spec(tmp_path / 'dead.yaml', scenes=1, set={'mtv3_emulator.frame_loss': 1.0},
                      variants={'vfo': {}, 'kanayama': {'law.controller': 'kanayama'}})
    out = tmp_path / 'out'
    assert main(['campaign', str(spec), '--out', str(out), '--workers', '1']) == 0
    rows, _ = read_folder(out)
    assert all(r['failed'] and r['seed_file'] for r in rows)
    for row in rows:
        seed = out / row['seed_file']
        assert load_experiment(seed).law.controller == row['controller']
        replay = tmp_path / f'replay_{row["variant"]}'
        assert main(['simulate', str(seed), '--out', str(replay)]) == 0
        summary = json.loads((replay / 'summary.json').read_text())
        assert {k: summary[k] for k in ROW_METRICS} == metrics_of(row)


def test_controllers_compared_on_the_same_scenes(tmp_path, capsys):
    variants = {'paper': {'vfo_controller.advance_out_of_d': False},
                'apf_limit': {'vfo_controller.sampled_apf_limit': True},
                'vfo_stop': {'law.controller': 'vfo_stop'},
                'kanayama': {'law.controller': 'kanayama'}}
    spec = write_spec(tmp_path / 'cmp.yaml', variants=variants)
    out = tmp_path / 'out'
    result = run_file(spec, out, workers=1)
    groups = result.summary['groups']
    assert list(groups) == list(variants)
    for agg in groups.values():
        assert agg['runs'] == 2
        assert {'collision_runs', 'min_clearance_m', 'converged_fraction',
                'mean_rms_error_outside_m', 'mean_u1_sign_changes_per_s'} <= set(agg)
    by_variant = {}
    for row in result.rows:
        by_variant.setdefault(row['variant'], []).append(row['obstacles'])
    assert len({tuple(v) for v in by_variant.values()}) == 1     # the same scenes
    assert (out / 'figures' / 'variants.png').exists()
    capsys.readouterr()
    assert main(['compare', str(out), str(out)]) == 0
    table = capsys.readouterr().out
    header = table.splitlines()[0]
    for label in variants:
        assert f'out/{label}' in header or label in header
    assert 'converged_fraction' in table and 'mean_u1_sign_changes_per_s' in table
    figures = tmp_path / 'figures'
    assert main(['compare', str(out), '--out', str(figures)]) == 0
    assert (figures / 'clearance_histogram.png').exists()
    assert main(['compare', str(out), '--out', str(figures)]) != 0      # taken
    assert main(['compare', str(out), '--out', str(figures), '--overwrite']) == 0


# -- the baselines and the experiment file -------------------------------------------------
def test_kanayama_tracks_a_circle_without_obstacles_forward_and_backward():
    for direction in (1, -1):
        scenario = ScenarioParams(trajectory='circle', amplitude=(0.5, 0.5),
                                  frequency=(0.3, 0.3), direction=direction)
        exp = Experiment(ControllerParams(), DriveParams(initial_pose=(0.3, -0.2, 1.0)),
                         scenario, 40.0, LawParams(controller='kanayama'))
        result = simulate(exp)
        assert len(result.trace) == len(STATE_FIELDS)
        t, x, y = result.true_pose[:, 0], result.true_pose[:, 1], result.true_pose[:, 2]
        error = np.hypot(result.trace['xd_nominal'] - x, result.trace['yd_nominal'] - y)
        assert np.all(error[t > 30.0] < 0.01), direction


def test_stop_at_obstacle_blocks_only_the_motion_toward_it():
    obstacles = Obstacles.from_array(np.array([[1.0, 0.0, 0.1, 0.3]]))
    near = 1.0 - 0.1 - 0.02   # 2 cm from the rim
    assert stop_at_obstacle(near, 0.0, 0.0, 0.1, obstacles, 0.03)[:2] == (0.0, True)
    assert stop_at_obstacle(near, 0.0, 0.0, -0.1, obstacles, 0.03)[:2] == (-0.1, False)
    assert stop_at_obstacle(near, 0.0, np.pi, 0.1, obstacles, 0.03)[:2] == (0.1, False)
    assert stop_at_obstacle(0.5, 0.0, 0.0, 0.1, obstacles, 0.03)[:2] == (0.1, False)


def test_kanayama_stops_inside_delta_with_a_reason():
    controller = KanayamaController(ControllerParams(), LawParams(controller='kanayama'))
    controller.set_obstacles(np.array([[0.0, 0.0, 0.1, 0.3]]))
    controller.set_reference(make_reference(ScenarioParams()))
    out = controller.step(0.0, 0.05, 0.0, 0.0)
    assert (out.omega_R, out.omega_L) == (0.0, 0.0) and out.reason is StopReason.IN_DELTA


def test_experiment_files_round_trip_with_the_law_section(tmp_path):
    for k in range(5):
        exp = scene_experiment(11, k)
        if k % 2:
            exp = Experiment(exp.controller, exp.drive, exp.scenario, exp.duration,
                             LawParams(controller='vfo_stop', stop_clearance=0.05))
        path = write_experiment(tmp_path / f'{k}.yaml', exp, 'round trip', 'a\nb')
        assert load_experiment(path) == exp
    for n in range(1, 6):
        exp = load_experiment(ROOT / 'config' / f'experiment{n}.yaml')
        assert load_experiment(write_experiment(tmp_path / 'e.yaml', exp)) == exp
    bad = tmp_path / 'bad.yaml'
    bad.write_text('law:\n  ros__parameters:\n    controler: kanayama\n')
    with pytest.raises(ValueError, match='controler'):
        load_experiment(bad)


# -- the failure rule and the engine's outcomes ---------------------------------------------
def test_the_failure_rule_names_each_reason_the_campaign_asks_for():
    bad = {'error': '', 'collisions': 2, 'converged_in_window': False, 'deadlocked': True}
    every = ('collision', 'not_converged', 'deadlock')
    assert [f.value for f in failures(every, bad)] == list(every)
    assert [f.text for f in failures(every, bad)] == ['collisions', 'not converged', 'deadlocked']
    assert [f.value for f in failures(('deadlock',), bad)] == ['deadlock']
    assert failures((), bad) == ()
    good = {'collisions': 0, 'converged_in_window': True, 'deadlocked': False}
    assert failures(every, good) == ()
    assert [f.value for f in failures((), {**good, 'error': 'ValueError: x'})] == ['error']


def test_small_random_campaign_has_no_collision_and_converges(tmp_path):
    """12 random scenes (A1, A3 hold), the paper's delay and frame loss: no failure."""
    campaign = parse_campaign({'scenes': 12, 'seed': 3, 'scene': {'duration': 40.0}}, 'small')
    result = run_campaign(campaign, tmp_path / 'out', workers=1)
    assert result.complete and len(result.rows) == 12
    assert sum(r['collisions'] for r in result.rows) == 0
    assert all(r['converged_in_window'] for r in result.rows)
    assert not any(r['failed'] for r in result.rows)
    assert not (tmp_path / 'out' / 'seeds').exists()


def test_a_failure_row_names_its_scene_and_replays_from_it(tmp_path):
    """Every frame lost fails; scene_experiment(seed, scene) rebuilds the run's experiment."""
    campaign = parse_campaign({'scenes': 2, 'seed': 4, 'scene': {'duration': 30.0},
                               'set': {'mtv3_emulator.frame_loss': 1.0}}, 'dead')
    result = run_campaign(campaign, tmp_path / 'out', workers=1, seeds=False)
    assert all(r['failed'] and not r['converged_in_window'] for r in result.rows)
    assert not any(r.get('seed_file') for r in result.rows)
    row = result.rows[1]
    rebuilt = scene_experiment(row['campaign_seed'], row['scene'], duration=30.0)
    assert rebuilt.drive.seed == row['drive_seed']
    assert campaign.experiment(campaign.runs()[1]) == dataclasses.replace(
        rebuilt, drive=dataclasses.replace(rebuilt.drive, frame_loss=1.0))
