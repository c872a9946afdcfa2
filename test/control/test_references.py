"""Reference trajectories: exact derivatives, orientation, rest at the ends, Path round trip."""

from __future__ import annotations

import dataclasses
import math
import pickle

from hypothesis import assume, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from vfo_avoid_ros.config.params import ScenarioParams, TRAJECTORY_TYPES
from vfo_avoid_ros.control.references import (
    Circle,
    FigureEight,
    Line,
    Lissajous,
    make_reference,
    path_samples,
    sample_times,
    SampledReference,
)

H = 1e-5
coord = st.floats(-2.0, 2.0)
amp = st.floats(0.1, 1.5).flatmap(lambda a: st.sampled_from((a, -a)))
base = st.floats(0.1, 1.5)
phase = st.floats(-math.pi, math.pi)
times = st.floats(0.0, 50.0)
directions = st.sampled_from((1, -1))


def wrap(a: float) -> float:
    return math.remainder(a, 2.0 * math.pi)


@st.composite
def lissajous(draw: st.DrawFn) -> Lissajous:
    w = draw(base)
    p, q = draw(st.integers(1, 4)), draw(st.integers(1, 4))
    try:
        return Lissajous((draw(coord), draw(coord)), (draw(amp), draw(amp)),
                         (p * w, q * w), (draw(phase), draw(phase)), draw(directions))
    except ValueError:
        assume(False)


@st.composite
def analytic(draw: st.DrawFn) -> object:
    kind = draw(st.sampled_from(('lissajous', 'circle', 'eight', 'line')))
    center, sig = (draw(coord), draw(coord)), draw(directions)
    if kind == 'lissajous':
        return draw(lissajous())
    if kind == 'circle':
        return Circle(center, draw(st.floats(0.1, 2.0)), draw(base), draw(phase), sig)
    if kind == 'eight':
        return FigureEight(center, (draw(amp), draw(amp)), draw(base), draw(phase), sig)
    return Line(center, draw(phase), draw(st.floats(0.01, 2.0)), math.inf, sig)


def central(ref: object, t: float, field: str, h: float = H) -> float:
    return (getattr(ref.sample(t + h), field) - getattr(ref.sample(t - h), field)) / (2 * h)


@settings(max_examples=150, deadline=None)
@given(analytic(), times)
def test_analytic_derivatives_match_finite_differences(ref: object, t: float) -> None:
    s = ref.sample(t + 1.0)
    for f, df in (('x', 'dx'), ('y', 'dy'), ('dx', 'ddx'), ('dy', 'ddy')):
        assert central(ref, t + 1.0, f) == pytest.approx(getattr(s, df), abs=1e-6)


@settings(max_examples=150, deadline=None)
@given(analytic(), times)
def test_theta_follows_velocity_with_direction(ref: object, t: float) -> None:
    s = ref.sample(t)
    heading = math.atan2(s.dy, s.dx)
    expected = heading if ref.sigma > 0 else heading + math.pi
    assert abs(wrap(s.theta - expected)) < 1e-9
    assert s.u2d == pytest.approx(ref.sigma * math.hypot(s.dx, s.dy))
    assert s.sigma == ref.sigma


@settings(max_examples=150, deadline=None)
@given(analytic(), times)
def test_u1d_is_the_rate_of_theta(ref: object, t: float) -> None:
    t += 1.0
    s = ref.sample(t)
    assume(math.hypot(s.dx, s.dy) > 1e-2)
    h = 1e-6
    rate = wrap(ref.sample(t + h).theta - ref.sample(t - h).theta) / (2 * h)
    assert rate == pytest.approx(s.u1d, rel=1e-4, abs=1e-4)


def test_backward_orientation_is_opposite_to_velocity() -> None:
    fwd, back = Lissajous(direction=1), Lissajous(direction=-1)
    for t in np.linspace(0.0, 20.0, 41):
        a, b = fwd.sample(float(t)), back.sample(float(t))
        assert (a.x, a.y, a.dx, a.dy) == (b.x, b.y, b.dx, b.dy)
        assert abs(wrap(b.theta - a.theta - math.pi)) < 1e-12
        assert b.u2d == pytest.approx(-a.u2d) and b.u2d < 0.0
        assert b.u1d == pytest.approx(a.u1d)


def test_paper_lissajous_centre_and_shape() -> None:
    ref = Lissajous()
    p = ref.positions(np.linspace(0.0, 2 * math.pi / 0.2, 2001))
    assert np.allclose(p.mean(axis=0), 0.0, atol=1e-3)
    assert np.allclose(np.abs(p).max(axis=0), [0.6, 0.6], atol=1e-4)
    assert ref.duration == math.inf


@pytest.mark.parametrize('freq, ph', [((1.0, 1.0), (0.0, 0.0)), ((1.0, 3.0), (0.0, 0.0)),
                                      ((0.5, 1.5), (0.3, 0.9)), ((0.0, 1.0), (0.0, 0.0))])
def test_zero_speed_lissajous_is_rejected(freq: tuple, ph: tuple) -> None:
    with pytest.raises(ValueError, match='speed'):
        Lissajous(frequency=freq, phase=ph)


def test_excitation_checks() -> None:
    with pytest.raises(ValueError, match='amplitude'):
        Lissajous(amplitude=(0.0, 0.5))
    with pytest.raises(ValueError, match='ratio'):
        Lissajous(frequency=(1.0, math.pi))
    Lissajous(frequency=(1.0, math.pi), duration=30.0)  # finite: checked over [0, 30]
    Lissajous(frequency=(1.0, 1.0), phase=(0.0, 0.5))  # an ellipse: never at rest
    with pytest.raises(ValueError):
        Circle(radius=0.0)
    with pytest.raises(ValueError):
        Line(speed=0.0)
    with pytest.raises(ValueError, match='direction'):
        Lissajous(direction=0)
    with pytest.raises(ValueError, match='center'):
        Circle(center=(math.nan, 0.0))


@settings(max_examples=40, deadline=None)
@given(analytic())
def test_periodic_references_keep_moving(ref: object) -> None:
    assume(not isinstance(ref, Line))
    speeds = [math.hypot(s.dx, s.dy) for s in map(ref.sample, np.linspace(0, 60, 6001))]
    assert min(speeds) > 0.0


def test_circle_and_figure_eight_geometry() -> None:
    c = Circle((0.5, -0.2), 0.4, 0.7, 0.3)
    for t in np.linspace(0.0, 10.0, 21):
        s = c.sample(float(t))
        assert math.hypot(s.x - 0.5, s.y + 0.2) == pytest.approx(0.4)
        assert math.hypot(s.dx, s.dy) == pytest.approx(0.28)
        assert s.u1d == pytest.approx(0.7)
    e = FigureEight((0.0, 0.0), (0.6, 0.3), 0.5)
    p = e.positions(np.linspace(0.0, 4 * math.pi, 4001))
    assert np.allclose(np.abs(p).max(axis=0), [0.6, 0.3], atol=1e-4)
    s0, s_half = e.sample(0.0), e.sample(2 * math.pi)  # the crossing, passed twice
    assert (s0.x, s0.y) == pytest.approx((0.0, 0.0)) and s_half.x == pytest.approx(0.0)
    assert s0.dx * s_half.dx < 0.0


def test_line_is_straight_and_ends_at_rest() -> None:
    ref = Line((1.0, 2.0), math.pi / 2, 0.2, 5.0, -1)
    s = ref.sample(2.5)
    assert (s.x, s.y, s.dx, s.dy) == pytest.approx((1.0, 2.5, 0.0, 0.2))
    assert abs(wrap(s.theta + math.pi / 2)) < 1e-12 and s.sigma == -1.0
    end = ref.sample(7.0)
    assert (end.x, end.y, end.dx, end.dy, end.ddx, end.ddy) == pytest.approx(
        (1.0, 3.0, 0.0, 0.0, 0.0, 0.0))
    assert end.theta == s.theta and end.sigma == -1.0
    assert np.allclose(ref.positions(np.array([-1.0, 10.0])), [[1.0, 2.0], [1.0, 3.0]])


@pytest.mark.parametrize('ref', [Lissajous(duration=7.3, direction=-1),
                                 Circle(duration=3.0), FigureEight(duration=11.0),
                                 Line(duration=2.0)])
def test_finite_references_rest_at_both_ends(ref: object) -> None:
    d = ref.duration
    last, moving = ref.sample(d - 1e-9), ref.sample(d)
    for t in (d, d + 0.5, 1e9, math.inf):
        s = ref.sample(t)
        assert all(math.isfinite(v) for v in tuple(s))
        assert (s.dx, s.dy, s.ddx, s.ddy) == (0.0, 0.0, 0.0, 0.0)
        assert s.u2d == 0.0 and s.u1d == 0.0
        assert (s.x, s.y) == pytest.approx((last.x, last.y), abs=1e-8)
        assert s.theta == pytest.approx(last.theta, abs=1e-6) and s.sigma == last.sigma
    assert moving.dx == 0.0
    first, before = ref.sample(0.0), ref.sample(-3.0)
    assert (before.x, before.y, before.theta, before.sigma) == (
        first.x, first.y, first.theta, first.sigma)
    assert (before.dx, before.dy) == (0.0, 0.0)


def random_path(seed: int, n: int) -> tuple:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.05, 0.5, n)) + 100.0
    x, y = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    return t, x, y, rng.uniform(-math.pi, math.pi, n)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.integers(4, 30))
def test_sampled_reference_is_c2_and_interpolates(seed: int, n: int) -> None:
    t, x, y, th = random_path(seed, n)
    ref = SampledReference(t, x, y, th)
    assert ref.start_time == t[0] and ref.duration == pytest.approx(t[-1] - t[0])
    eps = 1e-9
    for tk, xk, yk in zip(t[1:-1] - t[0], x[1:-1], y[1:-1], strict=True):
        a, b, k = ref.sample(tk - eps), ref.sample(tk + eps), ref.sample(tk)
        assert (k.x, k.y) == pytest.approx((xk, yk), abs=1e-9)
        for f, tol in (('x', 1e-6), ('y', 1e-6), ('dx', 1e-5), ('dy', 1e-5),
                       ('ddx', 1e-3), ('ddy', 1e-3)):
            assert getattr(a, f) == pytest.approx(getattr(b, f), abs=tol)
    mid = (t[1:] + t[:-1]) / 2 - t[0]
    p = ref.positions(mid)
    assert np.allclose(p, [(s.x, s.y) for s in map(ref.sample, mid)], atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.integers(2, 40))
def test_sampled_reference_unpickled_samples_bit_for_bit(seed: int, n: int) -> None:
    """A reference that travels from the input process samples exactly as the original."""
    t, x, y, th = random_path(seed, n)
    ref = SampledReference(t, x, y, th)
    copy = pickle.loads(pickle.dumps(ref))
    times = np.linspace(-0.5, ref.duration + 0.5, 257)
    assert [copy.sample(tk) for tk in times] == [ref.sample(tk) for tk in times]
    # out of order too: the piece kept from the last read is not the one asked for
    assert [copy.sample(tk) for tk in times[::-7]] == [ref.sample(tk) for tk in times[::-7]]
    assert np.array_equal(copy.positions(times), ref.positions(times))
    assert np.array_equal(copy.velocities(times), ref.velocities(times))
    assert copy.speed_step() == ref.speed_step()


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 1.0))
def test_sampled_derivatives_match_finite_differences(seed: int, frac: float) -> None:
    t, x, y, th = random_path(seed, 8)
    ref = SampledReference(t, x, y, th)
    tm = 1e-3 + frac * (ref.duration - 2e-3)
    s = ref.sample(tm)
    h = 1e-7
    for f, df in (('x', 'dx'), ('y', 'dy'), ('dx', 'ddx'), ('dy', 'ddy')):
        assert central(ref, tm, f, h) == pytest.approx(getattr(s, df), rel=1e-4, abs=1e-4)


def test_sampled_backward_detection_from_orientations() -> None:
    t = np.linspace(0.0, 4.0, 41)
    x, y = 0.3 * t, np.zeros_like(t)
    back = SampledReference(t, x, y, np.full_like(t, math.pi))
    fwd = SampledReference(t, x, y, np.zeros_like(t))
    assert np.all(back.sigmas == -1.0) and np.all(fwd.sigmas == 1.0)
    for tm in (0.0, 1.23, 3.99):
        b, f = back.sample(tm), fwd.sample(tm)
        assert b.sigma == -1.0 and f.sigma == 1.0
        assert abs(wrap(b.theta - math.pi)) < 1e-9 and abs(f.theta) < 1e-9
        assert b.u2d == pytest.approx(-0.3) and f.u2d == pytest.approx(0.3)


def test_sampled_reversal_keeps_orientation() -> None:
    t = np.linspace(0.0, 2.0, 12)  # x = t (2 - t): forward, stop at t = 1, then backward
    ref = SampledReference(t, t * (2.0 - t), np.zeros_like(t), np.zeros_like(t))
    for tm in np.linspace(0.0, 1.99, 200):
        s = ref.sample(float(tm))
        if abs(tm - 1.0) > 1e-9:  # at the stop itself either sign is right
            assert s.sigma == (1.0 if tm < 1.0 else -1.0)
        assert abs(wrap(s.theta)) < 1e-9
        assert s.dx == pytest.approx(2.0 - 2.0 * tm, abs=1e-9)


def test_sampled_rest_and_unwrapped_theta() -> None:
    t = np.array([0.0, 1.0, 2.0, 3.0])  # turning in place through +-pi
    th = np.array([3.0, 3.1, -3.1, -3.0])
    ref = SampledReference(t, np.ones(4), np.ones(4), th)
    assert ref.sample(1.5).theta == pytest.approx(math.pi)  # unwrapped, not through 0
    assert abs(wrap(ref.sample(2.5).theta + 3.05)) < 1e-9
    end = ref.sample(10.0)
    assert (end.x, end.y, end.dx, end.ddy) == (1.0, 1.0, 0.0, 0.0)
    assert abs(wrap(end.theta + 3.0)) < 1e-9 and end.sigma == 1.0
    two = SampledReference([5.0, 6.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0])
    assert two.sample(0.5).x == pytest.approx(0.5) and two.sample(0.5).dx == pytest.approx(1)


@pytest.mark.parametrize('t, x, y, th, match', [
    ([0.0], [0.0], [0.0], [0.0], 'at least 2'),
    ([0.0, 1.0, 1.0], [0, 1, 2], [0, 0, 0], [0, 0, 0], 'increasing'),
    ([0.0, 2.0, 1.0], [0, 1, 2], [0, 0, 0], [0, 0, 0], 'increasing'),
    ([0.0, 1.0], [0.0, math.nan], [0.0, 0.0], [0.0, 0.0], 'NaN'),
    ([0.0, math.inf], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0], 'NaN or inf'),
    ([0.0, 1.0], [0.0, 1.0], [0.0, 0.0], [0.0], 'samples'),
])
def test_sampled_rejects_bad_input(t: list, x: list, y: list, th: list, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SampledReference(t, x, y, th)


@pytest.mark.parametrize('direction', [1, -1])
def test_round_trip_analytic_to_path(direction: int) -> None:
    ref = Lissajous(direction=direction)
    t, x, y, th = path_samples(ref, 60.0, 0.02)
    assert t[0] == 0.0 and t[-1] == pytest.approx(60.0) and np.all(np.diff(t) <= 0.02 + 1e-12)
    back = SampledReference(t, x, y, th)
    for tm in np.linspace(0.0, 59.99, 997):
        a, b = ref.sample(float(tm)), back.sample(float(tm))
        assert math.hypot(a.x - b.x, a.y - b.y) < 1e-4
        assert math.hypot(a.dx - b.dx, a.dy - b.dy) < 1e-5
        assert math.hypot(a.ddx - b.ddx, a.ddy - b.ddy) < 1e-3
        assert abs(wrap(a.theta - b.theta)) < 1e-6 and a.sigma == b.sigma


def test_sample_times_cover_the_finite_span() -> None:
    assert np.allclose(sample_times(Line(duration=0.1), 60.0, 0.03),
                       np.linspace(0.0, 0.1, 5))
    assert sample_times(Lissajous(), 1.0, 0.25).tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    short = path_samples(Line(duration=0.0), 5.0, 0.1)
    assert len(short[0]) == 2 and short[1][0] == short[1][1]
    with pytest.raises(ValueError):
        sample_times(Lissajous(), 1.0, 0.0)


@pytest.mark.parametrize('kind', TRAJECTORY_TYPES)
def test_make_reference_uses_the_scenario(kind: str) -> None:
    params = ScenarioParams(trajectory=kind, center=(0.1, -0.2), amplitude=(0.5, 0.4),
                            frequency=(0.3, 0.6), phase=(0.2, 0.4), direction=-1,
                            line_heading=0.7, line_speed=0.15, duration=12.0)
    ref = make_reference(params)
    expected = {'lissajous': Lissajous(params.center, params.amplitude, params.frequency,
                                       params.phase, -1, 12.0),
                'circle': Circle(params.center, 0.5, 0.3, 0.2, -1, 12.0),
                'figure_eight': FigureEight(params.center, params.amplitude, 0.3, 0.2, -1,
                                            12.0),
                'line': Line(params.center, 0.7, 0.15, 12.0, -1)}[kind]
    assert type(ref) is type(expected) and ref.duration == 12.0
    for tm in (0.0, 3.3, 11.9, 20.0):
        assert ref.sample(tm) == expected.sample(tm)
    assert ref.sample(5.0).sigma == -1.0
    with pytest.raises(ValueError, match='unknown'):
        make_reference(dataclasses.replace(params, trajectory='spiral'))
