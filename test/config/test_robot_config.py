"""config/robot.yaml and the base of the robot campaigns agree on the law's options.

The robot campaigns (config/campaigns/robot_*.yaml) measure robot.yaml's options on the
diff-drive plant through config/robot_scenes.yaml: the two must set the same law.
"""

from __future__ import annotations

from pathlib import Path

from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.config.params_file import load_experiment, node_values
import yaml

ROOT = Path(__file__).resolve().parents[2]
#: the law's options beyond the paper and the values they take
OPTIONS = ('saddle_preempt', 'rest_hold', 'goal_tolerance_xy', 'goal_tolerance_yaw',
           'goal_release', 'zone_hysteresis', 'pose_filter', 'delay_compensation',
           'goal_settle_time', 'bounded_e_a', 'pose_filter_delay', 'pose_filter_noise_xy',
           'sampled_theta_a_rate', 'sampled_apf_limit', 'advance_out_of_d', 'freeze_mode',
           'wheel_radius', 'wheel_base', 'omega_wheel_max', 'k1', 'kp')


def _robot_yaml() -> ControllerParams:
    doc = yaml.safe_load((ROOT / 'config' / 'robot.yaml').read_text())
    return node_values(doc, 'vfo_controller')[0]


def test_robot_yaml_turns_on_the_measured_options():
    p = _robot_yaml()
    assert p.saddle_preempt and p.rest_hold


def test_the_campaign_base_runs_robot_yamls_law():
    robot = _robot_yaml()
    scenes = load_experiment(ROOT / 'config' / 'robot_scenes.yaml').controller
    for name in OPTIONS:
        assert getattr(scenes, name) == getattr(robot, name), name
    assert scenes.robot_radius == 0.0   # the scenes' r and R are the centre's


def test_the_paper_defaults_keep_the_options_off():
    p = ControllerParams()
    assert not p.saddle_preempt and not p.rest_hold
