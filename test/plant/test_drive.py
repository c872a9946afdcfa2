"""MTV3 drive level of Sec. 5.1: PI wheel loops, radio link, pose, vision sensor."""

import itertools
import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.schema import replace
from vfo_avoid_ros.control.angles import wrap as wrap_angle
from vfo_avoid_ros.control.kinematics import integrate_unicycle
from vfo_avoid_ros.control.wheels import wheels_to_unicycle
from vfo_avoid_ros.plant.drive import (
    CommandLink,
    DcMotorWheel,
    LINK_STREAM,
    Mtv3Drive,
    random_stream,
)
from vfo_avoid_ros.plant.vision import VisionSensor

P = DriveParams()
NO_LOSS = replace(P, frame_loss=0.0)
#: held commands for seconds: the watchdog off
HELD = replace(NO_LOSS, command_timeout=0.0)
TS = 1.0 / P.drive_rate
W_MAX = P.motor_gain * P.voltage_max


def step_response(setpoint, n, wheel=None):
    wheel = wheel or DcMotorWheel(P)
    wheel.setpoint = setpoint
    return wheel, np.array([wheel.step() for _ in range(n)])


def settling_time(trace, target, tol):
    outside = np.nonzero(np.abs(trace - target) > tol * abs(target))[0]
    return (outside[-1] + 1 if outside.size else 0) * TS


# -- wheel -----------------------------------------------------------------------------
@pytest.mark.parametrize('setpoint', [10.0, -10.0, 25.0])
def test_pi_tracks_step_within_one_percent(setpoint):
    _, w = step_response(setpoint, 256)
    assert settling_time(w, setpoint, 0.01) < 0.1
    assert np.max(np.abs(w)) < abs(setpoint) * 1.01   # well damped


def test_ten_rad_s_step_settles_in_about_50_ms():
    _, w = step_response(10.0, 256)
    assert 0.02 < settling_time(w, 10.0, 0.01) <= 0.06


def test_wheel_limit_of_experiment_5_is_reachable():
    _, w = step_response(40.0, 512)
    assert settling_time(w, 40.0, 0.01) < 0.1
    assert w[-1] == pytest.approx(40.0, rel=1e-6)


def test_voltage_limit_bounds_speed():
    wheel = DcMotorWheel(P)
    wheel.setpoint = 200.0
    speeds, volts = [], []
    for _ in range(1024):
        speeds.append(wheel.step())
        volts.append(wheel.voltage)
    assert max(speeds) <= W_MAX
    assert max(np.abs(volts)) <= P.voltage_max
    assert speeds[-1] == pytest.approx(W_MAX, rel=1e-6)


def test_anti_windup_after_long_saturation():
    wheel, _ = step_response(100.0, 2 * 512)     # 2 s saturated
    assert abs(wheel.integral) <= P.voltage_max * 1.001
    _, w = step_response(20.0, 256, wheel)
    assert np.min(w) > 20.0 * 0.98                 # bounded undershoot
    assert settling_time(w, 20.0, 0.01) < 0.1


def test_without_integral_gain_no_windup_state():
    wheel = DcMotorWheel(replace(P, pi_ki=0.0))
    wheel.setpoint = 100.0
    for _ in range(100):
        wheel.step()
    assert wheel.integral == 0.0


def test_run_equals_repeated_steps():
    a, b = DcMotorWheel(P), DcMotorWheel(P)
    a.setpoint = b.setpoint = 17.0
    buf = [0.0] * 50
    a.run(50, buf)
    for _ in range(50):
        b.step()
    assert (a.omega, a.angle, a.integral) == pytest.approx((b.omega, b.angle, b.integral),
                                                           abs=1e-12)
    assert sum(buf) == pytest.approx(a.angle)


def test_motor_integration_is_exact_zoh():
    # open loop check: from rest with V held, omega(t) = K V (1 - exp(-t/tau))
    wheel = DcMotorWheel(P)
    wheel.voltage = 2.0
    d = wheel.coast(0.05)
    kv, tau = P.motor_gain * 2.0, P.motor_time_constant
    assert wheel.omega == pytest.approx(kv * (1 - math.exp(-0.05 / tau)), rel=1e-12)
    assert d == pytest.approx(kv * (0.05 - tau * (1 - math.exp(-0.05 / tau))), rel=1e-12)


# -- link ------------------------------------------------------------------------------
def test_link_delay_exact_without_jitter():
    link = CommandLink(0.022, 0.0, 0.0, random_stream(0, LINK_STREAM))
    assert link.send(1.0, 3.0, 4.0) == 1.0 + 0.022
    assert link.next_delivery_time() == 1.022
    assert link.deliver_until(1.0219) == []
    (frame,) = link.deliver_until(1.022)
    assert (frame.sent, frame.omega_r, frame.omega_l) == (1.0, 3.0, 4.0)
    assert link.next_delivery_time() == math.inf
    assert (link.sent, link.lost, link.delivered) == (1, 0, 1)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.0, 0.05), min_size=2, max_size=40), st.integers(0, 10**6))
def test_link_keeps_order_with_jitter(gaps, seed):
    link = CommandLink(0.01, 0.05, 0.0, random_stream(seed, LINK_STREAM))
    t, sent = 0.0, []
    for i, g in enumerate(gaps):
        t += g
        arrival = link.send(t, float(i), 0.0)
        assert arrival >= t + 0.01
        sent.append(arrival)
    assert sent == sorted(sent)
    frames = link.deliver_until(math.inf)
    assert [f.omega_r for f in frames] == [float(i) for i in range(len(gaps))]
    # a frame is held back only by its predecessor
    for prev, f in itertools.pairwise(frames):
        assert f.arrival <= max(prev.arrival, f.sent + 0.06)


def test_link_jitter_spreads_delays():
    link = CommandLink(0.01, 0.02, 0.0, random_stream(3, LINK_STREAM))
    delays = [link.send(k * 1.0, 0.0, 0.0) - k * 1.0 for k in range(2000)]
    assert min(delays) >= 0.01 and max(delays) <= 0.03
    assert np.mean(delays) == pytest.approx(0.02, abs=0.001)


@pytest.mark.parametrize('loss', [0.01, 0.3])
def test_loss_rate_close_to_parameter(loss):
    n = 20000
    link = CommandLink(0.0, 0.0, loss, random_stream(7, LINK_STREAM))
    for k in range(n):
        link.send(k * 0.01, 1.0, 1.0)
    sigma = math.sqrt(loss * (1 - loss) / n)
    assert abs(link.lost / n - loss) < 5 * sigma
    assert link.pending == n - link.lost


def test_loss_pattern_independent_of_jitter():
    def lost(jitter):
        link = CommandLink(0.0, jitter, 0.2, random_stream(5, LINK_STREAM))
        return [link.send(k * 0.1, 0.0, 0.0) is None for k in range(500)]
    assert lost(0.0) == lost(0.05)


# -- drive -----------------------------------------------------------------------------
def test_total_loss_never_changes_setpoint():
    drive = Mtv3Drive(replace(P, frame_loss=1.0))
    for k in range(45):
        drive.send_command(k / 45.0, 20.0, -20.0)
        drive.advance_to((k + 1) / 45.0)
    assert drive.setpoint == (0.0, 0.0)
    assert drive.wheel_speeds == (0.0, 0.0)
    assert drive.pose == P.initial_pose
    assert drive.link.lost == 45


def test_drive_holds_last_delivered_setpoint_on_loss():
    drive = Mtv3Drive(replace(P, frame_loss=0.5))
    last = (0.0, 0.0)
    for k in range(200):
        t = k / 45.0
        drive.advance_to(t)
        assert drive.setpoint == last
        cmd = (float(k), -float(k))
        if drive.send_command(t, *cmd) is not None:
            last = cmd
        drive.advance_to(t + 0.03)    # past the 22 ms delay
        assert drive.setpoint == last
    assert 60 < drive.link.lost < 140


def test_command_acts_at_first_sample_after_delay():
    drive = Mtv3Drive(NO_LOSS)
    drive.send_command(0.0, 10.0, 10.0)
    first = math.ceil(0.022 / TS) * TS          # 12 Ts = 23.4 ms
    drive.advance_to(first - 1e-6)
    assert drive.setpoint == (0.0, 0.0) and drive.wheel_speeds == (0.0, 0.0)
    drive.advance_to(first + 1e-6)
    assert drive.setpoint == (10.0, 10.0)
    assert drive.voltages[0] > 0.0


def test_constant_command_pose_matches_analytic_arc():
    drive = Mtv3Drive(replace(HELD, initial_pose=(0.3, -0.2, 2.0)))
    w_r, w_l = 12.0, 7.0
    drive.send_command(0.0, w_r, w_l)
    drive.advance_to(2.0)                      # wheels settled to the setpoint
    assert drive.wheel_speeds == pytest.approx((w_r, w_l), abs=1e-9)
    x, y, _ = drive.pose
    start_angles = drive.wheel_positions
    u1, u2 = wheels_to_unicycle(w_r, w_l, P.wheel_radius, P.wheel_base)
    expect = integrate_unicycle(x, y, drive.heading, u1, u2, 1.0)
    drive.advance_to(3.0)
    assert (drive.pose[0], drive.pose[1], drive.heading) == pytest.approx(expect, abs=1e-9)
    moved = np.subtract(drive.wheel_positions, start_angles)
    assert moved == pytest.approx((w_r, w_l), abs=1e-9)
    assert -math.pi < drive.pose[2] <= math.pi


def commands_run(drive, cuts):
    """Commands at 45 Hz, the drive advanced through the times ``cuts``."""
    events = sorted(set([k / 45.0 for k in range(45)] + list(cuts)))
    for t in events:
        drive.advance_to(t)
        k = round(t * 45.0)
        if abs(t - k / 45.0) < 1e-12:
            drive.send_command(t, 30.0 * math.sin(k / 5.0), 20.0 * math.cos(k / 7.0))
    drive.advance_to(1.0)
    return drive


@settings(max_examples=15, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), max_size=30))
def test_advance_in_pieces_equals_one_go(cuts):
    one = commands_run(Mtv3Drive(P), [])
    pieces = commands_run(Mtv3Drive(P), cuts)
    assert pieces.time == one.time
    for attr in ('heading', 'wheel_positions', 'wheel_speeds', 'setpoint'):
        assert getattr(pieces, attr) == pytest.approx(getattr(one, attr), abs=1e-10)
    # x, y use the mean wheel speeds of each (possibly cut) piece of a drive step
    assert pieces.pose[:2] == pytest.approx(one.pose[:2], abs=1e-5)


def test_pose_close_to_finely_subdivided_steps():
    one = commands_run(Mtv3Drive(P), [])
    fine = commands_run(Mtv3Drive(P), list(np.arange(TS / 32, 1.0, TS / 16)))
    assert np.hypot(*np.subtract(one.pose[:2], fine.pose[:2])) < 1e-5   # < 10 um
    assert one.heading == pytest.approx(fine.heading, abs=1e-10)


def test_heading_consistent_with_wheel_angles():
    drive = commands_run(Mtv3Drive(replace(P, initial_pose=(0.0, 0.0, 0.5))), [0.31])
    phi_r, phi_l = drive.wheel_positions
    assert drive.heading - 0.5 == pytest.approx(
        P.wheel_radius * (phi_r - phi_l) / P.wheel_base, abs=1e-10)


def test_advance_to_past_is_noop_and_time_tracks():
    drive = Mtv3Drive(P)
    drive.advance_to(0.5)
    pose = drive.pose
    drive.advance_to(0.2)
    assert drive.time == 0.5 and drive.pose == pose


def test_drive_determinism_and_reset():
    params = replace(P, frame_loss=0.3, delay_jitter=0.01, seed=11)
    a = commands_run(Mtv3Drive(params), [])
    b = commands_run(Mtv3Drive(params), [])
    assert (a.pose, a.link.lost) == (b.pose, b.link.lost)
    b.reset()
    assert b.time == 0.0 and b.pose == params.initial_pose and b.link.pending == 0
    commands_run(b, [])
    assert (a.pose, a.wheel_positions, a.link.lost) == (b.pose, b.wheel_positions,
                                                        b.link.lost)
    other = commands_run(Mtv3Drive(replace(params, seed=12)), [])
    assert other.pose != a.pose


def test_reset_to_pose_and_time():
    drive = Mtv3Drive(P)
    drive.reset((1.0, 2.0, 4.0), t=10.0)
    assert drive.time == 10.0
    assert drive.pose == pytest.approx((1.0, 2.0, 4.0 - 2 * math.pi))
    drive.advance_to(10.0 + 5 * TS)
    assert drive.time == pytest.approx(10.0 + 5 * TS)


# -- vision ----------------------------------------------------------------------------
def true_pose(t):
    return (0.1 * t, -0.2 * t, wrap_angle(0.5 * t))


def run_sensor(sensor, t_end):
    """Offline-simulator loop: poll at every event time."""
    out = []
    while sensor.next_event_time() <= t_end:
        t = sensor.next_event_time()
        assert sensor.due(t)
        out.extend((t, m) for m in sensor.poll(t, true_pose(t)))
    return out


def test_vision_rate_and_exact_pose_without_faults():
    sensor = VisionSensor(P)
    frames = run_sensor(sensor, 10.0)
    stamps = np.array([m.stamp for _, m in frames])
    assert len(frames) == 451
    assert np.diff(stamps) == pytest.approx(1.0 / 45.0, abs=1e-12)
    for t, m in frames:
        assert m.stamp == t
        assert (m.x, m.y, m.theta) == pytest.approx(true_pose(t), abs=1e-12)
    assert sensor.dropped == 0 and sensor.released == sensor.captured == 451


def test_vision_latency():
    sensor = VisionSensor(replace(P, pose_latency=0.05))
    frames = run_sensor(sensor, 2.0)
    assert len(frames) == len([k for k in range(91) if k / 45.0 + 0.05 <= 2.0])
    for t, m in frames:
        assert t == pytest.approx(m.stamp + 0.05)
        assert (m.x, m.y, m.theta) == pytest.approx(true_pose(m.stamp), abs=1e-12)
    assert not sensor.due(sensor.next_event_time() - 0.001)


def test_vision_noise_statistics_and_wrapping():
    params = replace(P, pose_noise_xy=0.002, pose_noise_theta=0.01, seed=4)
    sensor = VisionSensor(params)
    err = []
    for k in range(4000):
        t = k / 45.0
        pose = (1.0, -1.0, math.pi - 0.005)
        for m in sensor.poll(t, pose):
            assert -math.pi < m.theta <= math.pi
            d_theta = (m.theta - pose[2] + math.pi) % (2 * math.pi) - math.pi
            err.append((m.x - 1.0, m.y + 1.0, d_theta))
    err = np.array(err)
    assert len(err) == 4000
    assert np.abs(err.mean(axis=0)).max() < 4 * 0.01 / math.sqrt(4000)
    assert err.std(axis=0) == pytest.approx([0.002, 0.002, 0.01], rel=0.05)


def test_vision_drops():
    sensor = VisionSensor(replace(P, pose_drop=0.2, seed=9))
    n = sum(len(sensor.poll(k / 45.0, (0.0, 0.0, 0.0))) for k in range(10000))
    assert sensor.captured == 10000 and n == sensor.released == 10000 - sensor.dropped
    assert abs(sensor.dropped / 10000 - 0.2) < 5 * math.sqrt(0.2 * 0.8 / 10000)


def test_noise_realisation_independent_of_drops():
    def frames(drop):
        sensor = VisionSensor(replace(P, pose_noise_xy=0.01, pose_drop=drop))
        return {m.stamp: m for k in range(300)
                for m in sensor.poll(k / 45.0, (0.0, 0.0, 0.0))}
    all_frames, some = frames(0.0), frames(0.5)
    assert 0 < len(some) < len(all_frames)
    assert all(all_frames[s] == m for s, m in some.items())


def test_late_poll_captures_once_at_poll_time():
    sensor = VisionSensor(P)
    (m,) = sensor.poll(0.1, true_pose(0.1))     # slots 0, 1/45, ... 4/45 missed
    assert m.stamp == 0.1
    assert sensor.next_capture_time == pytest.approx(5 / 45.0)
    assert sensor.poll(0.105, true_pose(0.105)) == []


def test_vision_determinism_and_stream_separation():
    params = replace(P, pose_noise_xy=0.01, seed=21)
    a = run_sensor(VisionSensor(params), 1.0)
    b = run_sensor(VisionSensor(replace(params, frame_loss=0.9, delay_jitter=0.01)), 1.0)
    c = run_sensor(VisionSensor(replace(params, seed=22)), 1.0)
    assert a == b and a != c
    link_draws = random_stream(21, LINK_STREAM).random(4)
    vision_draws = VisionSensor(params)._rng.random(4)
    assert not np.allclose(link_draws, vision_draws)


def test_watchdog_zeroes_the_setpoints_when_the_link_goes_silent():
    drive = Mtv3Drive(NO_LOSS)
    drive.send_command(0.0, 10.0, -6.0)           # delivered at the 22 ms delay
    arrival = P.transport_delay
    deadline = arrival + P.command_timeout
    drive.advance_to(deadline - 2 * TS)
    assert drive.setpoint == (10.0, -6.0) and drive.watchdog_stops == 0
    drive.advance_to(deadline + 2 * TS)           # the first PI sample after the timeout
    assert drive.setpoint == (0.0, 0.0) and drive.watchdog_stops == 1
    drive.advance_to(deadline + 0.3)              # the PI loops bring the wheels to rest
    assert drive.wheel_speeds == pytest.approx((0.0, 0.0), abs=1e-3)
    drive.advance_to(deadline + 1.0)
    assert drive.watchdog_stops == 1              # zero setpoints are not stopped again


def test_watchdog_keeps_a_fed_drive_running_and_can_be_switched_off():
    fed = Mtv3Drive(NO_LOSS)
    for k in range(60):                            # a command every 0.1 s for 6 s
        fed.advance_to(0.1 * k)
        fed.send_command(0.1 * k, 5.0, 5.0)
    fed.advance_to(6.0)
    assert fed.watchdog_stops == 0 and fed.setpoint == (5.0, 5.0)
    off = Mtv3Drive(HELD)
    off.send_command(0.0, 5.0, 5.0)
    off.advance_to(10.0)
    assert off.setpoint == (5.0, 5.0) and off.watchdog_stops == 0
