"""Say what is wrong, once: per-reason throttling, no-pose warning, refused is not stale."""

from __future__ import annotations

from typing import List

from controller_rig import lissajous_path, OBSTACLE, Rig
from geometry_msgs.msg import PoseStamped
from log_rig import Logger, RUNNING, stop
import numpy as np
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.conversion.messages import obstacles_msg, pose_msg
from vfo_avoid_ros.nodes.controller import ControllerNode
from vfo_avoid_ros.nodes.log_throttle import reason_of, ReasonThrottle, ThrottledLog
from vfo_avoid_ros.nodes.pose_watch import no_pose_text
from vfo_avoid_ros.nodes.stop_log import StopLog


class FakeClock:
    """A clock the test moves by hand [s]."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


# -- the helper, on a fake clock ------------------------------------------------------------
def test_each_reason_has_its_own_period_and_the_next_line_counts_the_held():
    clock = FakeClock()
    throttle = ReasonThrottle(5.0, clock)
    assert throttle.admit('frame') == 0
    assert throttle.admit('nan') == 0            # another reason: its own period
    clock.t += 1.0
    assert throttle.admit('frame') is None
    assert throttle.admit('frame') is None
    clock.t += 3.9
    assert throttle.admit('frame') is None       # 4.9 s after its line
    clock.t += 0.1
    assert throttle.admit('frame') == 3          # 5 s: through, and 3 were held back
    assert throttle.admit('nan') == 0            # 5 s after its line, none held


def test_a_throttled_log_says_how_many_lines_it_held_back():
    clock, logger = FakeClock(), Logger()
    log = ThrottledLog(logger, ReasonThrottle(5.0, clock))
    for _ in range(5 * 32):                       # 32 per second, for 5 s
        log.error('frame', 'pose refused: frame')
        clock.t += 1 / 32
    log.error('frame', 'pose refused: frame')
    assert logger.lines == [('error', 'pose refused: frame'),
                            ('error', 'pose refused: frame (159 more since the last such line)')]


def test_a_reason_is_its_text_without_the_numbers():
    assert (reason_of('orientation quaternion is not unit (norm 1.2)')
            == reason_of('orientation quaternion is not unit (norm 1.31)'))
    assert reason_of("pose in frame 'odom'") != reason_of("pose in frame 'map'")
    assert reason_of('path pose 3: position contains NaN or inf') == reason_of(
        'path pose 12: position contains NaN or inf')


def test_two_stop_reasons_taking_turns_are_a_line_each_per_period():
    """The issue's 516 lines in 13 s: a refused pose and the stale watchdog alternating."""
    clock, logger = FakeClock(), Logger()
    log = StopLog(logger, ReasonThrottle(5.0, clock))
    for _ in range(13 * 16):                      # 13 s at 32 lines per second
        log.report(stop(StopReason.POSE_REFUSED), 'pose in frame odom')
        log.report(stop(StopReason.STALE_POSE), 'poses arrive but are refused: frame')
        clock.t += 1 / 16
    assert len(logger.lines) == 2 * 3             # each reason at 0 s, 5 s and 10 s
    assert logger.lines[0] == ('warning', 'zero command: pose refused: pose in frame odom')
    assert logger.lines[2][1].endswith('(79 more since the last such line)')


def test_a_reason_after_its_period_is_logged_again_at_once():
    clock, logger = FakeClock(), Logger()
    log = StopLog(logger, ReasonThrottle(5.0, clock))
    log.report(stop(StopReason.NO_POSE))
    log.report(RUNNING)
    clock.t += 6.0
    log.report(stop(StopReason.NO_POSE))
    log.report(RUNNING)
    assert [text for _, text in logger.lines] == ['zero command: no pose yet', 'control running',
                                                  'zero command: no pose yet', 'control running']


def test_the_no_pose_text_names_the_topic_and_the_cause():
    assert 'no publisher' in no_pose_text('/robot/odom', 0, 3.0, None)
    assert '/robot/odom' in no_pose_text('/robot/odom', 0, 3.0, None)
    assert '2 publisher(s)' in no_pose_text('/robot/odom', 2, 3.0, None)
    refused = no_pose_text('/robot/odom', 1, 3.0, 'poses arrive but are refused: x')
    assert refused.endswith('poses arrive but are refused: x')


# -- on the node ---------------------------------------------------------------------------
def _lines(capfd, text: str) -> List[str]:
    return [line for line in capfd.readouterr().err.splitlines() if text in line]


def test_no_pose_within_the_wait_gives_one_warning_with_topic_and_publisher_count(h, capfd):
    node = h.add(ControllerNode, no_pose_warning=0.2)
    h.spin_until(lambda: node.no_pose_warning.said is not None, what='the warning')
    h.spin_for(0.5)
    lines = _lines(capfd, 'no pose on')
    assert len(lines) == 1 and 'WARN' in lines[0]
    assert f'{h.namespace}/pose' in lines[0] and 'it has no publisher' in lines[0]


def test_the_no_pose_warning_counts_the_publishers(h):
    h.publisher(PoseStamped, 'pose')
    node = h.add(ControllerNode, no_pose_warning=3600.0)
    h.spin_until(lambda: node.count_publishers(f'{h.namespace}/pose') == 1, what='discovery')
    node.no_pose_warning.check()
    assert '1 publisher(s)' in node.no_pose_warning.said


def test_the_no_pose_warning_says_why_arriving_poses_are_refused(h):
    rig = Rig(h, no_pose_warning=3600.0, expected_frame='map')
    rig.send(pose_msg(rig.now_ns(), 0.0, 0.0, 0.0, 'odom'))
    rig.node.no_pose_warning.check()
    said = rig.node.no_pose_warning.said
    assert 'poses arrive but are refused' in said and "frame 'odom'" in said


def test_no_warning_once_a_pose_was_taken(h):
    rig = Rig(h, no_pose_warning=3600.0)
    rig.setup(rig.now_ns())
    rig.step(rig.now_ns(), 0.0, 0.0, 0.0)
    rig.node.no_pose_warning.check()
    assert rig.node.no_pose_warning.said is None


def test_a_steady_wrong_frame_is_one_line_not_one_per_pose(h, capfd):
    rig = Rig(h, log_period=3600.0)
    rig.setup(rig.now_ns())
    capfd.readouterr()
    for _ in range(40):
        cmd, _ = rig.send(pose_msg(rig.now_ns(), 0.0, 0.0, 0.0, 'odom'))
        assert cmd == (0.0, 0.0)
    assert rig.node.refused['pose'] == 40
    assert len(_lines(capfd, "'odom'")) == 1


def test_a_refused_pose_is_not_blamed_as_stale(h, capfd):
    rig = Rig(h, log_period=3600.0, control_rate=45.0)
    rig.setup(rig.now_ns())
    rig.step(rig.now_ns(), 0.0, 0.0, 0.0)               # one good pose
    capfd.readouterr()
    stale_before = rig.node.stats.watchdog_steps
    for _ in range(600):                          # refused poses; the watchdog's zeros
        rig.pose_pub.publish(pose_msg(rig.now_ns(), 0.0, 0.0, 0.0, 'odom'))
        h.spin_for(0.05)
        if rig.node.stats.watchdog_steps >= stale_before + 3:
            break
    assert rig.node.stats.watchdog_steps >= stale_before + 3
    err = capfd.readouterr().err
    assert 'stale pose: poses arrive but are refused: pose in frame' in err
    assert 's old' not in err


def test_the_refusal_of_obstacles_in_another_frame_is_logged(h, capfd):
    rig = Rig(h, obstacles_frame='odom')
    rig.ref_pub.publish(lissajous_path(rig.now_ns()))
    h.spin_until(lambda: rig.node.inputs.reference is not None, what='the reference')
    rig.obs_pub.publish(obstacles_msg(np.array(OBSTACLE).reshape(-1, 4)))
    h.spin_until(lambda: rig.node.refused['obstacles'] == 1, what='the refusal')
    assert len(_lines(capfd, 'obstacles refused: obstacles in frame')) == 1
