"""Messages to numpy and back, with the checks a trusted node makes on its inputs.

Python message classes check neither NaN nor array lengths, so every ``*_from_msg``
function validates what it reads and raises ``InvalidMessageError`` with a short reason that
the node logs (throttled) before dropping the message. Times are kept as integer
nanoseconds where precision matters (wall-clock stamps are ~1.7e9 s).
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Mapping, NamedTuple, Optional, Sequence, Tuple

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import (
    Point,
    PoseStamped,
    PoseWithCovarianceStamped,
    Quaternion,
    TwistStamped,
)
from nav_msgs.msg import Odometry, Path
import numpy as np
from std_msgs.msg import ColorRGBA, Float64MultiArray, MultiArrayDimension
from vfo_avoid_ros.config.params import MAX_OBSTACLES
from vfo_avoid_ros.control import angles
from vfo_avoid_ros.control.path_timing import SpeedLimits, time_path
from vfo_avoid_ros.control.reference_types import Reference
from vfo_avoid_ros.control.references import path_samples, SampledReference
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from visualization_msgs.msg import Marker, MarkerArray

#: path samples: stamps [int64 ns], x, y, yaw
Samples = Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]

#: layout labels of the obstacles array: one row [x, y, r, R] or [x, y, r, R, vx, vy] per
#: obstacle (the 'fields' size says which)
OBSTACLE_DIMS = ('obstacles', 'fields')
#: the row widths an obstacles array may have: without and with a velocity
OBSTACLE_WIDTHS = (4, 6)
OBSTACLE_FIELDS = ('x', 'y', 'r', 'R')
#: separator of the field names in the controller_state layout label
LABEL_SEPARATOR = ','
#: fields of ground_truth_state (the emulator's drive-rate truth so far)
TRUTH_FIELDS = ('t', 'min_clearance', 'delta_entries', 'delta_steps', 'drive_steps')
#: a quaternion whose norm is farther from 1 than this is refused
QUATERNION_TOLERANCE = 0.1


class InvalidMessageError(ValueError):
    """An input message that a node refuses; the text says why."""


# -- time -------------------------------------------------------------------------------
def stamp_ns(stamp: Time) -> int:
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def stamp_seconds(stamp: Time) -> float:
    """Return a builtin_interfaces/Time in seconds."""
    return stamp_ns(stamp) * 1e-9


def time_msg(ns: int) -> Time:
    """Integer nanoseconds as a builtin_interfaces/Time (ns >= 0)."""
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def seconds_to_ns(t: float) -> int:
    """Seconds as the nearest integer nanoseconds."""
    return int(round(t * 1e9))


# -- orientation ------------------------------------------------------------------------
def yaw_from_quaternion(q: Quaternion) -> float:
    """Rotation about z of a quaternion (ZYX yaw), in (-pi, pi], whatever its norm."""
    return angles.yaw_from_quaternion(q.w, q.x, q.y, q.z)


def quaternion_from_yaw(yaw: float) -> Quaternion:
    """Return the planar rotation by ``yaw`` about z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


# -- pose -------------------------------------------------------------------------------
def pose_values(pose: Any) -> Tuple[float, float, float, float, float, float, float]:
    """(x, y, z, qx, qy, qz, qw) of a geometry_msgs/Pose: each field read once."""
    p, q = pose.position, pose.orientation
    return p.x, p.y, p.z, q.x, q.y, q.z, q.w


def _pose_problem(px: float, py: float, pz: float, x: float, y: float, z: float,
                  w: float) -> Optional[str]:
    """Why a pose (position, quaternion) cannot be used, or None (on every pose: lean)."""
    isfinite = math.isfinite
    if not (isfinite(px) and isfinite(py) and isfinite(pz)):
        return 'position contains NaN or inf'
    if not (isfinite(x) and isfinite(y) and isfinite(z) and isfinite(w)):
        return 'orientation contains NaN or inf'
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        return f'orientation quaternion is not unit (norm {norm:.3g})'
    return None


def planar_from_values(values: Tuple[float, float, float, float, float, float, float]
                       ) -> Tuple[float, float, float]:
    """(x, y, yaw) of (x, y, z, qx, qy, qz, qw), checked; InvalidMessageError if unusable."""
    reason = _pose_problem(*values)
    if reason:
        raise InvalidMessageError(reason)
    x, y, _z, qx, qy, qz, qw = values
    return float(x), float(y), angles.yaw_from_quaternion(qw, qx, qy, qz)


def _planar(pose: Any) -> Tuple[float, float, float]:
    """(x, y, yaw) of a geometry_msgs/Pose, checked; InvalidMessageError if unusable."""
    return planar_from_values(pose_values(pose))


def pose_from_msg(msg: PoseStamped) -> Tuple[float, float, float, float]:
    """(stamp [s], x, y, yaw) of a PoseStamped; InvalidMessageError if it is unusable."""
    return _planar_pose(msg.pose, msg.header.stamp)


def pose_msg(ns: int, x: float, y: float, theta: float, frame_id: str) -> PoseStamped:
    """Build a planar PoseStamped at time ``ns`` (integer nanoseconds)."""
    msg = PoseStamped()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = frame_id
    msg.pose.position.x = float(x)
    msg.pose.position.y = float(y)
    msg.pose.orientation = quaternion_from_yaw(theta)
    return msg


# -- path -------------------------------------------------------------------------------
def path_msg(stamps_ns: Sequence[int], x: Sequence[float], y: Sequence[float],
             theta: Sequence[float], frame_id: str, header_ns: int = 0) -> Path:
    """Build a time-parameterised nav_msgs/Path: pose k must be reached at stamps_ns[k]."""
    msg = Path()
    msg.header.frame_id = frame_id
    msg.header.stamp = time_msg(header_ns)
    msg.poses = [pose_msg(int(s), xi, yi, ti, frame_id)
                 for s, xi, yi, ti in zip(stamps_ns, x, y, theta, strict=True)]
    return msg


def reference_path_msg(reference: Reference, start_ns: int, horizon: float,
                       resolution: float, frame_id: str) -> Path:
    """Return a reference sampled every ``resolution`` s over ``horizon`` as a Path.

    Its time 0 is ``start_ns``: pose k is to be reached at start_ns + t_k.
    """
    t, x, y, theta = path_samples(reference, horizon, resolution)
    return path_msg([start_ns + seconds_to_ns(ti) for ti in t], x, y, theta, frame_id,
                    header_ns=start_ns)


#: the most poses a reference Path may hold (an hour at 0.01 s is 360,000)
MAX_PATH_POSES = 500_000


class PathArrays(NamedTuple):
    """A Path as arrays: what its poses are checked and sampled from.

    ``values``: one row (x, y, z, qx, qy, qz, qw) per pose; ``stamps``: int64 ns.
    """

    header_ns: int
    frame_id: str
    stamps: np.ndarray
    values: np.ndarray


def path_arrays_of(msg: Path) -> PathArrays:
    """Return the arrays of a Path message (conversion.cdr_counts reads them from bytes)."""
    values = np.array([pose_values(ps.pose) for ps in msg.poses], dtype=float)
    stamps = np.array([stamp_ns(ps.header.stamp) for ps in msg.poses], dtype=np.int64)
    return PathArrays(stamp_ns(msg.header.stamp), msg.header.frame_id, stamps,
                      values.reshape(-1, 7))


def checked_path_poses(path: PathArrays) -> Samples:
    """(stamps [int64 ns], x, y, yaw) of a Path's poses, checked; the stamps as they are."""
    n = len(path.stamps)
    if n < 2:
        raise InvalidMessageError(f'path needs at least 2 poses, got {n}')
    if n > MAX_PATH_POSES:
        raise InvalidMessageError(f'path has {n} poses, more than {MAX_PATH_POSES}: publish '
                                  'a shorter window (the scenario rolls it)')
    values = path.values
    with np.errstate(over='ignore', invalid='ignore'):   # inf and NaN are found below
        x, y, z, w = values[:, 3], values[:, 4], values[:, 5], values[:, 6]
        norm = np.sqrt(x * x + y * y + z * z + w * w)   # as _pose_problem: the same bits
        bad = ~np.all(np.isfinite(values), axis=1) | (np.abs(norm - 1.0) > QUATERNION_TOLERANCE)
    if np.any(bad):   # the first unusable pose, worded as _pose_problem words it
        k = int(np.argmax(bad))
        raise InvalidMessageError(f'path pose {k}: {_pose_problem(*values[k].tolist())}')
    yaw = angles.yaw_from_quaternions(w, x, y, z)
    return path.stamps.copy(), values[:, 0].copy(), values[:, 1].copy(), yaw


def path_poses(msg: Path) -> Samples:
    """(stamps [int64 ns], x, y, yaw) of a Path's poses, checked; the stamps as they are."""
    return checked_path_poses(path_arrays_of(msg))


def increasing(samples: Samples) -> Samples:
    """Return path samples whose stamps increase strictly; InvalidMessageError if not."""
    steps = np.diff(samples[0])
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        raise InvalidMessageError(f'path stamps must increase strictly (pose {k} is not after '
                                  f'pose {k - 1})')
    return samples


def path_from_msg(msg: Path) -> Samples:
    """(stamps [int64 ns], x, y, yaw) of a timed Path; InvalidMessageError if it is unusable."""
    return increasing(path_poses(msg))


def untimed_start_ns(stamps: np.ndarray, header_ns: int, now_ns: Optional[int]) -> int:
    """Return when a Path timed here starts: its first stamp, else its header's, else now.

    A stamp of 0 counts as none; with none and no ``now_ns``, InvalidMessageError.
    """
    for ns in (int(stamps[0]), int(header_ns)):
        if ns > 0:
            return ns
    if now_ns is None:
        raise InvalidMessageError('an untimed path with zero stamps needs header.stamp set '
                                  'to the time it starts')
    return int(now_ns)


def timed_samples(poses: Samples, limits: SpeedLimits, start_ns: int) -> Samples:
    """Time a Path's poses here (control.path_timing) from ``start_ns``: samples as stamped.

    InvalidMessageError for a path that cannot be timed (one point, a cusp).
    """
    _, x, y, yaw = poses
    try:
        timed = time_path(x, y, yaw, limits)
    except ValueError as err:
        raise InvalidMessageError(f'untimed path: {err}') from None
    stamps = int(start_ns) + np.round(timed.t * 1e9).astype(np.int64)
    return stamps, timed.x, timed.y, timed.theta


def reference_from_samples(samples: Tuple[np.ndarray, ...]) -> Tuple[SampledReference, float]:
    """Return the SampledReference of path samples (stamps [ns], x, y, yaw) and its start [s]."""
    stamps, x, y, theta = samples
    rel = (stamps - stamps[0]).astype(float) * 1e-9
    try:
        reference = SampledReference(rel, x, y, theta)
    except ValueError as err:
        raise InvalidMessageError(str(err)) from err
    return reference, int(stamps[0]) * 1e-9


def reference_from_msg(msg: Path) -> Tuple[SampledReference, float]:
    """Return the SampledReference of a Path and its start time (first stamp) [s]."""
    return reference_from_samples(path_from_msg(msg))


# -- obstacles --------------------------------------------------------------------------
def _array_data(msg: Float64MultiArray) -> np.ndarray:
    data = np.asarray(msg.data, dtype=float)
    offset = int(msg.layout.data_offset)
    if offset:
        if offset > data.size:
            raise InvalidMessageError(f'data_offset {offset} beyond {data.size} values')
        data = data[offset:]
    return data


def check_obstacles(table: np.ndarray) -> Optional[str]:
    """Why an (M, 4) or (M, 6) obstacle table is unusable, or None."""
    if len(table) > MAX_OBSTACLES:
        return f'{len(table)} obstacles, more than the {MAX_OBSTACLES} a scene may hold'
    if not np.all(np.isfinite(table)):
        return 'obstacles contain NaN or inf'
    bad = np.flatnonzero(table[:, 2] <= 0.0)
    if bad.size:
        return f'obstacle {bad[0]}: radius r = {table[bad[0], 2]:g} must be > 0'
    bad = np.flatnonzero(table[:, 3] <= table[:, 2])
    if bad.size:
        i = bad[0]
        return f'obstacle {i}: APF radius R = {table[i, 3]:g} must be > r = {table[i, 2]:g}'
    return None


def obstacle_rows_from_msg(msg: Float64MultiArray) -> np.ndarray:
    """Read the rows of an obstacles array (InvalidMessageError: unusable).

    (M, 4) rows [x, y, r, R], or (M, 6) rows [x, y, r, R, vx, vy] when the layout's
    'fields' dimension says 6. Without a layout the rows have 4 values.
    """
    data = _array_data(msg)
    dims = msg.layout.dim
    fields = dims[1].size if len(dims) == 2 else 4
    if fields not in OBSTACLE_WIDTHS:
        raise InvalidMessageError(f'obstacles fields must be 4 [x, y, r, R] or 6 [x, y, r, R, '
                                  f'vx, vy], got {fields}')
    if data.size % fields:
        raise InvalidMessageError(f'obstacles need {fields} values each, got {data.size}')
    if dims and (len(dims) != 2 or dims[0].size * fields != data.size):
        shape = [(d.label, d.size) for d in dims]
        raise InvalidMessageError(f'obstacles layout {shape} does not describe M x {fields} '
                                  f'rows of {data.size} values')
    table = data.reshape(-1, fields)
    reason = check_obstacles(table)
    if reason:
        raise InvalidMessageError(reason)
    return table


def obstacles_from_msg(msg: Float64MultiArray) -> np.ndarray:
    """Read the (M, 4) table [x, y, r, R] of an obstacles array: positions as received."""
    return obstacle_rows_from_msg(msg)[:, :4]


def obstacles_msg(table: np.ndarray) -> Float64MultiArray:
    """Build an obstacles array with the layout dims 'obstacles' x 'fields'.

    Rows [x, y, r, R] ('fields' 4) or [x, y, r, R, vx, vy] ('fields' 6).
    """
    table = np.asarray(table, dtype=float)
    n = table.shape[1] if table.ndim == 2 and table.shape[1] in OBSTACLE_WIDTHS else 4
    table = table.reshape(-1, n)
    msg = Float64MultiArray()
    m = table.shape[0]
    msg.layout.dim = [MultiArrayDimension(label=OBSTACLE_DIMS[0], size=m, stride=n * m),
                      MultiArrayDimension(label=OBSTACLE_DIMS[1], size=n, stride=n)]
    msg.data = table.ravel().tolist()
    return msg


# -- wheel commands and controller state ------------------------------------------------
def wheels_msg(omega_r: float, omega_l: float,
               into: Optional[Float64MultiArray] = None) -> Float64MultiArray:
    """wheel_velocities: [omega_R, omega_L] in rad/s.

    ``into``: a message this function built before, refilled instead of a new one built
    (rclpy serializes a message as it publishes it, so one can carry every command).
    """
    msg = into
    if msg is None:
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(label='wheels', size=2, stride=2)]
    msg.data = [float(omega_r), float(omega_l)]
    return msg


def wheels_from_msg(msg: Float64MultiArray) -> Tuple[float, float]:
    """(omega_R, omega_L) of a wheel_velocities array; InvalidMessageError if unusable."""
    data = _array_data(msg)
    if data.size != 2:
        raise InvalidMessageError(f'wheel_velocities needs 2 values [omega_R, omega_L], '
                                  f'got {data.size}')
    if not np.all(np.isfinite(data)):
        raise InvalidMessageError('wheel_velocities contain NaN or inf')
    return float(data[0]), float(data[1])


def labelled_msg(fields: Sequence[str], row: Sequence[float],
                 into: Optional[Float64MultiArray] = None) -> Float64MultiArray:
    """Return a labelled row: one value per field, the layout label lists the names.

    ``into``: a message this function built before for the same fields, refilled (see
    wheels_msg).
    """
    n = len(fields)
    if len(row) != n:
        raise ValueError(f'row needs {n} values, got {len(row)}')
    msg = into
    if msg is None:
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(label=LABEL_SEPARATOR.join(fields), size=n,
                                              stride=n)]
    msg.data = [float(v) for v in row]
    return msg


def labels_of(msg: Float64MultiArray, default: Sequence[str]) -> Tuple[str, ...]:
    """Return the field names of a labelled row (``default`` if unlabelled)."""
    if msg.layout.dim and msg.layout.dim[0].label:
        return tuple(msg.layout.dim[0].label.split(LABEL_SEPARATOR))
    return tuple(default)


def labelled_from_msg(msg: Float64MultiArray, fields: Sequence[str]) -> Tuple[float, ...]:
    """Return a labelled row in ``fields`` order, whatever order its labels give (NaN: absent)."""
    labels = labels_of(msg, fields)
    data = _array_data(msg)
    if len(labels) != data.size:
        raise InvalidMessageError(f'{data.size} values for {len(labels)} labels')
    index = {name: i for i, name in enumerate(labels)}
    return tuple(float(data[index[name]]) if name in index else math.nan for name in fields)


def state_msg(row: Sequence[float],
              into: Optional[Float64MultiArray] = None) -> Float64MultiArray:
    """Return controller_state: one row of STATE_FIELDS, labelled (``into``: see wheels_msg)."""
    return labelled_msg(STATE_FIELDS, row, into)


def state_labels(msg: Float64MultiArray) -> Tuple[str, ...]:
    """Return the field names of a controller_state message (STATE_FIELDS if unlabelled)."""
    return labels_of(msg, STATE_FIELDS)


def state_from_msg(msg: Float64MultiArray) -> Tuple[float, ...]:
    """Return a controller_state row in STATE_FIELDS order, whatever order the labels give."""
    return labelled_from_msg(msg, STATE_FIELDS)


def truth_state_msg(t_ns: int, summary: Mapping[str, Any]) -> Float64MultiArray:
    """Return ground_truth_state: the drive-rate truth so far (``TruthSummary.as_dict``)."""
    clearance = summary.get('min_clearance_m')
    return labelled_msg(TRUTH_FIELDS, (
        t_ns * 1e-9, math.inf if clearance is None else clearance,
        summary.get('delta_entries', 0), summary.get('delta_steps', 0),
        summary.get('drive_steps', 0)))


def truth_state_from_msg(msg: Float64MultiArray) -> Dict[str, Any]:
    """Return the drive-rate truth of a ground_truth_state message, as_dict-shaped."""
    t, clearance, entries, steps, drive_steps = labelled_from_msg(msg, TRUTH_FIELDS)
    return {'t': t, 'min_clearance_m': clearance if math.isfinite(clearance) else None,
            'delta_entries': int(entries), 'delta_steps': int(steps),
            'drive_steps': int(drive_steps)}


# -- odometry and velocity commands -----------------------------------------------------
def odometry_msg(ns: int, x: float, y: float, theta: float, v: float, w: float,
                 frame_id: str, child_frame_id: str) -> Odometry:
    """Build a planar nav_msgs/Odometry: pose in ``frame_id``, twist in ``child_frame_id``."""
    msg = Odometry()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position.x = float(x)
    msg.pose.pose.position.y = float(y)
    msg.pose.pose.orientation = quaternion_from_yaw(theta)
    msg.twist.twist.linear.x = float(v)
    msg.twist.twist.angular.z = float(w)
    return msg


def _planar_pose(pose: Any, stamp: Time) -> Tuple[float, float, float, float]:
    """(stamp [s], x, y, yaw) of a geometry_msgs/Pose, checked."""
    return (stamp_seconds(stamp), *_planar(pose))


def pose_from_odometry(msg: Odometry) -> Tuple[float, float, float, float]:
    """(stamp [s], x, y, yaw) of a nav_msgs/Odometry; InvalidMessageError if unusable."""
    return _planar_pose(msg.pose.pose, msg.header.stamp)


def pose_from_covariance_msg(
        msg: PoseWithCovarianceStamped) -> Tuple[float, float, float, float]:
    """(stamp [s], x, y, yaw) of a PoseWithCovarianceStamped; InvalidMessageError if unusable."""
    return _planar_pose(msg.pose.pose, msg.header.stamp)


def twist_msg(ns: int, v: float, w: float, frame_id: str) -> TwistStamped:
    """Build a TwistStamped (v along x, w about z), as diff_drive_controller takes it."""
    msg = TwistStamped()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = frame_id
    msg.twist.linear.x = float(v)
    msg.twist.angular.z = float(w)
    return msg


def twist_from_msg(msg: TwistStamped) -> Tuple[int, float, float]:
    """(stamp [ns], v, w) of a TwistStamped; InvalidMessageError if not finite or not planar."""
    lin, ang = msg.twist.linear, msg.twist.angular
    values = (lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    if not all(math.isfinite(v) for v in values):
        raise InvalidMessageError('cmd_vel contains NaN or inf')
    return stamp_ns(msg.header.stamp), float(lin.x), float(ang.z)


# -- diagnostics ------------------------------------------------------------------------
#: DiagnosticStatus levels by name
DIAGNOSTIC_LEVELS = {'ok': DiagnosticStatus.OK, 'warn': DiagnosticStatus.WARN,
                     'error': DiagnosticStatus.ERROR, 'stale': DiagnosticStatus.STALE}


def diagnostic_status(name: str, hardware_id: str, level: str, message: str,
                      values: Mapping[str, Any]) -> DiagnosticStatus:
    """Build one DiagnosticStatus; ``level`` is ok, warn, error or stale."""
    status = DiagnosticStatus(name=name, hardware_id=hardware_id, message=message)
    status.level = DIAGNOSTIC_LEVELS[level]
    status.values = [KeyValue(key=str(k), value=_diagnostic_value(v)) for k, v in values.items()]
    return status


def _diagnostic_value(value: Any) -> str:
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)


def diagnostic_array(ns: int, statuses: Sequence[DiagnosticStatus]) -> DiagnosticArray:
    """Build the DiagnosticArray of /diagnostics at time ``ns``."""
    msg = DiagnosticArray(status=list(statuses))
    msg.header.stamp = time_msg(ns)
    return msg


# -- markers ----------------------------------------------------------------------------
#: display radii are grouped to this resolution: one SPHERE_LIST marker per group [m]
MARKER_RADIUS_STEP = 1e-4


#: the markers' layers: the table column drawn, the namespace, the colour (r, g, b, a)
#: and the disks' height [m]: the collision disks r, then the translucent APF disks R
MARKER_LAYERS = ((2, 'obstacle_r', (0.85, 0.1, 0.1, 1.0), 0.05),
                 (3, 'obstacle_R', (1.0, 0.55, 0.0, 0.25), 0.002))


class DiskGroup(NamedTuple):
    """One SPHERE_LIST marker: the obstacles of one layer whose radii round alike."""

    ns: str
    index: int            # the marker's id within its namespace
    centres: np.ndarray   # (K, 2) [x, y]
    radius: float
    color: Tuple[float, float, float, float]
    height: float


def disk_groups(table: np.ndarray) -> List[DiskGroup]:
    """Group the rows [x, y, r, R] per layer and radius (to MARKER_RADIUS_STEP), in order."""
    rows = np.asarray(table, dtype=float).reshape(-1, 4)
    groups = []
    for column, ns, color, height in MARKER_LAYERS:
        radii = np.round(rows[:, column] / MARKER_RADIUS_STEP).astype(np.int64)
        for i, key in enumerate(np.unique(radii).tolist()):
            groups.append(DiskGroup(ns, i, rows[radii == key, :2], key * MARKER_RADIUS_STEP,
                                    color, height))
    return groups


def _disks(group: DiskGroup, frame_id: str) -> Marker:
    """Make one SPHERE_LIST of flat disks of one radius: cheap for 10,000 obstacles."""
    m = Marker()
    m.header.frame_id = frame_id  # stamp 0: shown with the latest transform
    m.ns, m.id = group.ns, group.index
    m.type, m.action = Marker.SPHERE_LIST, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = 2.0 * float(group.radius)
    m.scale.z = group.height
    m.color = ColorRGBA(r=group.color[0], g=group.color[1], b=group.color[2],
                        a=group.color[3])
    z = 0.5 * group.height
    m.points = [Point(x=float(x), y=float(y), z=z) for x, y in group.centres.tolist()]
    return m


def obstacle_markers(table: np.ndarray, frame_id: str) -> MarkerArray:
    """Build a DELETEALL, then the collision disks r and the (translucent) APF disks R.

    Obstacles of equal radii (to MARKER_RADIUS_STEP) share one SPHERE_LIST marker, so the
    message stays small and fast to build however many obstacles there are
    (conversion.marker_cdr writes the same message serialized, straight from the arrays).
    """
    clear = Marker()
    clear.header.frame_id = frame_id
    clear.action = Marker.DELETEALL
    return MarkerArray(markers=[clear] + [_disks(g, frame_id) for g in disk_groups(table)])
