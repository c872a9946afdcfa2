"""Names of the per-step quantities behind the paper's figures 6-30.

The controller emits one row of these every control step. The offline simulator
returns them as arrays, the controller node publishes them as the labelled
``controller_state`` Float64MultiArray, and the analysis reads them back from bags.
"""

from __future__ import annotations

from typing import Dict, Mapping, Sequence

import numpy as np

#: Order of the values in one controller state row (and in controller_state.data).
STATE_FIELDS: tuple = (
    't',            # time of the control step [s]
    'x', 'y', 'theta',           # measured pose (the frame as received)
    'xd', 'yd', 'thetad',        # q_d as used (frozen or perturbed), eq. (6-7); with delay
                                 # compensation q_d at the time the command acts
    'ex', 'ey',                  # e = p_d - p, eq. (7), as the law used it: with delay
                                 # compensation the error of the predicted pose at the time
                                 # the command acts (metrics use xd_*, yd_* and the true
                                 # or measured pose instead)
    'e_theta',                   # wrapped theta_d - theta, eq. (6)
    'e_a',                       # theta_a - theta
    'theta_a',                   # continuous auxiliary orientation, eq. (11)
    'dtheta_a',                  # exact d(theta_a)/dt
    'u1', 'u2',                  # eq. (12)
    'omega_R', 'omega_L',        # wheel speeds before scaling, eq. (37)
    's',                         # scaling factor, eq. (39)
    'omega_R_cmd', 'omega_L_cmd',  # scaled wheel speeds, eq. (38)
    'wx', 'wy', 'w_norm',        # APF term w, eq. (10)
    'in_gamma',                  # 1 while p is in Gamma, as the freezing saw it: with
                                 # zone_hysteresis the latched test (control.zones)
    'in_delta',                  # 1 if p is inside Delta (a collision)
    'frozen',                    # 1 while the reference is held (A2)
    'saddle',                    # 1 while the saddle-point perturbation acts
    'stopped',                   # 1 when the command was forced to zero
    'xd_nominal', 'yd_nominal',  # p_d(t): the nominal reference at the measurement time t
    'xd_held', 'yd_held',        # the reference as scheduled (A2: held while frozen) at t,
                                 # without the saddle shift
    'x_law', 'y_law', 'theta_law',  # the pose the law was evaluated at: the measured pose,
                                    # with pose_filter its estimate, and with delay
                                    # compensation the pose predicted from it
)

FIELD_INDEX: Dict[str, int] = {name: i for i, name in enumerate(STATE_FIELDS)}


def rows_to_trace(rows: Sequence[Sequence[float]]) -> Dict[str, np.ndarray]:
    """Turn a list of state rows into one array per field."""
    table = np.asarray(rows, dtype=float).reshape(-1, len(STATE_FIELDS))
    return {name: table[:, i].copy() for i, name in enumerate(STATE_FIELDS)}


def trace_to_table(trace: Mapping[str, np.ndarray]) -> np.ndarray:
    """Stack a trace back into an (N, len(STATE_FIELDS)) table."""
    return np.column_stack([np.asarray(trace[name], dtype=float) for name in STATE_FIELDS])
