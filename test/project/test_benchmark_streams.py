"""The ROS benchmark's stream statistics tell a late listener from a late controller."""

from benchmarks.ros.streams import Command, stream_stats

PERIOD = 1.0 / 45.0


def test_a_listener_kept_off_the_cpu_shows_a_gap_that_the_controller_did_not_make():
    """Commands published every period, received in a burst after a 0.3 s pause."""
    sources = [int(k * PERIOD * 1e9) for k in range(40)]
    arrivals = [k * PERIOD for k in range(20)]
    burst_at = arrivals[-1] + 0.3
    arrivals += [burst_at + 0.001 * k for k in range(20)]
    commands = [Command(a, s, (1.0, 1.0), None) for a, s in zip(arrivals, sources)]
    stats = stream_stats(commands, 0.0, arrivals[-1], PERIOD)
    assert abs(stats['largest_gap_ms'] - 300.0) < 1e-6 + 1e-3 * 300
    assert abs(stats['largest_gap_at_controller_ms'] - PERIOD * 1e3) < 1e-3
    assert stats['fresh_commands'] == 40


def test_a_controller_that_stops_publishing_shows_the_gap_at_both_ends():
    sources = [int(k * PERIOD * 1e9) for k in range(10)]
    sources += [sources[-1] + int(0.2e9) + int(k * PERIOD * 1e9) for k in range(10)]
    commands = [Command(s * 1e-9 + 0.002, s, (0.5, 0.5), None) for s in sources]
    stats = stream_stats(commands, 0.0, commands[-1].arrival, PERIOD)
    assert abs(stats['largest_gap_at_controller_ms'] - 200.0) < 1e-3
    assert abs(stats['largest_gap_ms'] - 200.0) < 1e-3
