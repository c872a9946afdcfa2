"""Persistent excitation (u_2d != 0, Definition 1) over the time span a reference is used.

``check_speed`` samples |p_d'| over a finite horizon through the reference's public
velocity protocol (``reference_types.VelocityReference``: ``velocities`` and
``speed_step``), refuses (ValueError naming the time and the speed) a reference that stops
or has a cusp there, and returns a ``SceneIssue`` warning where the speed dips low
against its peak. ``scan_speed`` is the scan itself, on any bulk velocity function (a
Lissajous without a common period runs it when it is built); ``SampledVelocities`` gives
any Reference that protocol through its samples.
"""

from __future__ import annotations

import math
from typing import Callable, Iterator, List, NamedTuple, Optional, Tuple

import numpy as np
from vfo_avoid_ros.control.reference_types import Reference, ReferenceSample, VelocityReference
from vfo_avoid_ros.control.scene import SceneIssue

#: below this speed [m/s] the velocity gives no direction
TINY_SPEED = 1e-9
#: a speed dip below this fraction of the peak speed over the horizon is warned about
LOW_SPEED_FRACTION = 0.1
#: sampled local minima below this fraction of the peak are refined to the true minimum
_REFINE_FRACTION = 0.25
#: golden-section steps of the refinement: the bracket shrinks to float resolution
_REFINE_STEPS = 80
#: a cusp: the velocity reverses within this many sample steps around a refined minimum
_CUSP_STEP = 1e-6
#: speed samples evaluated at once (bounds the memory of long horizons)
_CHUNK = 1 << 18
#: a check needing more speed samples than this is refused (it would take too long)
_MAX_SPEED_SAMPLES = 20_000_000

#: p_d' at many times, shape (N, 2)
Velocity = Callable[[np.ndarray], np.ndarray]


class _SpeedScan(NamedTuple):
    """|p_d'| over a span: its sampled peak and its refined dips (local minima) below it.

    ``dip_times`` and ``dip_speeds`` hold the refined local minima whose sampled speed is
    below ``_REFINE_FRACTION`` of the peak, in time order.
    """

    peak: float
    dip_times: np.ndarray
    dip_speeds: np.ndarray


def _speeds2(velocity: Velocity, t: np.ndarray) -> np.ndarray:
    v = velocity(t)
    return v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1]


def _chunks(velocity: Velocity, lo: float, hi: float,
            n: int) -> Iterator[Tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
    """Yield (first index, k, t, |p'|^2) of the samples k = 0..n of [lo, hi], a chunk at a time.

    Each chunk also carries the sample just before and just after it (when they exist),
    so that local minima can be told at the chunk edges.
    """
    for i0 in range(0, n + 1, _CHUNK):
        k = np.arange(max(i0 - 1, 0), min(i0 + _CHUNK + 1, n + 1))
        t = np.minimum(lo + (hi - lo) * (k / n), hi)
        yield i0, k, t, _speeds2(velocity, t)


def _golden(velocity: Velocity, a: np.ndarray, b: np.ndarray) -> Tuple[np.ndarray, ...]:
    """Return the times and squared speeds of the minima of |p'|^2 in the brackets [a, b]."""
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = _speeds2(velocity, c), _speeds2(velocity, d)
    for _ in range(_REFINE_STEPS):
        left = fc < fd  # the minimum is in [a, d], else in [c, b]
        a, b = np.where(left, a, c), np.where(left, d, b)
        kept, f_kept = np.where(left, c, d), np.where(left, fc, fd)
        new = np.where(left, b - g * (b - a), a + g * (b - a))
        f_new = _speeds2(velocity, new)
        c, fc = np.where(left, new, kept), np.where(left, f_new, f_kept)
        d, fd = np.where(left, kept, new), np.where(left, f_kept, f_new)
    return np.where(fc < fd, c, d), np.minimum(fc, fd)


def _refuse(what: str, t: float, speed: float, turn: float = 0.0) -> ValueError:
    why = (f'the velocity turns round within {turn:.2g} s there: a cusp' if turn else
           f'below {TINY_SPEED:g} m/s: the reference stops there')
    return ValueError(f'{what}the reference speed |u_2d| falls to {speed:.3g} m/s at '
                      f't = {t:.3f} s ({why}); persistent excitation (Definition 1) needs '
                      'u_2d != 0')


def scan_speed(velocity: Velocity, lo: float, hi: float, step: float,
               what: str = '') -> _SpeedScan:
    """Sample |p'| over [lo, hi] every ``step`` at most and refine its low dips.

    Raise ValueError (prefixed by ``what``) naming the time and the speed where it falls
    below TINY_SPEED, or where the velocity reverses within a millionth of a step around
    a dip (a cusp, the speed passing through 0 between floats).
    """
    n = max(1, math.ceil((hi - lo) / step - 1e-9))
    if n > _MAX_SPEED_SAMPLES:
        raise ValueError(f'{what}checking the speed over [{lo:g}, {hi:g}] s every {step:.3g} s '
                         f'needs {n} samples (> {_MAX_SPEED_SAMPLES}): shorten the horizon')
    h = (hi - lo) / n
    peak2 = 0.0
    for _, _, t, s2 in _chunks(velocity, lo, hi, n):
        if s2.min() < TINY_SPEED * TINY_SPEED:
            i = int(np.argmax(s2 < TINY_SPEED * TINY_SPEED))
            raise _refuse(what, float(t[i]), math.sqrt(s2[i]))
        peak2 = max(peak2, float(s2.max()))
    level2 = _REFINE_FRACTION * _REFINE_FRACTION * peak2
    times: List[np.ndarray] = []
    speeds: List[np.ndarray] = []
    for i0, k, t, s2 in _chunks(velocity, lo, hi, n):
        inf = np.array([np.inf])
        left = np.concatenate([inf, s2[:-1]])
        right = np.concatenate([s2[1:], inf])
        # strict on the left so that a flat stretch counts once
        dip = (k >= i0) & (k < i0 + _CHUNK) & (s2 < left) & (s2 <= right) & (s2 < level2)
        j = np.flatnonzero(dip)
        if j.size == 0:
            continue
        a = t[np.maximum(j - 1, 0)]
        b = t[np.minimum(j + 1, len(t) - 1)]
        tm, f = _golden(velocity, a, b)
        better = s2[j] < f
        tm, f = np.where(better, t[j], tm), np.where(better, s2[j], f)
        times.append(tm)
        speeds.append(np.sqrt(f))
    dip_times = np.concatenate(times) if times else np.zeros(0)
    dip_speeds = np.concatenate(speeds) if speeds else np.zeros(0)
    for tm, vm in zip(dip_times.tolist(), dip_speeds.tolist(), strict=True):
        if vm < TINY_SPEED:
            raise _refuse(what, tm, vm)
        eps = max(_CUSP_STEP * h, 16.0 * np.finfo(float).eps * max(1.0, abs(tm)))
        if lo <= tm - eps and tm + eps <= hi:
            va, vb = velocity(np.array([tm - eps, tm + eps]))
            if float(np.dot(va, vb)) < 0.0:
                raise _refuse(what, tm, vm, 2.0 * eps)
    return _SpeedScan(math.sqrt(peak2), dip_times, dip_speeds)


class SampledVelocities:
    """Any Reference as a VelocityReference: its velocities through ``sample``, one by one.

    For a reference that gives no bulk velocities; ``step`` is its speed sampling step.
    """

    def __init__(self, reference: Reference, step: float = 0.01) -> None:
        self.reference = reference
        self.duration = reference.duration
        self.step = step

    def sample(self, t: float) -> ReferenceSample:
        """q_d, p_d', p_d'' and sigma_d at time t (the reference's own)."""
        return self.reference.sample(t)

    def positions(self, t: np.ndarray) -> np.ndarray:
        """p_d at many times, shape (N, 2) (the reference's own)."""
        return self.reference.positions(t)

    def velocities(self, t: np.ndarray) -> np.ndarray:
        """Return p_d' of the moving reference at many times, shape (N, 2)."""
        last = np.nextafter(self.duration, -math.inf)  # sample(duration) is at rest
        rows = [self.reference.sample(float(ti)) for ti in np.minimum(t, last)]
        return np.array([(r.dx, r.dy) for r in rows], dtype=float).reshape(-1, 2)

    def speed_step(self) -> float:
        """Return the speed sampling step given."""
        return self.step


def _listed_times(times: np.ndarray, limit: int = 5) -> str:
    """List times as '3.20, 9.81 s' or '3.20, 9.81 s, ... (12 in all)', never flooded."""
    items = ', '.join(f'{t:.2f}' for t in times[:limit].tolist()) + ' s'
    return items + (f', ... ({len(times)} in all)' if len(times) > limit else '')


def as_velocity_reference(reference: Reference) -> VelocityReference:
    """Return ``reference`` if it gives bulk velocities, else it in ``SampledVelocities``."""
    if isinstance(reference, VelocityReference):
        return reference
    return SampledVelocities(reference)


def check_speed(reference: Reference, horizon: float, start: float = 0.0,
                resolution: Optional[float] = None) -> List[SceneIssue]:
    """Check persistent excitation (u_2d != 0, Definition 1) over [start, start + horizon].

    Only the moving part counts: before t = 0 and from ``duration`` on a reference rests
    by design. |p_d'| is sampled every ``resolution`` seconds at most (default: the
    reference's ``speed_step``: 1 / SAMPLES_PER_PERIOD of the period of the faster axis
    of a Lissajous, a quarter of the shortest piece of a SampledReference; 0.01 s for a
    Reference that is no VelocityReference, read through ``SampledVelocities``) and every
    low sampled dip is refined to its true minimum, so a zero between samples is found.

    Raise ValueError naming the time and the speed where the speed falls below
    TINY_SPEED or the velocity reverses (a cusp): such a reference cannot be tracked.
    Return a 'low-speed' warning (a SceneIssue; none when the speed stays above
    LOW_SPEED_FRACTION of its peak over the window) listing where it dips below that.
    """
    if not float(horizon) > 0.0:
        raise ValueError(f'horizon must be > 0, got {horizon!r}')
    if not math.isfinite(start):
        raise ValueError(f'start must be finite, got {start!r}')
    if resolution is not None and not (resolution > 0.0 and math.isfinite(resolution)):
        raise ValueError(f'resolution must be finite and > 0, got {resolution!r}')
    lo, hi = max(0.0, float(start)), min(reference.duration, float(start) + horizon)
    if not math.isfinite(hi):
        raise ValueError('check_speed needs a finite horizon for an endless reference')
    if not hi > lo:
        return []
    moving = as_velocity_reference(reference)
    if resolution is None:
        resolution = moving.speed_step()
    scan = scan_speed(moving.velocities, lo, hi, resolution)
    low = scan.dip_speeds < LOW_SPEED_FRACTION * scan.peak
    if not np.any(low):
        return []
    times, speeds = scan.dip_times[low], scan.dip_speeds[low]
    i = int(np.argmin(speeds))
    return [SceneIssue(
        'warning', 'low-speed',
        f'the reference speed |u_2d| dips below {100.0 * LOW_SPEED_FRACTION:g} % of its peak '
        f'{scan.peak:.3g} m/s over [{lo:.2f}, {hi:.2f}] s at t = {_listed_times(times)};'
        f' lowest {speeds[i]:.3g} m/s ({100.0 * speeds[i] / scan.peak:.2g} % of the peak) '
        f'at t = {times[i]:.2f} s: persistent excitation (Definition 1) is weak there, theta_d '
        'turns fast and tracking may lag')]
