"""control.scene's k-d tree searches (A3 pairs, A1 zones entered) against brute force."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
from vfo_avoid_ros.config.params import ScenarioParams
from vfo_avoid_ros.control import scene
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.scene import (
    check_disjoint,
    check_reference,
    check_scene,
    overlapping_pairs,
)

#: a zone: a centre on a coarse grid (equal centres happen), r and a width R - r that is
#: small, middling or large (large zones among small ones: the two-group search)
ZONE = st.tuples(st.integers(-12, 12), st.integers(-12, 12),
                 st.floats(0.01, 0.05), st.sampled_from([0.02, 0.05, 0.08, 0.4, 1.5]))
SCENES = st.lists(ZONE, min_size=0, max_size=70)


def _table(zones) -> np.ndarray:
    return np.array([[0.1 * x, 0.1 * y, r, r + w] for x, y, r, w in zones]).reshape(-1, 4)


def _brute_pairs(table: np.ndarray) -> list:
    """Every pair i < j with ||p_oi - p_oj|| < R_i + R_j, in ascending (i, j)."""
    m = len(table)
    return [(i, j) for i in range(m) for j in range(i + 1, m)
            if np.hypot(table[i, 0] - table[j, 0], table[i, 1] - table[j, 1])
            < table[i, 3] + table[j, 3]]


@settings(max_examples=150, deadline=None)
@given(SCENES)
def test_overlapping_pairs_are_the_brute_force_pairs_in_order(zones):
    table = _table(zones)
    got = overlapping_pairs(Obstacles.from_array(table))
    assert got.shape[1:] == (2,)
    assert [tuple(p) for p in got.tolist()] == _brute_pairs(table)


@settings(max_examples=150, deadline=None)
@given(SCENES)
def test_a3_names_the_first_ten_brute_force_pairs_and_counts_all(zones):
    table = _table(zones)
    issues = check_disjoint(Obstacles.from_array(table))
    pairs = _brute_pairs(table)
    if not pairs:
        assert issues == []
        return
    names = ', '.join(f'{i}-{j}' for i, j in pairs[:10])
    more = f', ... ({len(pairs)} in all)' if len(pairs) > 10 else ''
    assert issues[0].message == (f'zones D overlap for {len(pairs)} obstacle pair(s) '
                                 f'({names}{more}): the APF sum may have local minima '
                                 '(deadlock)')


REFERENCE = make_reference(ScenarioParams(), 20.0)
T = np.arange(0.0, 20.0 + 0.01, 0.01)
P = REFERENCE.positions(T)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, len(T) - 1), st.integers(-6, 6), st.integers(-6, 6),
                          st.floats(0.01, 0.03), st.sampled_from([0.02, 0.05, 0.6, 1.2])),
                max_size=60))
def test_a1_finds_the_brute_force_zones_first_times_and_distances(zones):
    table = np.array([[P[k, 0] + 0.05 * dx, P[k, 1] + 0.05 * dy, r, r + w]
                      for k, dx, dy, r, w in zones]).reshape(-1, 4)
    issues = check_reference(Obstacles.from_array(table), REFERENCE, 20.0)
    d = np.hypot(P[:, None, 0] - table[None, :, 0], P[:, None, 1] - table[None, :, 1])
    inside = d < table[None, :, 3]
    entered = np.flatnonzero(inside.any(axis=0))
    if entered.size == 0:
        assert issues == []
        return
    first_t = np.array([T[np.argmax(inside[:, j])] for j in entered])
    first = int(entered[np.argmin(first_t)])
    closest = float(np.min(np.where(inside[:, first], d[:, first], np.inf)))
    listed = ', '.join(map(str, entered[:10].tolist()))
    assert f'enters D of {entered.size} obstacle(s) ({listed}' in issues[0].message
    assert (f'first obstacle {first} at t = {first_t.min():.2f} s, passing '
            f'{closest:.3f} m' in issues[0].message)


def test_the_checks_search_the_tree_of_the_centres_the_control_step_asks(monkeypatch):
    """A3 and A1 build no tree of the centres of their own: Obstacles.centre_tree serves."""
    rng = np.random.default_rng(5)
    table = np.column_stack([rng.uniform(-3, 3, (400, 2)), np.full(400, 0.02),
                             np.r_[np.full(399, 0.05), 0.9]])
    obstacles = Obstacles.from_array(table)
    built = []
    real = scene.cKDTree
    monkeypatch.setattr(scene, 'cKDTree', lambda data: built.append(len(data)) or real(data))
    issues = check_scene(obstacles, REFERENCE, horizon=20.0)
    assert {i.code for i in issues} >= {'A1', 'A3'}
    assert sorted(built) == [1, len(T)]   # the large zone's group, the samples of p_d
    assert obstacles.centre_tree().n == 400


def test_a1_samples_of_a_reference_are_made_once_and_serve_only_it(monkeypatch):
    """ReferenceBlocks: a new obstacle list against the same reference reuses the tree."""
    table = np.column_stack([P[[100, 900]], np.full(2, 0.02), np.full(2, 0.05)])
    fresh = [check_reference(Obstacles.from_array(table + k * 1e-3), REFERENCE, 20.0)
             for k in range(3)]
    built = []
    real = scene.cKDTree
    monkeypatch.setattr(scene, 'cKDTree', lambda data: built.append(len(data)) or real(data))
    samples = scene.ReferenceBlocks(REFERENCE, 20.0)
    kept = [check_reference(Obstacles.from_array(table + k * 1e-3), REFERENCE, 20.0,
                            samples=samples) for k in range(3)]
    assert kept == fresh and fresh[0]
    assert built == [len(T)]                                # one tree of p_d for the three
    other = make_reference(ScenarioParams(), 20.0)          # equal, but another reference
    assert not samples.serves(other, 20.0, scene.A1_RESOLUTION)
    assert not samples.serves(REFERENCE, 10.0, scene.A1_RESOLUTION)
    assert check_reference(Obstacles.from_array(table), other, 10.0, samples=samples) \
        == check_reference(Obstacles.from_array(table), other, 10.0)


def test_a1_samples_of_a_long_reference_are_made_again_block_by_block(monkeypatch):
    monkeypatch.setattr(scene, 'SPEED_BLOCK', 700)
    table = np.column_stack([P[[100, 1900]], np.full(2, 0.02), np.full(2, 0.05)])
    samples = scene.ReferenceBlocks(REFERENCE, 20.0)
    first = check_reference(Obstacles.from_array(table), REFERENCE, 20.0, samples=samples)
    again = check_reference(Obstacles.from_array(table), REFERENCE, 20.0, samples=samples)
    assert first == again == check_reference(Obstacles.from_array(table), REFERENCE, 20.0)
    assert [len(t) for t, _tree in samples.blocks()] == [700, 700, len(T) - 1400]
