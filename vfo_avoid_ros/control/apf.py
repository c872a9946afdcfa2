"""Artificial potential functions around circular obstacles (paper eq. 2-5 and 10).

Eq. (4) is garbled in the OCR text of the paper. Its own statements fix the form: B = 1 at
l = r, B -> 0 as l -> R (so that V = B / (1 - B) of eq. 5 tends to +inf at the boundary of
the collision area Delta, and is 0 from R on), and V is smooth over the whole range
l in <r, inf) (Fig. 2). The exponential

    B(l) = exp((l - r) / (l - R))      for r <= l < R,    B(l) = 0 for l >= R,

satisfies all three: the exponent is 0 at l = r and tends to -inf as l -> R-, where B and
every derivative of B vanish (the classic smooth bump), so V joins V = 0 smoothly at l = R.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import NamedTuple, Optional, Tuple

import numpy as np
from scipy.spatial import cKDTree
from vfo_avoid_ros.control.records import record
from vfo_avoid_ros.control.zones import in_d, in_delta

#: Verlet skin of the screening [m]: one vectorised pass keeps the obstacles with
#: l_i < R_i + SCREEN_SKIN at the point where it ran, and while p stays within half the
#: skin of that point the others cannot hold p in their D
SCREEN_SKIN = 0.2
#: ``refresh`` remakes the short list once p has moved this share of its reach (squared:
#: half the reach)
REFRESH_SHARE = 0.25
#: lists up to this long are searched by one vectorised pass over every obstacle; longer
#: ones ask the k-d tree of the centres which obstacles are near first
TREE_MIN = 256
#: coordinates and radii [m] up to which the k-d tree is asked (beyond, the full pass)
TREE_RANGE = 1e6
#: widening of a k-d tree ball [m]: the tree's rounding never leaves out an obstacle
#: that the exact test keeps (its error is ~1e-16 of the distance, under TREE_RANGE)
BALL_SLACK = 1e-6
#: the obstacles whose R_i is above this quantile are tested apart from the tree's ball,
#: so that one large zone among thousands of small ones does not widen every ball
WIDE_QUANTILE = 0.9


class Candidate(NamedTuple):
    """An obstacle of the screening's short list, as floats."""

    index: int
    x: float
    y: float
    r: float
    R: float
    R2: float


class _Screen(NamedTuple):
    """The short list made at (x0, y0): valid while ||p - p0||^2 < reach2."""

    x0: float
    y0: float
    reach2: float
    candidates: Tuple[Candidate, ...]

    def holds(self, x: float, y: float, share: float = 1.0) -> bool:
        """Tell whether p lies within ``share`` of the squared reach of where it was made."""
        dx, dy = x - self.x0, y - self.y0
        return dx * dx + dy * dy < share * self.reach2


@dataclass(frozen=True)
class Obstacles:
    """M circular obstacles: centres p_oi, collision radii r_i and APF radii R_i."""

    x: np.ndarray
    y: np.ndarray
    r: np.ndarray
    R: np.ndarray
    R2: np.ndarray = field(init=False, repr=False)  # R_i^2, for the screening pass
    #: the k-d tree's ball: radius R_ball (the 90th percentile of R_i) and the obstacles
    #: with R_i > R_ball, always tested; R_ball None: the tree is not asked (``around``)
    R_ball: Optional[float] = field(default=None, init=False, repr=False, compare=False)
    _wide: Optional[np.ndarray] = field(default=None, init=False, repr=False,
                                        compare=False)
    #: k-d tree of the centres, built on first use (pickled with the obstacles)
    _tree: Optional[cKDTree] = field(default=None, init=False, repr=False, compare=False)
    #: the screening's short list, remade when p leaves its reach
    _screen: Optional[_Screen] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        with np.errstate(over='ignore'):  # an absurd R squares to inf: still correct
            object.__setattr__(self, 'R2', self.R * self.R)
        if len(self) >= TREE_MIN and max(float(np.max(np.abs(self.x))),
                                         float(np.max(np.abs(self.y))),
                                         float(np.max(self.R))) < TREE_RANGE:
            R_ball = float(np.quantile(self.R, WIDE_QUANTILE))
            object.__setattr__(self, 'R_ball', R_ball)
            object.__setattr__(self, '_wide', np.flatnonzero(self.R > R_ball))

    @classmethod
    def from_array(cls, rows: np.ndarray) -> 'Obstacles':
        """Build from an (M, 4) array of rows [x, y, r, R]; validates finiteness and r < R."""
        table = np.asarray(rows, dtype=float).reshape(-1, 4)
        if not np.all(np.isfinite(table)):
            raise ValueError('obstacle values must be finite')
        if np.any(table[:, 2] <= 0.0):
            raise ValueError('obstacle radius r must be > 0')
        if np.any(table[:, 3] <= table[:, 2]):
            raise ValueError('obstacle APF radius R must be > r')
        return cls(*(np.ascontiguousarray(table[:, k]) for k in range(4)))

    @classmethod
    def empty(cls) -> 'Obstacles':
        return cls.from_array(np.zeros((0, 4)))

    def __len__(self) -> int:
        return int(self.x.shape[0])

    def as_array(self) -> np.ndarray:
        """Return the (M, 4) [x, y, r, R] table."""
        return np.column_stack([self.x, self.y, self.r, self.R])

    def centre_tree(self) -> cKDTree:
        """Return a k-d tree of the centres p_oi (built once per obstacle list).

        Split at the sliding midpoint, nodes not shrunk to their points: half the build
        time of the default median splits (1.4 against 2.6 ms for 10,000 centres), its
        queries as fast; the searches' answers do not depend on the splits.
        """
        if self._tree is None:
            object.__setattr__(self, '_tree', cKDTree(np.column_stack([self.x, self.y]),
                                                      balanced_tree=False,
                                                      compact_nodes=False))
        return self._tree

    def prepare_search(self) -> None:
        """Build the k-d tree now if ``around`` asks it (off the control path)."""
        if self.R_ball is not None:
            self.centre_tree()

    def around(self, x: float, y: float, extra: float) -> Optional[np.ndarray]:
        """Return the indices (ascending) of every obstacle that may have l_i < R_i + extra.

        A superset: the centres within R_ball + extra (the k-d tree) and the few wide
        obstacles (R_i > R_ball). None when every obstacle must be tested: a short list,
        or values beyond TREE_RANGE (huge or not finite), where the tree's rounding is
        not bounded. The caller's exact test on the answer decides, so its result is the
        one of a test of every obstacle.
        """
        inside_range = abs(x) < TREE_RANGE and abs(y) < TREE_RANGE and 0.0 <= extra < TREE_RANGE
        if self.R_ball is None or not inside_range:
            return None
        found = self.centre_tree().query_ball_point((x, y), self.R_ball + extra + BALL_SLACK)
        return np.union1d(np.asarray(found, dtype=np.intp), self._wide)

    def near(self, x: float, y: float) -> Tuple[Candidate, ...]:
        """Return the obstacles whose D holds p = (x, y) (l_i^2 < R_i^2), ascending index.

        The screening pass of eq. (10), at every control step: it must stay cheap with
        10,000 obstacles, and also with one once the caches have gone cold between two
        poses (each numpy call then costs ~10 us). So it tests a short list (a Verlet
        list, remade by one vectorised pass whenever p has moved half of SCREEN_SKIN from
        where it was made) as floats, with the same arithmetic as a test of every
        obstacle: the same answer. The short list is replaced as a whole, never edited.
        """
        return tuple(c for c in self.short_list(x, y) if in_d(squared_distance(x, y, c), c.R2))

    def short_list(self, x: float, y: float) -> Tuple[Candidate, ...]:
        """Return the screening's short list valid at p: every obstacle whose D may hold p.

        A superset of ``near`` (ascending index), remade here when p has left its reach;
        its members with in_d(squared_distance, R2) are the answer of ``near``.
        """
        screen = self._screen
        if screen is None or not screen.holds(x, y):
            screen = self._rescreen(x, y)
        return screen.candidates

    def refresh(self, x: float, y: float) -> None:
        """Remake the short list at p once p has moved half its reach from where it was made.

        Called between two steps (after a command is out): the next steps then find
        their list valid, and the vectorised pass stays off the control path. The
        answers of ``near`` do not depend on where its list was made.
        """
        screen = self._screen
        if screen is None or not screen.holds(x, y, REFRESH_SHARE):
            self._rescreen(x, y)

    def _rescreen(self, x: float, y: float) -> _Screen:
        index = self.around(x, y, SCREEN_SKIN)
        cx, cy, R = self.columns(index)
        dx, dy = x - cx, y - cy
        with np.errstate(over='ignore', invalid='ignore'):
            reach = R + SCREEN_SKIN
            keep = np.flatnonzero(dx * dx + dy * dy < reach * reach)
        if index is not None:
            keep = index[keep]
        columns = (a[keep].tolist() for a in (self.x, self.y, self.r, self.R, self.R2))
        reach2 = (0.5 * SCREEN_SKIN) ** 2 if len(self) else math.inf   # none: holds anywhere
        screen = _Screen(float(x), float(y), reach2,
                         tuple(map(Candidate, keep.tolist(), *columns)))
        object.__setattr__(self, '_screen', screen)
        return screen

    def distances(self, x: float, y: float) -> np.ndarray:
        """l_i = ||p - p_oi|| for every obstacle."""
        return np.hypot(x - self.x, y - self.y)

    def in_any_d(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Tell whether some l_i < R_i + margin: p inside some D_i widened by ``margin``.

        The answer of testing every obstacle (``in_d`` of l_i), asking only those the
        k-d tree finds near p when the list is long.
        """
        cx, cy, R = self.columns(self.around(x, y, margin))
        return bool(in_d(np.hypot(x - cx, y - cy), R, margin).any())

    def columns(self, index: Optional[np.ndarray]) -> Tuple[np.ndarray, np.ndarray,
                                                            np.ndarray]:
        """Return x, y, R of the obstacles at ``index`` (an ``around`` answer; None: all)."""
        if index is None:
            return self.x, self.y, self.R
        return self.x[index], self.y[index], self.R[index]


def squared_distance(x: float, y: float, c: Candidate) -> float:
    """l_i^2 = ||p - p_oi||^2 to a screened obstacle, as the screening computes it."""
    dx, dy = x - c.x, y - c.y
    return dx * dx + dy * dy


def barrier(dist: np.ndarray, r: np.ndarray, R: np.ndarray) -> np.ndarray:
    """B(l) of eq. (4), l = dist, for r <= l; 0 for l >= R (NaN below r: B is not defined)."""
    dist = np.asarray(dist, dtype=float)
    with np.errstate(divide='ignore', invalid='ignore'):
        z = (dist - r) / (dist - R)
        b = np.where(dist < R, np.exp(np.where(dist < R, z, -np.inf)), 0.0)
    return np.where(dist < r, np.nan, b)


def potential_derivatives(dist, r, R, exp=np.exp, expm1=np.expm1):
    """V(l) = B / (1 - B) of eq. (5) and its first two derivatives in l = dist, for r < l < R.

    With z = (l - r) / (l - R): z' = -(R - r) / (l - R)^2, z'' = 2 (R - r) / (l - R)^3,
    B' = B z', V' = B' / (1 - B)^2 and
    V'' = B (z'^2 + z'') / (1 - B)^2 + 2 B^2 z'^2 / (1 - B)^3.
    1 - B is computed as -expm1(z) to keep V accurate next to l = r. Works on arrays
    (the default numpy functions) and on floats (pass math.exp and math.expm1).
    """
    d = dist - R
    z = (dist - r) / d
    dz = -(R - r) / (d * d)
    ddz = -2.0 * dz / d
    B = exp(z)
    inv = -1.0 / expm1(z)
    V = B * inv
    dV = B * dz * inv * inv
    ddV = B * (dz * dz + ddz) * inv * inv + 2.0 * B * B * dz * dz * inv * inv * inv
    return V, dV, ddV


class ApfTerms(NamedTuple):
    """w of eq. (10), its Jacobian dw/dp (the sum of the Hessians of V_i) and the zones.

    ``wtx``, ``wty``: the partial time derivative dw/dt at fixed p when the centres move
    (``control.moving``): -sum_i Hess V_i v_oi; 0 for static zones.
    """

    wx: float
    wy: float
    hxx: float
    hxy: float
    hyy: float
    in_gamma: bool
    in_delta: bool
    active: Tuple[Candidate, ...]  # the obstacles whose Gamma_i holds p
    potential: float    # sum of V_i at p
    wtx: float = 0.0
    wty: float = 0.0


ZERO_TERMS = ApfTerms(0.0, 0.0, 0.0, 0.0, 0.0, False, False, (), 0.0)


def apf_terms(x: float, y: float, obstacles: Obstacles,
              velocity: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> ApfTerms:
    """Evaluate w = sum_i grad V_i (eq. 10) and its Jacobian at p = (x, y).

    The screening (the test of Obstacles.near, on its short list) finds those with
    l_i < R_i, and only those few (under A3 at most one) are evaluated, as floats.
    grad V_i = V_i'(l) n_i with n_i = (p - p_oi) / l_i, and
    Hess V_i = V_i'' n n^T + V_i' / l (I - n n^T).
    Inside Delta (l_i <= r_i) the APF is undefined: ``in_delta`` is set and w is NaN.
    ``velocity`` (vx, vy per obstacle, None: static) adds dw/dt = -sum_i Hess V_i v_oi
    (docs/moving_obstacles.md).
    """
    x, y = float(x), float(y)
    # Under A3 at most one zone holds p: evaluate the few near obstacles as floats.
    wx = wy = hxx = hxy = hyy = potential = wtx = wty = 0.0
    active: Tuple[Candidate, ...] = ()   # () + (c,) is (c,) itself: no list, no copy
    for c in obstacles.short_list(x, y):
        i, ox, oy, r, R, R2 = c
        ex, ey = x - ox, y - oy
        l2 = ex * ex + ey * ey
        if not in_d(l2, R2):   # the screening's test (Obstacles.near): l^2 < R^2
            continue
        dist = math.sqrt(l2)
        if not in_d(dist, R):  # l^2 < R^2, but sqrt rounded up to R: the outer rim, V = 0
            continue
        # in Delta, or on its rim to double precision
        if in_delta(dist, r) or (dist - r) / (dist - R) == 0.0:
            nan = float('nan')
            return ApfTerms(nan, nan, nan, nan, nan, False, True, obstacles.near(x, y),
                            float('inf'))
        active += (c,)
        V, dV, ddV = potential_derivatives(dist, r, R, math.exp, math.expm1)
        nx, ny = ex / dist, ey / dist
        tangential = dV / dist
        radial = ddV - tangential
        wx += dV * nx
        wy += dV * ny
        hxx += radial * nx * nx + tangential
        hxy += radial * nx * ny
        hyy += radial * ny * ny + tangential
        potential += V
        if velocity is not None:   # dw_i/dt = -Hess V_i v_oi
            vx, vy = float(velocity[0][i]), float(velocity[1][i])
            along = radial * (nx * vx + ny * vy)
            wtx -= along * nx + tangential * vx
            wty -= along * ny + tangential * vy
    if not active:
        return ZERO_TERMS
    return record(ApfTerms, (wx, wy, hxx, hxy, hyy, True, False, active, potential,
                             wtx, wty))
