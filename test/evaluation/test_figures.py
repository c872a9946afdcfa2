"""Figures: PNG files written, obstacle circles drawn, desired-point jumps detected."""

from hypothesis import given, settings
from hypothesis import strategies as st
import matplotlib.image
from matplotlib.patches import Circle
import numpy as np
import pytest
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.evaluation import figures

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
OBSTACLES = np.array([[0.48, -0.3, 0.1, 0.3], [-0.4, 0.3, 0.1, 0.25]])


def synthetic_trace(n=300, freeze=(100, 150)):
    """Circle reference held during ``freeze`` and then jumping ahead; robot lagging."""
    t = np.arange(n) / 45.0
    tau = t.copy()
    tau[freeze[0]:freeze[1]] = t[freeze[0]]
    trace = {name: np.zeros(n) for name in STATE_FIELDS}
    trace.update(t=t, xd=0.6 * np.cos(0.5 * tau), yd=0.6 * np.sin(0.5 * tau),
                 thetad=0.5 * tau + np.pi / 2, s=np.ones(n))
    trace['x'] = 0.9 * trace['xd']
    trace['y'] = 0.9 * trace['yd']
    trace['ex'] = trace['xd'] - trace['x']
    trace['ey'] = trace['yd'] - trace['y']
    trace['u1'] = np.sin(t)
    trace['u2'] = 0.1 * np.cos(t)
    trace['omega_R'] = 12.0 * np.sin(t)
    trace['omega_L'] = -12.0 * np.sin(t)
    trace['omega_R_cmd'] = np.clip(trace['omega_R'], -10.0, 10.0)
    trace['omega_L_cmd'] = np.clip(trace['omega_L'], -10.0, 10.0)
    trace['in_gamma'][freeze[0]:freeze[1]] = 1.0
    trace['in_gamma'][200:220] = 1.0
    trace['w_norm'] = 0.2 * trace['in_gamma']
    return trace


def test_desired_jumps_finds_the_unfreeze_jump():
    trace = synthetic_trace()
    jumps = figures.desired_jumps(trace['xd'], trace['yd'])
    assert list(jumps) == [149]


def test_desired_jumps_none_on_smooth_path():
    t = np.linspace(0.0, 20.0, 1000)
    assert figures.desired_jumps(np.cos(t), np.sin(2 * t)).size == 0
    assert figures.desired_jumps(np.zeros(10), np.zeros(10)).size == 0


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 97), st.floats(0.05, 5.0), st.floats(0.0, 6.28))
def test_desired_jumps_on_a_line_with_one_jump(at, size, heading):
    s = np.arange(100) * 1e-3
    s[at + 1:] += size
    xd, yd = s * np.cos(heading), s * np.sin(heading)
    assert list(figures.desired_jumps(xd, yd)) == [at]


def test_xy_figure_draws_two_circles_per_obstacle():
    fig = figures.xy_figure(synthetic_trace(), OBSTACLES)
    ax = fig.axes[0]
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert len(circles) == 2 * len(OBSTACLES)
    radii = sorted(c.radius for c in circles)
    assert radii == pytest.approx(sorted(OBSTACLES[:, 2:].ravel()))
    labels = [line.get_label() for line in ax.get_lines()]
    assert 'desired-point jump' in labels
    assert ax.get_aspect() == 1.0


def test_avoidance_figure_shades_each_gamma_interval():
    fig = figures.avoidance_figure(synthetic_trace(), OBSTACLES)
    assert len(fig.axes) == 2  # ||w|| and the twin flag axis
    assert len(fig.axes[0].patches) == 2  # two runs of in_gamma
    flag = fig.axes[1].get_lines()[0].get_ydata()
    assert set(np.unique(flag)) == {0.0, 1.0}


def test_controls_figure_has_limit_lines():
    fig = figures.controls_figure(synthetic_trace(), omega_max=10.0)
    assert len(fig.axes) == 3
    wheel_lines = fig.axes[2].get_lines()
    limits = [ln for ln in wheel_lines if np.ptp(ln.get_ydata()) == 0.0]
    assert sorted(ln.get_ydata()[0] for ln in limits) == [-10.0, 10.0]


def _assert_pngs(paths, names):
    """Each file is a PNG that decodes to a picture with something drawn on it."""
    assert [p.name for p in paths] == names
    for p in paths:
        assert p.read_bytes().startswith(PNG_MAGIC)
        pixels = matplotlib.image.imread(p)
        height, width = pixels.shape[:2]
        assert height >= 200 and width >= 200, p.name
        # a blank canvas has one colour; axes, lines and text give many
        colours = np.unique(pixels.reshape(-1, pixels.shape[-1]), axis=0)
        assert len(colours) > 20, p.name
        # ink: a real share of the pixels differs from the background (the most common)
        background = np.all(pixels == pixels[0, 0], axis=-1).mean()
        assert background < 0.97, p.name


def test_make_figures_writes_pngs(tmp_path):
    paths = figures.make_figures(synthetic_trace(), OBSTACLES, tmp_path / 'fig',
                                 omega_max=10.0, title='synthetic')
    _assert_pngs(paths, ['xy.png', 'position_errors.png', 'angle_errors.png',
                         'controls.png', 'avoidance.png'])


def test_make_figures_without_obstacles(tmp_path):
    paths = figures.make_figures(synthetic_trace(), np.zeros((0, 4)), tmp_path)
    _assert_pngs(paths, ['xy.png', 'position_errors.png', 'angle_errors.png',
                         'controls.png', 'avoidance.png'])


def test_compare_figures_writes_pngs(tmp_path):
    traces = {'frozen': synthetic_trace(), 'late': synthetic_trace(freeze=(50, 120))}
    paths = figures.compare_figures(traces, OBSTACLES, tmp_path)
    _assert_pngs(paths, ['compare_xy.png', 'compare_error.png'])
    fig = figures.compare_xy_figure(traces, OBSTACLES)
    assert {'frozen', 'late'} <= {ln.get_label() for ln in fig.axes[0].get_lines()}
