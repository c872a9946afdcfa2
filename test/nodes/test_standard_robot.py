"""On a standard ROS 2 robot: odometry in, ros2_control / diff_drive commands out.

Pose sources and the frame check, TwistStamped output, the emulator as a diff-drive robot
(cmd_vel in, odom and ground truth out, the command watchdog), diagnostics, and the proof:
experiment 1 through odometry and TwistStamped gives the clearance and convergence of the
package's own topics.
"""

from __future__ import annotations

import math
from pathlib import Path

from conftest import next_domain_id
from controller_rig import lissajous_path, OBSTACLE
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import Odometry
from nodes_harness import Harness
import numpy as np
import pytest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.experiment import obstacle_table
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.wheels import wheels_to_unicycle
from vfo_avoid_ros.conversion.messages import (
    obstacles_msg,
    odometry_msg,
    pose_msg,
    state_from_msg,
    time_msg,
    twist_msg,
)
from vfo_avoid_ros.evaluation.metrics import compute_metrics
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.controller import ControllerNode
from vfo_avoid_ros.nodes.drive_emulator import EmulatorNode
from vfo_avoid_ros.nodes.graph import run_lockstep

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'experiment1.yaml'
EXPERIMENT = load_experiment(CONFIG)
POSE = (0.68, -0.55, 2.2)
SEC = 10**9


def _controller(h: Harness, **params) -> ControllerNode:
    params.setdefault('pose_timeout', 0.5)
    node = h.add(ControllerNode, **params)
    h.node.create_publisher(Float64MultiArray, 'obstacles', qos.LATCHED).publish(
        obstacles_msg(np.array([OBSTACLE])))
    h.node.create_publisher(type(lissajous_path(0)), 'reference', qos.LATCHED).publish(
        lissajous_path(node.get_clock().now().nanoseconds))
    h.spin_until(lambda: node.ready, what='reference and obstacles')
    return node


@pytest.mark.parametrize('source, topic, make', [
    ('odometry', 'odom',
     lambda ns, frame: odometry_msg(ns, *POSE, 0.0, 0.0, frame, 'base_link')),
    ('pose_with_covariance', 'pose', lambda ns, frame: _with_covariance(ns, frame)),
    ('pose', 'pose', lambda ns, frame: pose_msg(ns, *POSE, frame)),
])
def test_each_pose_source_drives_the_law(h, source, topic, make):
    node = _controller(h, pose_source=source)
    states = h.collect(Float64MultiArray, 'controller_state')
    msg_type = {'odometry': Odometry, 'pose_with_covariance': PoseWithCovarianceStamped,
                'pose': PoseStamped}[source]
    pub = h.publisher(msg_type, topic)
    h.spin_until(lambda: h.matched(pub), what='pose subscription')
    pub.publish(make(node.get_clock().now().nanoseconds, 'map'))
    h.spin_until(lambda: states, what='a step')
    row = state_from_msg(states[-1])
    assert node.refused['pose'] == 0 and node.steps >= 1
    assert row[1] == pytest.approx(POSE[0]) and row[2] == pytest.approx(POSE[1])


def _with_covariance(ns: int, frame: str) -> PoseWithCovarianceStamped:
    plain = pose_msg(ns, *POSE, frame)
    msg = PoseWithCovarianceStamped()
    msg.header = plain.header
    msg.pose.pose = plain.pose
    return msg


@pytest.mark.parametrize('expected', ['', 'mocap'])
def test_a_pose_in_another_frame_is_refused_with_zeros(h, expected):
    node = _controller(h, expected_frame=expected)
    wheels = h.collect(Float64MultiArray, 'wheel_velocities')
    pub = h.publisher(PoseStamped, 'pose')
    h.spin_until(lambda: h.matched(pub), what='pose subscription')
    wrong = 'odom' if expected == '' else 'map'    # '' means: the Path's frame, 'map'
    pub.publish(pose_msg(node.get_clock().now().nanoseconds, *POSE, wrong))
    h.spin_until(lambda: wheels, what='the answer')
    assert tuple(wheels[-1].data) == (0.0, 0.0) and node.refused['pose'] == 1
    right = expected or 'map'
    pub.publish(pose_msg(node.get_clock().now().nanoseconds, *POSE, right))
    h.spin_until(lambda: len(wheels) >= 2, what='the second answer')
    assert tuple(wheels[-1].data) != (0.0, 0.0) and node.refused['pose'] == 1


def test_twist_output_carries_the_scaled_unicycle_controls(h):
    node = _controller(h, command_output='both')
    wheels = h.collect(Float64MultiArray, 'wheel_velocities')
    twists = h.collect(TwistStamped, 'cmd_vel')
    pub = h.publisher(PoseStamped, 'pose')
    h.spin_until(lambda: h.matched(pub), what='pose subscription')
    pub.publish(pose_msg(node.get_clock().now().nanoseconds, *POSE, 'map'))
    h.spin_until(lambda: wheels and twists, what='both commands')
    omega_r, omega_l = wheels[-1].data
    p = node.params.value
    w, v = wheels_to_unicycle(omega_r, omega_l, p.wheel_radius, p.wheel_base)
    twist = twists[-1]
    assert twist.twist.linear.x == pytest.approx(v) and twist.twist.angular.z == pytest.approx(w)
    assert max(abs(omega_r), abs(omega_l)) <= p.omega_wheel_max
    assert twist.header.frame_id == 'base_link'


def test_twist_is_stamped_with_the_node_clock_when_sent(h):
    """Under use_sim_time the clock stands still between /clock messages: the stamp is it."""
    clock = h.publisher(Clock, '/clock')
    node = h.add(ControllerNode, command_output='twist', use_sim_time=True, pose_timeout=0.5)
    now_ns = 100 * SEC + 250_000_000
    clock.publish(Clock(clock=time_msg(now_ns)))
    h.spin_until(lambda: node.get_clock().now().nanoseconds == now_ns, what='sim time')
    twists = h.collect(TwistStamped, 'cmd_vel')
    pub = h.publisher(PoseStamped, 'pose')
    h.spin_until(lambda: h.matched(pub), what='pose subscription')
    pub.publish(pose_msg(now_ns, *POSE, 'map'))   # no inputs yet: zeros, stamped all the same
    h.spin_until(lambda: twists, what='cmd_vel')
    stamp = twists[-1].header.stamp
    assert stamp.sec * SEC + stamp.nanosec == now_ns
    assert (twists[-1].twist.linear.x, twists[-1].twist.angular.z) == (0.0, 0.0)


def test_twist_only_publishes_no_wheel_velocities(h):
    node = _controller(h, command_output='twist')
    wheels = h.collect(Float64MultiArray, 'wheel_velocities')
    twists = h.collect(TwistStamped, 'cmd_vel')
    pub = h.publisher(PoseStamped, 'pose')
    h.spin_until(lambda: h.matched(pub), what='pose subscription')
    pub.publish(pose_msg(node.get_clock().now().nanoseconds, *POSE, 'map'))
    h.spin_until(lambda: twists, what='cmd_vel')
    h.spin_for(0.2)
    assert wheels == [] and node.steps >= 1


def test_diagnostics_report_state_pose_loop_and_inputs(h):
    node = _controller(h, diagnostics_period=0.1)
    arrays = h.collect(DiagnosticArray, '/diagnostics')
    pub = h.publisher(PoseStamped, 'pose')
    h.spin_until(lambda: h.matched(pub), what='pose subscription')
    pub.publish(pose_msg(node.get_clock().now().nanoseconds, *POSE, 'map'))
    h.spin_until(lambda: any(s.message.startswith(('tracking', 'in Gamma', 'frozen'))
                             for a in arrays for s in a.status), timeout=10.0,
                 what='a tracking status')
    names = {s.name.split(': ')[-1] for s in arrays[-1].status}
    assert names == {'control', 'pose', 'loop', 'inputs', 'progress'}
    inputs = next(s for s in arrays[-1].status if s.name.endswith('inputs'))
    assert {kv.key: kv.value for kv in inputs.values}['obstacles'] == '1'


# -- the emulator as a standard robot ------------------------------------------------------
def test_emulator_takes_cmd_vel_and_publishes_odom_and_ground_truth(h):
    emulator = h.add(EmulatorNode, frame_loss=0.0, initial_pose=[0.0, 0.0, 0.0])
    odom = h.collect(Odometry, 'odom')
    truth = h.collect(Odometry, 'ground_truth')
    cmd = h.publisher(TwistStamped, 'cmd_vel')
    h.spin_until(lambda: odom and truth and h.matched(cmd), what='odom and ground truth')
    assert odom[-1].child_frame_id == 'base_link' and odom[-1].header.frame_id == 'map'
    for _ in range(20):
        cmd.publish(twist_msg(emulator.get_clock().now().nanoseconds, 0.1, 0.0, 'base_link'))
        h.spin_for(0.02)
    h.spin_until(lambda: truth[-1].pose.pose.position.x > 0.01, timeout=10.0,
                 what='the robot to move forward')
    assert emulator.commands_refused == 0
    stale = twist_msg(emulator.get_clock().now().nanoseconds - 2 * 10**9, 0.1, 0.0, 'b')
    cmd.publish(stale)
    h.spin_until(lambda: emulator.commands_refused == 1, what='the stale cmd_vel refused')


def test_killing_the_controller_stops_the_wheels_within_command_timeout(h):
    emulator = h.add(EmulatorNode, frame_loss=0.0, initial_pose=list(POSE))
    joints = h.collect(JointState, 'joint_states')
    controller = _controller(h)
    h.spin_until(lambda: emulator.drive is not None
                 and max(abs(v) for v in emulator.drive.wheel_speeds) > 1.0,
                 timeout=10.0, what='the wheels to turn')
    h.remove(controller)                            # as kill -9: no last zero command
    drive = emulator.drive
    timeout = emulator.params.value.command_timeout
    h.spin_until(lambda: drive.watchdog_time is not None, timeout=10.0, what='the watchdog')
    stop = drive.watchdog_time - drive.last_delivery
    assert timeout <= stop <= timeout + 2.0 / drive.params.drive_rate
    deadline = drive.last_delivery + timeout + 0.1
    h.spin_until(lambda: drive.time >= deadline, timeout=10.0, what='0.1 s after the stop')
    assert max(abs(v) for v in drive.wheel_speeds) < 0.05
    assert max(abs(v) for v in joints[-1].velocity) < 0.05


# -- the proof: experiment 1 through odometry and TwistStamped ---------------------------
def _metrics(result) -> dict:
    return compute_metrics(result.trace, obstacle_table(EXPERIMENT.scenario),
                           omega_max=EXPERIMENT.controller.omega_wheel_max)


def test_experiment1_through_odometry_and_twist_matches_the_package_topics():
    ours = _metrics(run_lockstep(CONFIG, 20.0, domain_id=next_domain_id()))
    standard = run_lockstep(CONFIG, 20.0, domain_id=next_domain_id(), overrides={
        'vfo_controller': {'pose_source': 'odometry', 'command_output': 'twist'}})
    theirs = _metrics(standard)
    assert standard.lockstep_timeouts == 0
    assert theirs['collisions'] == ours['collisions'] == 0
    assert theirs['min_clearance_m'] == pytest.approx(ours['min_clearance_m'], abs=1e-6)
    assert theirs['converged'] and ours['converged']
    assert theirs['convergence_time_s'] == pytest.approx(ours['convergence_time_s'], abs=0.05)
    assert theirs['final_error_m'] == pytest.approx(ours['final_error_m'], abs=1e-6)
    assert math.isfinite(theirs['final_error_m'])


def test_the_experiment_files_apply_to_nodes_in_any_namespace(ros_context):
    """The files' sections are /**/<node>: `-r __ns:=/robot1` keeps the parameters."""
    path = CONFIG.parent / 'experiment5.yaml'
    node = ControllerNode(context=ros_context, namespace='/robot1/sub',
                          cli_args=['--ros-args', '--params-file', str(path)])
    try:
        assert node.params.value.omega_wheel_max == 40.0
        assert node.get_fully_qualified_name() == '/robot1/sub/vfo_controller'
    finally:
        node.destroy_node()
