"""The goals of the ROS benchmark: each measure next to its bound and the computed verdict."""

from __future__ import annotations

import math
from typing import Any, Dict, List, Mapping, Optional

from benchmarks.ros.experiment import PERIOD, RATE, rounded
from benchmarks.ros.parts import MIXED_SUFFIX, NORMAL_SUFFIX, SHARED_MEMORY_SUFFIX

#: the issues' goals (and derived ones, marked so)
LATENCY_RATIO_GOAL = 1.25        # controller p50 / echo p50, trigger 'pose'
LATENCY_P99_GOAL_MS = 5.0        # trigger 'pose'
JITTER_P99_GOAL_MS = 1.0
CPU_GOAL = 0.10                  # of one core, controller with 1 obstacle
RATE_TOLERANCE_HZ = 0.5         # issue 12: 45 +- 0.5 Hz of commands from fresh poses
IN_FORCE_GOAL_S = 0.1            # issue 25: the first inputs in force within 100 ms
#: derived, normal scheduling only (issue 25: where SCHED_FIFO cannot be had, what is
#: achievable): the largest gap / that of the bare rclpy node of the same trigger
FLOOR_RATIO_GOAL = 1.1


def goal(name: str, measured: Optional[float], op: str, limit: float, unit: str,
         what: str, derived: bool = False) -> Dict[str, Any]:
    """Return one goal: the measured value next to its bound and the computed verdict.

    ``met`` is None when the value could not be measured. The list of these dicts is
    what benchmarks.tables turns into the goal table of docs/robustness.md.
    """
    tests = {'<=': lambda v: v <= limit, '<': lambda v: v < limit, '>=': lambda v: v >= limit}
    return {'name': name, 'what': what + (' (derived goal)' if derived else ''),
            'measured': measured, 'goal': f'{op} {limit:g}{unit}',
            'met': None if measured is None else bool(tests[op](measured)),
            'derived': derived}


def goals_of(results: Mapping[str, Any], big: int) -> List[Dict[str, Any]]:
    """Return the goals that the parts run can judge."""
    out: List[Dict[str, Any]] = []
    latency = results.get('latency', {})
    for count in (1, big):
        echo, pose = latency.get(f'echo_{count}_obstacles'), latency.get(f'pose_{count}_obstacles')
        if echo and pose:
            e50, p50 = echo['latency_p50_ms'], pose['latency_p50_ms']
            ratio = rounded(p50 / e50) if e50 and p50 is not None else None
            both = (pose.get('scheduling') if pose.get('scheduling') == echo.get('scheduling')
                    else f'{pose.get("scheduling")} / {echo.get("scheduling")}')
            out.append(goal(
                f'latency_pose_p50_vs_echo_{count}_obstacles', ratio, '<=',
                LATENCY_RATIO_GOAL, 'x', f'pose-to-command p50, controller (trigger pose) / '
                f'echo node: {p50} / {e50} ms, {count:,} obstacle(s), both {both}'))
            out.append(goal(
                f'latency_pose_p99_{count}_obstacles', pose['latency_p99_ms'], '<=',
                LATENCY_P99_GOAL_MS, ' ms', f'pose-to-command p99 [ms], controller (trigger '
                f'pose), {count:,} obstacle(s)'))
    for key, run in results.get('jitter', {}).items():
        if key.endswith(NORMAL_SUFFIX):   # not the default: the README's scheduling table
            continue
        rounds = run.get('rounds', 1)
        out.append(goal(
            f'jitter_p99_{key}', run.get('pooled_jitter_at_controller_p99_ms',
                                         run['stream']['jitter_at_controller_p99_ms']), '<=',
            JITTER_P99_GOAL_MS, ' ms', f'control period jitter p99, abs(period - 1/{RATE:g} s), '
            f'[ms] at the controller (trigger {run["trigger"]}, {run["scheduling"]}), '
            f'{rounds} x {run["stream"]["window_s"]:g} s with emulator, scenario, recorder, '
            f'{run["obstacles"]:,} obstacles republished at {run["republish_hz"]:g} Hz '
            f'({run["lists"]}) and a markers listener; the floor, a bare '
            'Python loop sleeping to the same ticks beside it: '
            f'{run.get("floor_pooled_jitter_p99_ms")} ms'))
    for key, run in results.get('cpu', {}).items():
        out.append(goal(
            f'cpu_controller_{key}', run['cpu_share'].get('controller'), '<', CPU_GOAL,
            ' core', f'controller CPU share of one core, {run["obstacles"]:,} obstacle(s), '
            f'trigger {run["trigger"]}, experiment 1 rates'))
    for key, run in results.get('load', {}).items():
        s = run['stream']
        hz = run.get('load', {}).get('rate_hz', math.nan)
        out.append(goal(
            f'load_rate_{key}', s['fresh_rate_hz'], '>=', RATE - RATE_TOLERANCE_HZ,
            ' Hz', f'fresh commands per second [Hz], {run["target"]}, {RATE:g} Hz poses, '
            f'{run["obstacles"]:,} obstacles republished at {hz:g} Hz '
            f'({run["lists"]}), markers listener'))
        out.append(goal(
            f'load_largest_gap_{key}', s['largest_gap_ms'], '<=', round(2e3 * PERIOD, 1),
            ' ms', f'largest gap between fresh commands [ms], {run["target"]}, same load: '
            'at most two periods'))
    out.extend(contention_goals(results.get('contention', {}), big))
    return out


def contention_goals(contention: Mapping[str, Any], big: int) -> List[Dict[str, Any]]:
    """Issue 25's goals under contention: gaps, bursts (stale poses), inputs in force.

    The runs on Fast DDS's shared memory (SHARED_MEMORY_SUFFIX) are a comparison, not the
    nodes as the launch files start them: no goal judges them.
    """
    out: List[Dict[str, Any]] = []
    for key, run in contention.items():
        if run['target'].startswith('echo node') or key.endswith(SHARED_MEMORY_SUFFIX):
            continue
        suffix = key.split('_obstacles', 1)[1]   # the configuration: the echo's is the same
        timed = key.startswith('timer_')   # its floor: the echo node of the same trigger
        floor = contention.get(f'{"echo_timer" if timed else "echo"}_{big}_obstacles{suffix}',
                               {})
        answering = 'on a timer' if timed else 'each pose'
        floor_gap = floor.get('stream', {}).get('largest_gap_ms')
        d, stream = run.get('diagnostics', {}), run['stream']
        load = ('the mixed load (vfo_avoid experiment and simulate loops, nodes joining)'
                if MIXED_SUFFIX in suffix else 'busy processes, a churn of short ones and '
                'nodes joining the graph') + f'; DDS: {run.get("dds_transports", "-")}'
        out.append(goal(
            f'contention_largest_gap_{key}', stream['largest_gap_ms'], '<=',
            round(2e3 * PERIOD, 1), ' ms', f'largest gap between fresh commands at the '
            f'subscriber [ms], {run["target"]}, {run["scheduling"]}, {load}; at the '
            f'controller (source stamps): {stream.get("largest_gap_at_controller_ms")} ms; '
            f'the pose source paused up to {stream.get("source_largest_gap_ms")} ms; the '
            f'echo node ({answering}) under the '
            f'same contention: {floor_gap} ms; stale poses dropped in '
            f'the minute: {d.get("dropped_poses_minute")}'))
        if NORMAL_SUFFIX in suffix:
            out.append(goal(
                f'contention_gap_vs_floor_{key}',
                rounded(stream['largest_gap_ms'] / floor_gap) if floor_gap else None, '<=',
                FLOOR_RATIO_GOAL, 'x', f'largest gap at the subscriber / that of the echo node '
                f'({answering}), {run["target"]}, '
                f'{run["scheduling"]}, {load}: what a bare rclpy node achieves without '
                f'SCHED_FIFO, {stream["largest_gap_ms"]} / {floor_gap} ms', derived=True))
        in_force = [v for v in (d.get('reference_in_force_s'), d.get('obstacles_in_force_s'))
                    if v is not None]
        out.append(goal(
            f'contention_in_force_{key}', rounded(max(in_force)) if in_force else None, '<=',
            IN_FORCE_GOAL_S, ' s', f'arrival to in force of the last Path and obstacle list '
            f'[s], {run["target"]}, {run["scheduling"]}, same contention'))
    return out
