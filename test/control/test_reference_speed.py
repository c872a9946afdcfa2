"""Persistent excitation over the horizon used: refuse stops and cusps, warn on low speed."""

from __future__ import annotations

import math
import re

from hypothesis import assume, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from vfo_avoid_ros.config.params import ScenarioParams
from vfo_avoid_ros.control.excitation import (
    as_velocity_reference,
    check_speed,
    LOW_SPEED_FRACTION,
    SampledVelocities,
)
from vfo_avoid_ros.control.reference_types import VelocityReference
from vfo_avoid_ros.control.references import (
    Circle,
    Line,
    Lissajous,
    make_reference,
    path_samples,
    SampledReference,
)

#: the issue's frequencies: no common period with a denominator <= 1000
ISSUE = (0.1878, 0.1385)


def stopping_phases(frequency: tuple, t0: float) -> tuple:
    """Phases that make both cosines, hence the speed, vanish at t0."""
    return tuple(math.remainder(math.pi / 2 - w * t0, 2 * math.pi) for w in frequency)


def dense_speeds(ref: object, lo: float, hi: float, n: int = 400_001) -> np.ndarray:
    t = np.linspace(lo, hi, n)
    (ax, ay), (wx, wy), (px, py) = ref.amplitude, ref.frequency, ref.phase
    return np.hypot(ax * wx * np.cos(wx * t + px), ay * wy * np.cos(wy * t + py))


def stated_time(err: pytest.ExceptionInfo) -> float:
    return float(re.search(r'at t = ([-0-9.]+) s', str(err.value)).group(1))


@pytest.mark.parametrize('horizon', [30.0, 600.0])
def test_the_issue_lissajous_is_accepted_over_a_finite_horizon(horizon: float) -> None:
    ref = Lissajous(frequency=ISSUE, horizon=horizon)
    issues = check_speed(ref, horizon)
    assert all(i.level == 'warning' and i.code == 'low-speed' for i in issues)
    node = make_reference(ScenarioParams(frequency=ISSUE, path_horizon=horizon))
    assert node.sample(12.0) == ref.sample(12.0)
    Lissajous(frequency=ISSUE, duration=horizon)  # a finite run is its own horizon
    if horizon == 30.0:
        assert issues == []  # its speed stays above 20 % of its peak over 30 s
    else:
        assert len(issues) == 1 and 't = 510.25 s' in issues[0].message  # 1.1 % there


def test_an_endless_incommensurate_lissajous_needs_a_horizon() -> None:
    with pytest.raises(ValueError, match='ratio.*horizon'):
        Lissajous(frequency=ISSUE)
    with pytest.raises(ValueError, match='ratio'):
        make_reference(ScenarioParams(frequency=ISSUE), horizon=math.inf)
    with pytest.raises(ValueError, match='horizon'):
        Lissajous(frequency=ISSUE, horizon=0.0)
    with pytest.raises(ValueError, match='finite horizon'):
        check_speed(Lissajous(), math.inf)


@pytest.mark.parametrize('t0', [12.3456, 550.123])
def test_a_stop_within_the_horizon_is_refused_naming_the_time(t0: float) -> None:
    phase = stopping_phases(ISSUE, t0)
    with pytest.raises(ValueError, match=rf'speed .*at t = {t0:.3f} s .*stops'):
        Lissajous(frequency=ISSUE, phase=phase, horizon=600.0)
    with pytest.raises(ValueError, match=rf'at t = {t0:.3f} s'):
        Lissajous(frequency=ISSUE, phase=phase, duration=t0 + 1.0)
    before = Lissajous(frequency=ISSUE, phase=phase, horizon=t0 - 2.0)  # the stop is later
    check_speed(before, 1.0, start=t0 + 2.0)  # and so is this window: accepted
    with pytest.raises(ValueError, match=rf'at t = {t0:.3f} s'):
        check_speed(before, 600.0)
    with pytest.raises(ValueError, match=rf'at t = {t0:.3f} s'):
        check_speed(before, 4.0, start=t0 - 2.0)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.05, 1.0), st.floats(0.3, 3.0), st.floats(0.5, 300.0))
def test_a_stop_between_samples_is_always_found(w: float, ratio: float, t0: float) -> None:
    frequency = (w, w * ratio)
    try:
        Lissajous(frequency=frequency)
        assume(False)  # commensurate: the exact check of one common period applies
    except ValueError as err:
        assume('ratio' in str(err))
    phase = stopping_phases(frequency, t0)
    ref = Lissajous(frequency=frequency, phase=phase, horizon=0.5 * t0)
    with pytest.raises(ValueError, match='speed') as err:
        check_speed(ref, t0 + 10.0)
    t = stated_time(err)
    if abs(t - t0) > 1.5e-3:  # only an earlier near-stop (by chance) may come first
        s = ref.sample(t)
        assert t < t0 and math.hypot(s.dx, s.dy) < 1e-6 * dense_speeds(ref, 0, t0).max()


@settings(max_examples=40, deadline=None)
@given(st.floats(0.05, 1.0), st.floats(0.3, 3.0), st.floats(-math.pi, math.pi),
       st.floats(-math.pi, math.pi))
def test_no_warning_means_the_speed_stays_up(w: float, ratio: float, px: float,
                                             py: float) -> None:
    try:
        ref = Lissajous(amplitude=(0.6, 0.4), frequency=(w, w * ratio), phase=(px, py),
                        horizon=60.0)
        issues = check_speed(ref, 60.0)
    except ValueError:
        assume(False)  # it stops (a stop is found by the test above)
    speeds = dense_speeds(ref, 0.0, 60.0)
    if issues:
        assert speeds.min() < LOW_SPEED_FRACTION * speeds.max() * (1 + 1e-2)
    else:
        assert speeds.min() >= LOW_SPEED_FRACTION * speeds.max() * (1 - 1e-2)


def test_a_low_speed_stretch_is_warned_about_but_accepted() -> None:
    ref = Lissajous(frequency=(0.2, 0.6), phase=(0.0, 0.02))  # (0, 0) would stop at 7.85 s
    issues = check_speed(ref, 60.0)
    assert len(issues) == 1
    issue = issues[0]
    assert (issue.level, issue.code) == ('warning', 'low-speed')
    assert 'at t = 7.82, 23.53, 39.24, 54.94 s' in issue.message
    lowest = float(re.search(r'lowest ([0-9.e-]+) m/s', issue.message).group(1))
    assert lowest == pytest.approx(dense_speeds(ref, 0.0, 60.0).min(), rel=2e-3)
    assert check_speed(ref, 5.0) == []  # the first dip is after 5 s
    many = check_speed(Lissajous(frequency=ISSUE, horizon=6000.0), 6000.0)[0].message
    assert '... (45 in all)' in many


def test_a_cusp_is_refused() -> None:
    t0 = 12.3456
    phase = stopping_phases(ISSUE, t0)
    # 3e-9 m/s at t0, above TINY_SPEED, but the velocity turns round within nanoseconds
    nudge = (phase[0], phase[1] + 3e-9 / (0.6 * ISSUE[1]))
    with pytest.raises(ValueError, match=rf'at t = {t0:.3f} s .*cusp'):
        Lissajous(frequency=ISSUE, phase=nudge, horizon=30.0)


def test_only_the_moving_part_counts() -> None:
    line = Line(speed=0.2, duration=5.0)
    assert check_speed(line, 60.0) == []  # it comes to rest at its end, by design
    assert check_speed(line, 10.0, start=20.0) == []  # a window after the end
    assert check_speed(Lissajous(duration=7.3), math.inf) == []
    assert check_speed(Circle(), 600.0) == []
    with pytest.raises(ValueError, match='stops'):
        check_speed(Line(speed=1e-10), 1.0)


class Foreign:
    """A reference with nothing but the Reference protocol (no bulk velocities)."""

    def __init__(self, inner: Lissajous) -> None:
        self.inner, self.duration = inner, inner.duration

    def sample(self, t: float) -> object:
        return self.inner.sample(t)

    def positions(self, t: np.ndarray) -> np.ndarray:
        return self.inner.positions(t)


def test_sampled_and_foreign_references() -> None:
    t = np.linspace(0.0, 2.0, 12)  # x = t (2 - t): forward, stop at t = 1, then backward
    stop = SampledReference(t, t * (2.0 - t), np.zeros_like(t), np.zeros_like(t))
    with pytest.raises(ValueError, match=r'at t = 1\.000 s'):
        check_speed(stop, 10.0)
    path = SampledReference(*path_samples(Lissajous(), 60.0, 0.02))
    assert check_speed(path, 60.0) == []

    ref = Lissajous(frequency=ISSUE, phase=stopping_phases(ISSUE, 3.21), duration=2.0)
    assert check_speed(Foreign(ref), 2.0, resolution=0.05) == []
    assert not isinstance(Foreign(ref), VelocityReference)
    assert isinstance(as_velocity_reference(Foreign(ref)), SampledVelocities)
    assert as_velocity_reference(ref) is ref
    assert SampledVelocities(Foreign(ref)).speed_step() == 0.01
    np.testing.assert_allclose(SampledVelocities(Foreign(ref)).velocities(np.array([0.5])),
                               ref.velocities(np.array([0.5])), rtol=0, atol=1e-12)
    longer = Foreign(Lissajous(frequency=ISSUE, phase=stopping_phases(ISSUE, 3.21),
                               horizon=2.0))
    with pytest.raises(ValueError, match=r'at t = 3\.210 s'):
        check_speed(longer, 5.0, resolution=0.05)


def test_commensurate_references_are_checked_as_before() -> None:
    assert Lissajous(horizon=5.0).sample(3.3) == Lissajous().sample(3.3)
    assert make_reference(ScenarioParams(), horizon=1.0).sample(70.0) == \
        Lissajous().sample(70.0)
    with pytest.raises(ValueError, match='zero speed'):  # the stop at 7.85 s is past 1 s,
        Lissajous(frequency=(0.2, 0.6), horizon=1.0)  # but one period covers every run


@pytest.mark.parametrize('kwargs, match', [
    ({'horizon': 0.0}, 'horizon'), ({'horizon': math.nan}, 'horizon'),
    ({'horizon': 1.0, 'resolution': 0.0}, 'resolution'),
    ({'horizon': 1.0, 'start': math.inf}, 'start'),
])
def test_check_speed_validates_its_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        check_speed(Lissajous(), **kwargs)


def test_an_unaffordable_check_is_refused_with_its_reason() -> None:
    with pytest.raises(ValueError, match='shorten the horizon'):
        Lissajous(frequency=(400.0, 400.0 * math.sqrt(2)), horizon=1e5)
