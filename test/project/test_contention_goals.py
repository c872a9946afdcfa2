"""benchmarks.ros.goals: issue 25's contention goals, computed from a part's runs."""

from __future__ import annotations

from benchmarks.ros.goals import contention_goals
from benchmarks.ros.parts import NORMAL_SUFFIX
import pytest


def _run(target: str, gap_ms: float, in_force=(0.02, 0.03), dropped=4.0) -> dict:
    run = {'target': target, 'scheduling': 'realtime_priority 50',
           'stream': {'largest_gap_ms': gap_ms}}
    if not target.startswith('echo node'):
        run['diagnostics'] = {'dropped_poses_minute': dropped,
                              'reference_in_force_s': in_force[0],
                              'obstacles_in_force_s': in_force[1]}
    return run


def test_each_controller_run_has_a_gap_and_an_in_force_goal_beside_its_echo_floor():
    runs = {'echo_100_obstacles': _run('echo node', 30.0),
            'pose_100_obstacles': _run('controller, trigger pose', 40.0),
            'timer_100_obstacles' + NORMAL_SUFFIX: _run('controller, trigger timer', 60.0,
                                                        in_force=(0.02, 0.4)),
            'echo_100_obstacles' + NORMAL_SUFFIX: _run('echo node', 45.0),
            'echo_timer_100_obstacles' + NORMAL_SUFFIX: _run('echo node, timer', 50.0)}
    goals = {g['name']: g for g in contention_goals(runs, 100)}
    assert set(goals) == {'contention_largest_gap_pose_100_obstacles',
                          'contention_in_force_pose_100_obstacles',
                          f'contention_largest_gap_timer_100_obstacles{NORMAL_SUFFIX}',
                          f'contention_gap_vs_floor_timer_100_obstacles{NORMAL_SUFFIX}',
                          f'contention_in_force_timer_100_obstacles{NORMAL_SUFFIX}'}
    # under normal scheduling, beside what the bare node of the same trigger achieves
    vs_floor = goals[f'contention_gap_vs_floor_timer_100_obstacles{NORMAL_SUFFIX}']
    assert vs_floor['derived'] and vs_floor['measured'] == 1.2 and not vs_floor['met']
    pose_gap = goals['contention_largest_gap_pose_100_obstacles']
    assert pose_gap['met']
    assert 'echo node (each pose) under the same contention: 30.0 ms' in pose_gap['what']
    assert 'stale poses dropped in the minute: 4.0' in pose_gap['what']
    timer_gap = goals[f'contention_largest_gap_timer_100_obstacles{NORMAL_SUFFIX}']
    # beside the floor of its own trigger: the echo answering on a timer
    assert not timer_gap['met']
    assert 'echo node (on a timer) under the same contention: 50.0 ms' in timer_gap['what']
    assert goals['contention_in_force_pose_100_obstacles']['measured'] == 0.03
    assert not goals[f'contention_in_force_timer_100_obstacles{NORMAL_SUFFIX}']['met']


def test_a_run_without_diagnostics_is_not_judged_on_its_inputs():
    runs = {'pose_100_obstacles': dict(_run('controller, trigger pose', 40.0),
                                       diagnostics={})}
    goals = {g['name']: g for g in contention_goals(runs, 100)}
    assert goals['contention_in_force_pose_100_obstacles']['met'] is None


def test_a_mixed_load_run_is_judged_beside_the_echo_floor_of_its_own_configuration():
    from benchmarks.ros.parts import MIXED_SUFFIX

    mixed = NORMAL_SUFFIX + MIXED_SUFFIX
    runs = {'echo_timer_100_obstacles' + MIXED_SUFFIX: _run('echo node, timer', 340.0),
            'echo_timer_100_obstacles' + mixed: _run('echo node, timer', 23.0),
            'timer_100_obstacles' + mixed: dict(_run('controller, trigger timer', 24.0),
                                                dds_transports='UDPv4')}
    gap = {g['name']: g for g in contention_goals(runs, 100)}[
        f'contention_largest_gap_timer_100_obstacles{mixed}']
    assert gap['met']
    assert 'echo node (on a timer) under the same contention: 23.0 ms' in gap['what']
    assert 'the mixed load' in gap['what'] and 'DDS: UDPv4' in gap['what']


def test_the_shared_memory_comparison_runs_are_judged_by_no_goal():
    from benchmarks.ros.parts import SHARED_MEMORY_SUFFIX

    runs = {'pose_100_obstacles': _run('controller, trigger pose', 30.0),
            'pose_100_obstacles' + SHARED_MEMORY_SUFFIX: _run('controller, trigger pose',
                                                              350.0)}
    names = {g['name'] for g in contention_goals(runs, 100)}
    assert names == {'contention_largest_gap_pose_100_obstacles',
                     'contention_in_force_pose_100_obstacles'}


def test_the_contention_runs_use_the_launch_files_default_transport():
    launch_actions = pytest.importorskip(
        'vfo_avoid_ros.app.launch_actions',
        reason='the launch wheels of ../shared/wheels are not installed')
    from benchmarks.ros.parts import UDP_TRANSPORTS

    assert launch_actions.TRANSPORTS_ARGUMENT['dds_transports'][0] == UDP_TRANSPORTS


def test_the_contention_part_runs_both_schedulings_beside_both_loads_on_udp(monkeypatch):
    from benchmarks.ros import parts
    from vfo_avoid_ros.config.nodes import REALTIME_PRIORITY

    calls = []

    def fake_run(target, count, *args, **kw):
        calls.append((target, count, kw))
        return {'target': target, parts.RAW_LATENCIES: []}

    monkeypatch.setattr(parts, 'probe_run', fake_run)
    out = parts.contention_part(1.0, 10_000, 10.0)
    assert len(out) == len(calls)
    assert all(kw['probe_priority'] == REALTIME_PRIORITY and kw['contention']
               for _t, _c, kw in calls)   # the probe as a robot's drive loop
    shm = parts.SHARED_MEMORY_SUFFIX
    for key, (target, count, kw) in zip(out, calls):
        assert key.startswith(f'{target}_{count}_obstacles')
        assert kw['transports'] == ('' if key.endswith(shm) else parts.UDP_TRANSPORTS)
        assert (kw['priority'] == REALTIME_PRIORITY) == (parts.NORMAL_SUFFIX not in key)
        assert bool(kw['contention_args']) == (parts.MIXED_SUFFIX in key)
        assert out[key]['load_kind'] == ('mixed' if parts.MIXED_SUFFIX in key else 'busy')
    for suffix in ('', NORMAL_SUFFIX, parts.MIXED_SUFFIX, NORMAL_SUFFIX + parts.MIXED_SUFFIX):
        assert {f'{t}_10000_obstacles{suffix}'
                for t in ('echo', 'echo_timer', 'pose', 'timer')} <= set(out)
    assert {'pose_100_obstacles', 'timer_100_obstacles', 'pose_100_obstacles' + NORMAL_SUFFIX,
            'timer_100_obstacles' + NORMAL_SUFFIX} <= set(out)
    assert {key for key in out if key.endswith(shm)} == {
        f'{t}_10000_obstacles{m}{shm}' for t in ('echo', 'echo_timer', 'pose', 'timer')
        for m in ('', parts.MIXED_SUFFIX)}


def test_the_timer_echo_answers_the_newest_pose_on_its_timer():
    from benchmarks.ros.probe import ECHOES, target_name, TIMED

    assert ECHOES['echo_timer'][0] == '--timer-rate' and 'echo_timer' in TIMED
    assert target_name('echo_timer') == 'echo node, timer'
    assert target_name('echo') == 'echo node'
    assert target_name('timer') == 'controller, trigger timer'


def test_under_normal_scheduling_a_gap_within_a_tenth_of_its_floor_is_what_is_achievable():
    runs = {'echo_timer_100_obstacles' + NORMAL_SUFFIX: _run('echo node, timer', 64.0),
            'timer_100_obstacles' + NORMAL_SUFFIX: _run('controller, trigger timer', 56.0),
            'echo_100_obstacles' + NORMAL_SUFFIX: _run('echo node', 40.0),
            'pose_100_obstacles' + NORMAL_SUFFIX: _run('controller, trigger pose', 45.0),
            'echo_100_obstacles': _run('echo node', 22.0),
            'pose_100_obstacles': _run('controller, trigger pose', 30.0)}
    goals = {g['name']: g for g in contention_goals(runs, 100)}
    timer = goals[f'contention_gap_vs_floor_timer_100_obstacles{NORMAL_SUFFIX}']
    pose = goals[f'contention_gap_vs_floor_pose_100_obstacles{NORMAL_SUFFIX}']
    assert timer['measured'] == 0.875 and timer['met']          # better than its floor
    assert pose['measured'] == 1.125 and not pose['met']        # 5 ms over 40
    assert not goals[f'contention_largest_gap_timer_100_obstacles{NORMAL_SUFFIX}']['met']
    assert 'contention_largest_gap_pose_100_obstacles' in goals
    assert 'contention_gap_vs_floor_pose_100_obstacles' not in goals   # realtime: none
