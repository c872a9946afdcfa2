"""PNG figures of one run (paper Figs. 6-30) and overlays of several runs.

Uses ``matplotlib.figure.Figure`` directly (Agg rendering, no pyplot), so nothing
leaks into pyplot's global figure registry.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from matplotlib.axes import Axes
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle
import numpy as np
from vfo_avoid_ros.control.zones import gamma_mask, obstacle_table
from vfo_avoid_ros.evaluation import metrics

DPI = 120
#: Legends sit right of the axes so they never hide data.
LEGEND = {'loc': 'upper left', 'bbox_to_anchor': (1.01, 1.0), 'fontsize': 'small',
          'borderaxespad': 0.0}
#: (field, legend label) pairs of one time-series panel, with its y label.
Panel = Tuple[str, Sequence[Tuple[str, str]]]


def desired_jumps(xd: np.ndarray, yd: np.ndarray, factor: float = 10.0,
                  min_step: float = 1e-9) -> np.ndarray:
    """Return the indices i where the desired point jumps between samples i and i + 1.

    A jump is a step longer than ``factor`` times the median of the non-zero steps
    (held, frozen samples have zero steps and do not count) and than ``min_step``.
    """
    steps = np.hypot(np.diff(np.asarray(xd, dtype=float)), np.diff(np.asarray(yd, dtype=float)))
    moving = steps[np.isfinite(steps) & (steps > min_step)]
    if moving.size == 0:
        return np.zeros(0, dtype=int)
    threshold = max(factor * float(np.median(moving)), min_step)
    return np.flatnonzero(np.isfinite(steps) & (steps > threshold))


def _relative_time(trace: Mapping[str, np.ndarray]) -> np.ndarray:
    t = np.asarray(trace['t'], dtype=float)
    return t - t[0] if t.size else t


def _new_figure(rows: int, title: str, size: Tuple[float, float] = (8.0, 3.0)) -> Figure:
    fig = Figure(figsize=(size[0], size[1] * rows), layout='constrained')
    if title:
        fig.suptitle(title)
    return fig


def draw_obstacles(ax: Axes, obstacles: Any) -> None:
    """Each obstacle as a filled grey r circle and a dashed R circle (Sec. 2.2).

    Two collections, not a patch per circle: 10,000 obstacles draw in about a second.
    """
    table = obstacle_table(obstacles)
    if len(table) == 0:
        return
    centres = table[:, :2]
    ax.add_collection(PatchCollection(
        [Circle(c, r) for c, r in zip(centres, table[:, 2], strict=True)],
        facecolor='0.6', edgecolor='0.3', label='obstacle (r)'))
    ax.add_collection(PatchCollection(
        [Circle(c, R) for c, R in zip(centres, table[:, 3], strict=True)],
        facecolor='none', linestyle='--', edgecolor='0.4', label='APF range (R)'))
    ax.update_datalim(np.concatenate([centres - table[:, 3:4], centres + table[:, 3:4]]))
    ax.autoscale_view()


def _split_at(values: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """Insert NaN after each cut index so a line is not drawn across it."""
    return np.insert(np.asarray(values, dtype=float), cuts + 1, np.nan)


def _draw_jumps(ax: Axes, xd: np.ndarray, yd: np.ndarray, jumps: np.ndarray) -> None:
    if jumps.size == 0:
        return
    seg_x = np.column_stack([xd[jumps], xd[jumps + 1], np.full(jumps.size, np.nan)]).ravel()
    seg_y = np.column_stack([yd[jumps], yd[jumps + 1], np.full(jumps.size, np.nan)]).ravel()
    ax.plot(seg_x, seg_y, ':', color='tab:blue', label='desired-point jump')
    for i in jumps:
        ax.annotate('', xy=(xd[i + 1], yd[i + 1]), xytext=(xd[i], yd[i]),
                    arrowprops={'arrowstyle': '->', 'linestyle': ':', 'color': 'tab:blue'})


def _xy_axes(ax: Axes, obstacles: Any) -> None:
    draw_obstacles(ax, obstacles)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)


def xy_figure(trace: Mapping[str, np.ndarray], obstacles: Any, title: str = '') -> Figure:
    """Plot the (x, y) plane: obstacles, desired and real paths, starts and jumps (Fig. 6)."""
    fig = _new_figure(1, title, (7.0, 6.0))
    ax = fig.add_subplot()
    xd, yd = np.asarray(trace['xd'], dtype=float), np.asarray(trace['yd'], dtype=float)
    x, y = np.asarray(trace['x'], dtype=float), np.asarray(trace['y'], dtype=float)
    jumps = desired_jumps(xd, yd)
    ax.plot(_split_at(xd, jumps), _split_at(yd, jumps), '-', color='tab:blue', lw=1.0,
            label='desired path')
    _draw_jumps(ax, xd, yd, jumps)
    ax.plot(x, y, '-', color='tab:red', lw=1.4, label='real path')
    ax.plot(xd[:1], yd[:1], 's', color='tab:blue', label='desired start')
    ax.plot(x[:1], y[:1], 'o', color='tab:red', label='robot start')
    _xy_axes(ax, obstacles)
    ax.legend(**LEGEND)
    return fig


def _series_figure(trace: Mapping[str, np.ndarray], panels: Sequence[Panel],
                   title: str) -> Tuple[Figure, List[Axes]]:
    """One stacked panel per entry of ``panels``, sharing the time axis."""
    fig = _new_figure(len(panels), title)
    axes = list(fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0])
    t = _relative_time(trace)
    for ax, (ylabel, fields) in zip(axes, panels, strict=True):
        for name, label in fields:
            ax.plot(t, trace[name], lw=1.2, label=label)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(**LEGEND)
    axes[-1].set_xlabel('t [s]')
    return fig, axes


def position_errors_figure(trace: Mapping[str, np.ndarray], title: str = '') -> Figure:
    """Position errors e_x, e_y against time (Fig. 7)."""
    panels = [('position error [m]', [('ex', '$e_x$'), ('ey', '$e_y$')])]
    return _series_figure(trace, panels, title)[0]


def angle_errors_figure(trace: Mapping[str, np.ndarray], title: str = '') -> Figure:
    """Auxiliary and orientation errors e_a, e_theta against time (Fig. 8)."""
    panels = [('angle error [rad]', [('e_a', '$e_a$'), ('e_theta', r'$e_\theta$')])]
    return _series_figure(trace, panels, title)[0]


def controls_figure(trace: Mapping[str, np.ndarray], omega_max: Optional[float] = None,
                    title: str = '') -> Figure:
    """u1, u2 and the wheel speeds before and after scaling (Fig. 9, eq. 37-39)."""
    panels = [('$u_1$ [rad/s]', [('u1', '$u_1$ angular')]),
              ('$u_2$ [m/s]', [('u2', '$u_2$ longitudinal')]),
              ('wheel speed [rad/s]', [('omega_R_cmd', r'$\omega_R$ command'),
                                       ('omega_L_cmd', r'$\omega_L$ command')])]
    fig, axes = _series_figure(trace, panels, title)
    ax, t = axes[-1], _relative_time(trace)
    for name, colour in (('R', 'tab:blue'), ('L', 'tab:orange')):
        if f'omega_{name}' in trace:
            ax.plot(t, trace[f'omega_{name}'], lw=0.8, alpha=0.35, color=colour,
                    label=rf'$\omega_{name}$ before scaling')
    if omega_max is not None:
        for sign in (1.0, -1.0):
            ax.axhline(sign * omega_max, color='tab:red', ls='--', lw=0.9,
                       label=r'$\pm\omega_{w\,max}$' if sign > 0 else None)
    ax.legend(**LEGEND)
    return fig


def _gamma_flag(trace: Mapping[str, np.ndarray], obstacles: Any) -> np.ndarray:
    """Return the logged in-Gamma flag, or the recomputed one if the trace has none."""
    if 'in_gamma' in trace:
        return np.asarray(trace['in_gamma'], dtype=float) > 0.5
    return gamma_mask(trace['x'], trace['y'], obstacles)


def avoidance_figure(trace: Mapping[str, np.ndarray], obstacles: Any = None,
                     title: str = '') -> Figure:
    """||w|| with the Gamma intervals shaded and the paper's flag on a twin axis (Fig. 10).

    As in the paper the flag is 0 while the robot is in Gamma and 1 otherwise.
    """
    fig, axes = _series_figure(trace, [('$\\|w\\|$ [m]', [('w_norm', '$\\|w\\|$')])], title)
    ax, t = axes[0], _relative_time(trace)
    in_gamma = _gamma_flag(trace, obstacles)
    for k, (t0, t1) in enumerate(metrics.intervals(t, in_gamma)):
        ax.axvspan(t0, t1, color='tab:orange', alpha=0.15,
                   label=r'in $\Gamma$' if k == 0 else None)
    twin = ax.twinx()
    twin.step(t, 1.0 - in_gamma, where='post', ls='--', color='k', lw=1.0,
              label=r'flag (0: in $\Gamma$)')
    twin.set_ylim(-0.1, 1.1)
    twin.set_yticks([0, 1])
    twin.set_ylabel(r'outside $\Gamma$ flag')
    ax.get_legend().remove()
    handles = ax.get_legend_handles_labels()
    twin_handles = twin.get_legend_handles_labels()
    twin.legend(handles[0] + twin_handles[0], handles[1] + twin_handles[1],
                **dict(LEGEND, bbox_to_anchor=(1.12, 1.0)))
    return fig


def _save(fig: Figure, out_dir: Path, name: str) -> Path:
    path = out_dir / name
    fig.savefig(path, dpi=DPI)
    return path


def make_figures(trace: Mapping[str, np.ndarray], obstacles: Any, out_dir: Any,
                 omega_max: Optional[float] = None, title: str = '') -> List[Path]:
    """Write xy, position_errors, angle_errors, controls and avoidance PNGs."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures: Dict[str, Figure] = {
        'xy.png': xy_figure(trace, obstacles, title),
        'position_errors.png': position_errors_figure(trace, title),
        'angle_errors.png': angle_errors_figure(trace, title),
        'controls.png': controls_figure(trace, omega_max, title),
        'avoidance.png': avoidance_figure(trace, obstacles, title),
    }
    return [_save(fig, out, name) for name, fig in figures.items()]


def compare_xy_figure(traces: Mapping[str, Mapping[str, np.ndarray]], obstacles: Any,
                      title: str = '') -> Figure:
    """Real paths of several runs overlaid on the obstacles."""
    fig = _new_figure(1, title, (7.0, 6.0))
    ax = fig.add_subplot()
    for label, trace in traces.items():
        line = ax.plot(trace['x'], trace['y'], lw=1.2, label=label)[0]
        ax.plot(np.asarray(trace['x'])[:1], np.asarray(trace['y'])[:1], 'o',
                color=line.get_color())
    _xy_axes(ax, obstacles)
    ax.legend(**LEGEND)
    return fig


def compare_error_figure(traces: Mapping[str, Mapping[str, np.ndarray]],
                         title: str = '') -> Figure:
    """||e|| against time for several runs."""
    fig = _new_figure(1, title)
    ax = fig.add_subplot()
    for label, trace in traces.items():
        ax.plot(_relative_time(trace), np.hypot(trace['ex'], trace['ey']), lw=1.2,
                label=label)
    ax.set_xlabel('t [s]')
    ax.set_ylabel(r'$\|e\|$ [m]')
    ax.grid(True, alpha=0.3)
    ax.legend(**LEGEND)
    return fig


def compare_figures(traces: Mapping[str, Mapping[str, np.ndarray]], obstacles: Any,
                    out_dir: Any, title: str = '') -> List[Path]:
    """Write compare_xy.png and compare_error.png for the labelled runs."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [_save(compare_xy_figure(traces, obstacles, title), out, 'compare_xy.png'),
            _save(compare_error_figure(traces, title), out, 'compare_error.png')]
