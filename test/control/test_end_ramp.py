"""The end ramp (control.end_ramp): a finite reference slowing smoothly to rest."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from vfo_avoid_ros.config.params import ScenarioParams
from vfo_avoid_ros.control.end_ramp import ease, EasedEnd
from vfo_avoid_ros.control.excitation import check_speed
from vfo_avoid_ros.control.references import Circle, Line, Lissajous, make_reference

RAMP = 4.0


def _lissajous(duration: float = 40.0) -> Lissajous:
    return Lissajous((0.0, 0.0), (0.6, 0.4), (0.2, 0.4), (0.0, 0.3), 1, duration)


def test_ease_runs_from_full_speed_to_rest_with_zero_slope_at_both_ends():
    assert ease(0.0) == (0.0, 1.0, 0.0)
    s, phi, dphi = ease(1.0)
    assert s == pytest.approx(0.5) and phi == pytest.approx(0.0, abs=1e-15)
    assert dphi == pytest.approx(0.0, abs=1e-15)
    taus = np.linspace(0.0, 1.0, 101)
    phis = [ease(t)[1] for t in taus]
    assert np.all(np.diff(phis) < 0.0)                  # the speed only falls
    assert min(ease(t)[2] for t in taus) == pytest.approx(-math.pi / 2)


def test_before_the_ramp_it_is_the_curve_sample_for_sample():
    curve = _lissajous()
    eased = EasedEnd(_lissajous(), RAMP)
    for t in (-1.0, 0.0, 7.3, 35.999):
        assert eased.sample(t) == curve.sample(t)
    t = np.array([0.0, 10.0, 35.9])
    assert np.array_equal(eased.positions(t), curve.positions(t))


@pytest.mark.parametrize('t', [36.2, 37.0, 38.5, 39.7])
def test_the_derivatives_are_those_of_the_warped_curve(t):
    eased = EasedEnd(_lissajous(), RAMP)
    h = 1e-6
    a, q, b = eased.sample(t - h), eased.sample(t), eased.sample(t + h)
    assert (b.x - a.x) / (2 * h) == pytest.approx(q.dx, abs=1e-8)
    assert (b.y - a.y) / (2 * h) == pytest.approx(q.dy, abs=1e-8)
    assert (b.dx - a.dx) / (2 * h) == pytest.approx(q.ddx, abs=1e-7)
    assert (b.dy - a.dy) / (2 * h) == pytest.approx(q.ddy, abs=1e-7)
    # same path, same heading: the curve at the warped time
    c = eased.curve.sample(eased.curve_time(t))
    assert (q.x, q.y, q.theta, q.sigma) == (c.x, c.y, c.theta, c.sigma)
    assert np.allclose(eased.positions(np.array([t])), [[q.x, q.y]])


def test_speed_and_acceleration_are_continuous_and_the_deceleration_bounded():
    eased = EasedEnd(_lissajous(), RAMP)
    t = np.linspace(30.0, 41.0, 11001)
    rows = [eased.sample(float(ti)) for ti in t]
    v = np.array([math.hypot(r.dx, r.dy) for r in rows])
    acc = np.array([(r.ddx, r.ddy) for r in rows])
    assert np.max(np.abs(np.diff(v))) < 1e-3                 # no jump in speed
    assert np.max(np.abs(np.diff(acc, axis=0))) < 1e-3       # nor in p_d''
    assert v[t >= 40.0].max() == 0.0 and v[t < 36.0].min() > 0.0
    # the tangential deceleration: at most pi / 2 x the speed at the ramp's start / ramp
    tangential = np.array([(r.dx * r.ddx + r.dy * r.ddy) / max(math.hypot(r.dx, r.dy), 1e-12)
                           for r in rows])
    curve = eased.curve
    peak = max(math.hypot(curve.sample(s).dx, curve.sample(s).dy)
               for s in np.linspace(36.0, 38.0, 201))
    slow = (t > 36.0) & (t < 40.0)
    along = [curve.sample(eased.curve_time(ti)) for ti in t[slow]]
    own = np.array([(a.dx * a.ddx + a.dy * a.ddy) / math.hypot(a.dx, a.dy) for a in along])
    phi = np.array([ease((ti - 36.0) / RAMP)[1] for ti in t[slow]])
    assert np.all(-tangential[slow] <= math.pi / 2 * peak / RAMP + phi ** 2 * np.abs(own) + 1e-9)


def test_it_rests_at_the_curve_point_half_a_ramp_before_the_end():
    eased = EasedEnd(_lissajous(), RAMP)
    end = _lissajous().sample(38.0)
    for t in (40.0, 45.0):
        q = eased.sample(t)
        assert (q.x, q.y) == pytest.approx((end.x, end.y), abs=1e-12)
        assert (q.dx, q.dy, q.ddx, q.ddy) == (0.0, 0.0, 0.0, 0.0)
        assert q.theta == pytest.approx(end.theta)
    assert eased.duration == 40.0
    assert np.allclose(eased.positions(np.array([40.0, 60.0])), [[end.x, end.y]] * 2)


def test_backward_and_line_references_keep_their_heading():
    back = EasedEnd(Circle((0.0, 0.0), 0.5, 0.2, 0.0, -1, 20.0), 2.0)
    c = back.curve.sample(back.curve_time(19.5))
    assert back.sample(19.5).theta == c.theta and back.sample(19.5).sigma == -1.0
    line = EasedEnd(Line((0.0, 0.0), 0.3, 0.1, 10.0), 2.0)
    assert line.sample(9.9).theta == pytest.approx(0.3)
    assert line.sample(10.0).x == pytest.approx(0.9 * math.cos(0.3))


def test_the_designed_stop_is_no_loss_of_excitation():
    eased = EasedEnd(_lissajous(), RAMP)
    assert check_speed(eased, 40.0) == check_speed(_lissajous(), 40.0)


def test_make_reference_eases_only_with_a_ramp_and_the_ramp_is_checked():
    params = ScenarioParams(amplitude=(0.6, 0.4), duration=40.0)
    assert not isinstance(make_reference(params), EasedEnd)   # 0: today's sudden stop
    eased = make_reference(dataclasses.replace(params, end_ramp=RAMP))
    assert isinstance(eased, EasedEnd) and eased.ramp == RAMP
    with pytest.raises(ValueError, match='end_ramp'):
        dataclasses.replace(params, end_ramp=50.0)
    with pytest.raises(ValueError, match='end_ramp'):
        ScenarioParams(end_ramp=1.0)                          # periodic: no end
    with pytest.raises(ValueError, match='finite duration'):
        EasedEnd(Lissajous(duration=math.inf), 1.0)
    with pytest.raises(ValueError, match='at most the duration'):
        EasedEnd(_lissajous(3.0), 4.0)
