"""Parameter sets of the controller, the MTV3 drive model and the scenario.

One schema serves three users: the offline simulator (``vfo_avoid simulate``), the
ROS nodes (which declare one ROS parameter per field, with the description and the
range given here) and the YAML experiment files. Every field carries its unit in the
description. Values the paper does not give are marked ``[chosen]`` with the reason.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional, Sequence, Tuple, Type, TypeVar

INF = float('inf')

FREEZE_MODES = ('none', 'jump', 'resume')
TRAJECTORY_TYPES = ('lissajous', 'circle', 'figure_eight', 'line')


def param(default: Any, description: str, low: Optional[float] = None,
          high: Optional[float] = None, choices: Optional[Sequence[str]] = None,
          length: Optional[int] = None, read_only: bool = False) -> Any:
    """Declare a dataclass field with the metadata a ROS parameter descriptor needs."""
    meta = {'description': description, 'low': low, 'high': high,
            'choices': tuple(choices) if choices else None, 'length': length,
            'read_only': read_only}
    if isinstance(default, (list, tuple)):
        frozen = tuple(default)
        return field(default_factory=lambda: frozen, metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class ControllerParams:
    """Gains and limits of the VFO+APF controller (paper Sec. 3 and eq. 37-39)."""

    k1: float = param(2.0, 'orientation gain k1 of eq. (8) [1/s]', 1e-6, 1e3)
    kp: float = param(1.0, 'position gain kp of eq. (8) [1/s]', 1e-6, 1e3)
    wheel_radius: float = param(
        0.026, 'wheel radius r_w of eq. (37) [m]; [chosen] MTV3 value not in the paper',
        1e-4, 10.0)
    wheel_base: float = param(
        0.066, 'distance b between the wheels, eq. (37) [m]; [chosen] not in the paper',
        1e-4, 10.0)
    omega_wheel_max: float = param(
        10.0, 'wheel speed limit omega_wmax of eq. (39) [rad/s]', 1e-3, 1e4)
    control_rate: float = param(45.0, 'control loop rate [Hz] (paper: 45 Hz vision rate)',
                                1.0, 1000.0)
    freeze_mode: str = param(
        'jump', 'reference freezing in Gamma (assumption A2): none, jump (the paper) or '
        'resume (the reference clock pauses)', choices=FREEZE_MODES)
    pose_timeout: float = param(0.5, 'pose older than this stops the robot [s]', 1e-3, 60.0)
    goal_tolerance: float = param(
        0.005, 'at the end of a finite reference the robot stops within this distance [m]',
        1e-5, 1.0)
    h_epsilon: float = param(
        1e-9, 'below this ||h*|| theta_a keeps its previous value, Remark 4.2 [m/s]',
        0.0, 1.0)
    saddle_escape: bool = param(True, 'detect the saddle point of Remark 4.1 and perturb '
                                'the reference to leave it')
    saddle_speed: float = param(
        0.01, 'saddle detection: robot in Gamma with ||h*|| below this [m/s]', 0.0, 10.0)
    saddle_time: float = param(
        0.5, 'saddle detection: condition held for this long [s]', 0.0, 60.0)
    saddle_offset: float = param(
        0.05, 'saddle escape: sideways shift of the held reference [m]', 0.0, 10.0)
    advance_out_of_d: bool = param(
        True, 'deadlock-free freezing: a held reference inside a zone D, or within 5 cm of '
        'one, moves forward to the first trajectory point 5 cm outside every D (beyond the '
        'paper; no effect while the reference keeps 5 cm outside every D)')
    sampled_apf_limit: bool = param(
        False, 'beyond the paper: in Gamma, scale u2 so that the one-sample gain '
        'T kp (1 + n^T H n) of the position loop along the heading stays <= 1 (H: APF '
        'Hessian), removing the chattering that the APF stiffness causes at 45 Hz')
    sampled_theta_a_rate: bool = param(
        False, 'beyond the paper: in Gamma, feed forward the mean rate of theta_a over the '
        'coming control period (theta_a at the pose the command will reach) instead of its '
        'instantaneous derivative, while the robot is aligned (see max_theta_a_step)')
    max_theta_a_step: float = param(
        0.5, 'sampled theta_a rate: used only while |e_a| and the change of theta_a over one '
        'period both stay below this; otherwise the exact derivative is kept [rad]',
        0.0, 3.2)
    delay_compensation: bool = param(
        False, 'predict the pose at the time the command acts (beyond the paper)')
    expected_delay: float = param(
        0.022, 'transport delay assumed by the delay compensation [s]', 0.0, 1.0)


@dataclass(frozen=True)
class DriveParams:
    """The MTV3 drive level emulated by the simulator and the drive emulator node.

    The paper states the 512 Hz PI loops, the 22 ms delay bound and the 1 % frame loss;
    the motor constants are [chosen] for a small DC gear motor so that a 10 rad/s step
    settles in about 50 ms.
    """

    wheel_radius: float = param(0.026, 'wheel radius [m]; [chosen]', 1e-4, 10.0)
    wheel_base: float = param(0.066, 'distance between the wheels [m]; [chosen]', 1e-4, 10.0)
    drive_rate: float = param(512.0, 'PI wheel loop rate [Hz] (paper: 512 Hz)', 1.0, 1e5)
    motor_gain: float = param(
        8.0, 'DC motor steady-state speed per volt [rad/s/V]; [chosen]', 1e-3, 1e4)
    motor_time_constant: float = param(
        0.03, 'DC motor mechanical time constant [s]; [chosen]', 1e-5, 10.0)
    voltage_max: float = param(
        6.0, 'motor supply voltage limit [V]; [chosen]: 48 rad/s no-load speed', 1e-3, 1e3)
    pi_kp: float = param(
        0.35, 'PI proportional gain [V/(rad/s)]; [chosen]: closed-loop time constant '
        'tau/(K kp) = 11 ms', 0.0, 1e3)
    pi_ki: float = param(
        11.7, 'PI integral gain [V/rad]; [chosen] ki = kp/tau cancels the motor pole: a '
        'first-order loop, overshoot below 0.2 %', 0.0, 1e5)
    transport_delay: float = param(
        0.022, 'command link transport delay [s] (paper: upper bound 22 ms)', 0.0, 10.0)
    delay_jitter: float = param(0.0, 'uniform jitter added to the delay [s]', 0.0, 10.0)
    frame_loss: float = param(
        0.01, 'probability a command frame is lost; the drive keeps its last setpoint '
        '(paper: 99 % delivered)', 0.0, 1.0)
    vision_rate: float = param(45.0, 'pose measurement rate [Hz] (paper: 45 Hz)', 1.0, 1e4)
    pose_noise_xy: float = param(0.0, 'pose noise standard deviation, x and y [m]', 0.0, 1.0)
    pose_noise_theta: float = param(0.0, 'pose noise standard deviation, theta [rad]',
                                    0.0, 3.2)
    pose_latency: float = param(0.0, 'pose measurement latency [s]', 0.0, 10.0)
    pose_drop: float = param(0.0, 'probability a pose frame is dropped', 0.0, 1.0)
    seed: int = param(0, 'random seed of delay jitter, frame loss and pose noise', 0, 2**31)
    initial_pose: Tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), 'initial pose [x m, y m, theta rad]', length=3)


@dataclass(frozen=True)
class ScenarioParams:
    """The reference trajectory and the obstacles (published by the scenario node)."""

    trajectory: str = param('lissajous', 'trajectory type', choices=TRAJECTORY_TYPES)
    center: Tuple[float, float] = param((0.0, 0.0), 'trajectory centre [m]', length=2)
    amplitude: Tuple[float, float] = param(
        (0.6, 0.6), 'Lissajous/figure-eight half widths ax, ay; circle radius = ax [m]',
        length=2)
    frequency: Tuple[float, float] = param(
        (0.2, 0.4), 'Lissajous angular frequencies wx, wy; circle and figure eight use wx '
        '[rad/s]', length=2)
    phase: Tuple[float, float] = param((0.0, 0.0), 'phases phi_x, phi_y [rad]', length=2)
    direction: int = param(1, 'motion along (+1) or against (-1) the orientation, sigma_d',
                           -1, 1)
    line_heading: float = param(0.0, 'line trajectory heading [rad]', -10.0, 10.0)
    line_speed: float = param(0.1, 'line trajectory speed [m/s]', 1e-6, 100.0)
    duration: float = param(
        INF, 'trajectory length in time [s]; inf for periodic ones; finite ones end at '
        'rest', 0.0, INF)
    start_time: float = param(0.0, 'clock time at which the trajectory starts [s]', 0.0, INF)
    path_resolution: float = param(
        0.02, 'time step of the published nav_msgs/Path samples [s]', 1e-4, 10.0)
    path_horizon: float = param(
        60.0, 'time span of a periodic trajectory published as a Path [s]', 0.1, 1e5)
    obstacles: Tuple[float, ...] = param(
        (), 'obstacles, 4 values each: x [m], y [m], r [m], R [m]')


@dataclass(frozen=True)
class Experiment:
    """Everything one experiment file holds (one section per node)."""

    controller: ControllerParams
    drive: DriveParams
    scenario: ScenarioParams
    duration: float = 30.0


T = TypeVar('T')


def from_mapping(cls: Type[T], values: Mapping[str, Any]) -> T:
    """Build ``cls`` from a ROS parameter dict, refusing unknown keys and bad values."""
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(values) - names
    if unknown:
        raise ValueError(f'{cls.__name__}: unknown parameters {sorted(unknown)}')
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name in values:
            kwargs[f.name] = coerce(f, values[f.name])
    obj = cls(**kwargs)
    validate(obj)
    return obj


def coerce(f: dataclasses.Field, value: Any) -> Any:
    """Convert a YAML or ROS parameter value to the field's type."""
    default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f'{f.name}: expected a bool, got {value!r}')
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or int(value) != value:
            raise ValueError(f'{f.name}: expected an integer, got {value!r}')
        return int(value)
    if isinstance(default, float):
        if isinstance(value, str) and value.strip().lower() in ('inf', '.inf'):
            return INF
        return float(value)
    if isinstance(default, tuple):
        return tuple(float(v) for v in value)
    return str(value)


def check_value(f: dataclasses.Field, value: Any) -> Optional[str]:
    """Return why ``value`` is not acceptable for field ``f``, or None when it is."""
    meta = f.metadata
    if meta.get('choices') and value not in meta['choices']:
        return f'{f.name} must be one of {list(meta["choices"])}, got {value!r}'
    if isinstance(value, tuple):
        items = value
        if meta.get('length') is not None and len(items) != meta['length']:
            return f'{f.name} needs {meta["length"]} values, got {len(items)}'
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        items = (value,)
    else:
        return None
    for v in items:
        if v != v or (v in (INF, -INF) and meta.get('high') != INF):
            return f'{f.name} must be finite, got {v!r}'
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        low, high = meta.get('low'), meta.get('high')
        if low is not None and value < low:
            return f'{f.name} must be >= {low}, got {value!r}'
        if high is not None and value > high:
            return f'{f.name} must be <= {high}, got {value!r}'
    return None


def validate(obj: Any) -> None:
    """Raise ValueError naming the first field of ``obj`` whose value is out of range."""
    for f in dataclasses.fields(obj):
        reason = check_value(f, getattr(obj, f.name))
        if reason:
            raise ValueError(reason)
    if isinstance(obj, ScenarioParams) and len(obj.obstacles) % 4:
        raise ValueError('obstacles needs 4 values per obstacle [x, y, r, R]')
    if isinstance(obj, ScenarioParams) and obj.direction == 0:
        raise ValueError('direction must be +1 or -1')


def replace(obj: T, **changes: Any) -> T:
    """dataclasses.replace followed by validation."""
    new = dataclasses.replace(obj, **changes)
    validate(new)
    return new
