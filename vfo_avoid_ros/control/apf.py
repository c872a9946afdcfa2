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
from typing import NamedTuple, Optional

import numpy as np
from scipy.spatial import cKDTree
from vfo_avoid_ros.control.zones import in_d, in_delta


@dataclass(frozen=True)
class Obstacles:
    """M circular obstacles: centres p_oi, collision radii r_i and APF radii R_i."""

    x: np.ndarray
    y: np.ndarray
    r: np.ndarray
    R: np.ndarray
    R2: np.ndarray = field(init=False, repr=False)  # R_i^2, for the screening pass
    #: k-d tree of the centres, built on first use (pickled with the obstacles)
    _tree: Optional[cKDTree] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        with np.errstate(over='ignore'):  # an absurd R squares to inf: still correct
            object.__setattr__(self, 'R2', self.R * self.R)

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
        """Return a k-d tree of the centres p_oi (built once per obstacle list)."""
        if self._tree is None:
            object.__setattr__(self, '_tree', cKDTree(np.column_stack([self.x, self.y])))
        return self._tree

    def distances(self, x: float, y: float) -> np.ndarray:
        """l_i = ||p - p_oi|| for every obstacle."""
        return np.hypot(x - self.x, y - self.y)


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
    """w of eq. (10), its Jacobian dw/dp (the sum of the Hessians of V_i) and the zones."""

    wx: float
    wy: float
    hxx: float
    hxy: float
    hyy: float
    in_gamma: bool
    in_delta: bool
    active: np.ndarray  # indices of the obstacles whose Gamma_i holds p
    potential: float    # sum of V_i at p


ZERO_TERMS = ApfTerms(0.0, 0.0, 0.0, 0.0, 0.0, False, False, np.zeros(0, dtype=np.intp), 0.0)


def apf_terms(x: float, y: float, obstacles: Obstacles) -> ApfTerms:
    """Evaluate w = sum_i grad V_i (eq. 10) and its Jacobian at p = (x, y).

    Vectorised over the M obstacles: one screening pass finds those with l_i < R_i, and
    only those few (under A3 at most one) are evaluated, as floats. grad V_i = V_i'(l) n_i with
    n_i = (p - p_oi) / l_i, and Hess V_i = V_i'' n n^T + V_i' / l (I - n n^T).
    Inside Delta (l_i <= r_i) the APF is undefined: ``in_delta`` is set and w is NaN.
    """
    if len(obstacles) == 0:
        return ZERO_TERMS
    dx = x - obstacles.x
    dy = y - obstacles.y
    l2 = dx * dx + dy * dy
    near = np.flatnonzero(in_d(l2, obstacles.R2))  # l^2 < R^2
    if near.size == 0:
        return ZERO_TERMS
    # Under A3 at most one zone holds p: evaluate the few near obstacles as floats.
    wx = wy = hxx = hxy = hyy = potential = 0.0
    active = []
    for i in near.tolist():
        ex, ey = float(dx[i]), float(dy[i])
        dist = math.sqrt(ex * ex + ey * ey)
        r, R = float(obstacles.r[i]), float(obstacles.R[i])
        if not in_d(dist, R):  # l^2 < R^2, but sqrt rounded up to R: the outer rim, V = 0
            continue
        # in Delta, or on its rim to double precision
        if in_delta(dist, r) or (dist - r) / (dist - R) == 0.0:
            nan = float('nan')
            return ApfTerms(nan, nan, nan, nan, nan, False, True, near, float('inf'))
        active.append(i)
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
    if not active:
        return ZERO_TERMS
    return ApfTerms(wx, wy, hxx, hxy, hyy, True, False, np.array(active, dtype=np.intp),
                    potential)
