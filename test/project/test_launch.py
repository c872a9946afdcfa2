"""Launch files, RViz and Foxglove configs: checked at three depths.

- Always: the launch files parse and define generate_launch_description; the configs they
  install (robot.yaml, ros2_control_wheels.yaml, the RViz config, the Foxglove layout)
  name the package's real topics, types, QoS and controller_state fields.
- With ``launch`` and ``launch_ros`` importable: the LaunchDescription, evaluated with
  launch's own LaunchContext, gives the nodes, executables, names, parameter files and
  remaps asked for.
- With the ``ros2`` CLI too (the wheels of ../shared/wheels): a colcon build, then the real
  ``ros2 launch`` of both files, talked to from an rclpy node.
"""

import ast
import importlib.util
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any, Dict, List, NamedTuple
import xml.etree.ElementTree as ET

from colcon_ws import BIN, build, have_colcon, NO_COLCON, ROOT, sourced_env
from conftest import next_domain_id
from controller_rig import lissajous_path, OBSTACLE
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from nodes_harness import Harness, unique_namespace
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.bag.recover import recover_bag
from vfo_avoid_ros.config.nodes import (
    CONTROLLER_NODE,
    EMULATOR_NODE,
    RECORDER_NODE,
    SCENARIO_NODE,
)
from vfo_avoid_ros.config.params_file import node_values, section
from vfo_avoid_ros.config.topics import LATCHED_TOPICS, PACKAGE_TOPICS
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.conversion.messages import obstacles_msg, odometry_msg
from vfo_avoid_ros.nodes import qos
import yaml

LAUNCH = {name: ROOT / 'launch' / f'{name}.launch.py' for name in ('experiment', 'robot')}
ARGUMENTS = {
    'experiment': {'config', 'record', 'bag', 'namespace', 'use_sim_time', 'clock_mode',
                   'lifecycle', 'autostart', 'dds_transports'},
    'robot': {'params_file', 'odom_topic', 'cmd_vel_topic', 'pose_topic',
              'wheel_velocities_topic', 'reference_topic', 'obstacles_topic', 'namespace',
              'use_sim_time', 'lifecycle', 'autostart', 'dds_transports'},
}
CONFIG = ROOT / 'config'
EXPERIMENT1 = CONFIG / 'experiment1.yaml'
#: experiment nodes: executable -> node name (the file's section)
EXPERIMENT_NODES = {'scenario': SCENARIO_NODE, 'drive_emulator': EMULATOR_NODE,
                    'controller': CONTROLLER_NODE}
#: a ros2 launch that works at all answers well within this; only a hang reaches it [s]
DEADLINE = 60.0
#: waiting fails after DEADLINE without a new line of launch output, or after this [s]
PATIENCE = 5 * DEADLINE
#: how often a test looks into a bag being written [s]
PEEK_PERIOD = 0.5


def _missing(*modules):
    """Return why one of these modules cannot be imported, or ''.

    Not ``importlib.util.find_spec(name) is None``: the source tree's ``launch/`` folder,
    on sys.path through the editable install, imports as an empty namespace package.
    """
    for module in modules:
        spec = importlib.util.find_spec(module)
        if spec is None or spec.origin is None:
            return f'{module} is not installed (pip install the wheels of ../shared/wheels)'
    return ''


def _yaml(path):
    with open(path, encoding='utf-8') as f:
        return yaml.safe_load(f)


# -- always: parse level ------------------------------------------------------------------
@pytest.mark.parametrize('name', sorted(LAUNCH))
def test_launch_file_parses_and_defines_generate_launch_description(name):
    tree = ast.parse(LAUNCH[name].read_text(encoding='utf-8'), filename=str(LAUNCH[name]))
    assert ast.get_docstring(tree) and 'ros2 launch vfo_avoid_ros' in ast.get_docstring(tree)
    functions = {f.name: f for f in tree.body if isinstance(f, ast.FunctionDef)}
    gld = functions.get('generate_launch_description')
    assert gld is not None and not gld.args.args and ast.get_docstring(gld)
    for argument in ARGUMENTS[name]:        # each argument is documented in the docstring
        assert f'``{argument}``' in ast.get_docstring(tree), argument


def test_package_xml_declares_launch_dependencies():
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.tag == 'package' and root.get('format') == '3'
    exec_deps = {e.text for e in root if e.tag in ('exec_depend', 'depend')}
    assert {'launch', 'launch_ros', 'diagnostic_msgs'} <= exec_deps


def test_robot_yaml_is_a_valid_odometry_to_twist_controller():
    doc = _yaml(CONFIG / 'robot.yaml')
    controller, node = node_values(doc, CONTROLLER_NODE)[:2]   # every key known and valid
    assert (node.pose_source, node.command_output, node.trigger) == ('odometry', 'twist',
                                                                     'pose')
    assert 0.02 < controller.wheel_radius < 0.1 and 0.1 < controller.wheel_base < 0.5
    text = (CONFIG / 'robot.yaml').read_text(encoding='utf-8')
    assert text.count('example value') >= 3          # the robot's numbers are examples


def test_ros2_control_yaml_orders_the_joints_as_wheel_velocities():
    doc = _yaml(CONFIG / 'ros2_control_wheels.yaml')
    manager = doc['controller_manager']['ros__parameters']
    (name,) = [k for k, v in manager.items() if isinstance(v, dict)]
    assert manager[name]['type'] == 'velocity_controllers/JointGroupVelocityController'
    assert doc[name]['ros__parameters']['joints'] == ['right_wheel_joint', 'left_wheel_joint']
    text = (CONFIG / 'ros2_control_wheels.yaml').read_text(encoding='utf-8')
    assert f'wheel_velocities:=/{name}/commands' in text
    assert f'wheel_velocities_topic:=/{name}/commands' in text
    assert 'ros2_control_wheels.yaml' in LAUNCH['robot'].read_text(encoding='utf-8')


def _topic_type(topic):
    """Return the package's message type of an absolute topic name (no namespace)."""
    return PACKAGE_TOPICS.get(topic) or PACKAGE_TOPICS[topic.lstrip('/')]


def test_rviz_config_shows_path_robot_obstacles_in_map():
    doc = _yaml(ROOT / 'rviz' / 'vfo_avoid.rviz')
    manager = doc['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == 'map'
    displays = {d['Class'].split('/')[-1]: d for d in manager['Displays']}
    assert 'TF' in displays
    shown = {}
    for kind, msgtype in (('Path', 'nav_msgs/msg/Path'), ('Pose', 'geometry_msgs/msg/PoseStamped'),
                          ('Odometry', 'nav_msgs/msg/Odometry'),
                          ('MarkerArray', 'visualization_msgs/msg/MarkerArray')):
        topic = displays[kind]['Topic']
        assert _topic_type(topic['Value']) == msgtype, kind
        latched = topic['Value'].lstrip('/') in LATCHED_TOPICS   # the QoS must match ours
        assert topic['Durability Policy'] == ('Transient Local' if latched else 'Volatile')
        shown[kind] = topic['Value']
    assert shown == {'Path': '/reference', 'Pose': '/pose', 'Odometry': '/ground_truth',
                     'MarkerArray': '/obstacle_markers'}


def _panels(layout):
    """Yield the panel ids of a Foxglove layout tree."""
    if isinstance(layout, str):
        yield layout
    else:
        yield from _panels(layout['first'])
        yield from _panels(layout['second'])


def test_foxglove_layout_plots_controller_state_fields_by_their_index():
    doc = json.loads((ROOT / 'foxglove' / 'vfo_avoid_layout.json').read_text(encoding='utf-8'))
    panels = doc['configById']
    assert sorted(_panels(doc['layout'])) == sorted(panels)
    by_type = {}
    for panel_id, config in panels.items():
        by_type.setdefault(panel_id.split('!')[0], []).append(config)
    (scene,) = by_type['3D']
    assert scene['followTf'] == 'map'
    assert {'/reference', '/pose', '/ground_truth', '/obstacle_markers'} <= set(scene['topics'])
    for topic in scene['topics']:
        _topic_type(topic)                       # a topic of the package
    plotted = {}
    for plot in by_type['Plot']:
        for path in plot['paths']:
            m = re.fullmatch(r'/controller_state\.data\[(\d+)\]', path['value'])
            assert m, path['value']
            assert STATE_FIELDS[int(m.group(1))] == path['label'], path
            plotted[path['label']] = int(m.group(1))
    assert {'ex', 'ey', 'e_a', 'u1', 'u2'} <= set(plotted)
    (diagnostics,) = by_type['DiagnosticSummary']
    assert diagnostics['topicToRender'] == '/diagnostics'


# -- with launch: the LaunchDescription through launch's own API --------------------------
@pytest.fixture
def launch_api(tmp_path, monkeypatch):
    """Skip without launch and launch_ros; fake an install of the package's share.

    FindPackageShare resolves through AMENT_PREFIX_PATH: a prefix whose share holds this
    tree's config lets the launch files' defaults be evaluated without a colcon build.
    The parameter files that launch_ros and the launch files write go to tmp_path.
    """
    missing = _missing('launch', 'launch_ros')
    if missing:
        pytest.skip(missing)
    monkeypatch.setattr(tempfile, 'tempdir', str(tmp_path))
    prefix = tmp_path / 'prefix'
    index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    index.mkdir(parents=True)
    (index / 'vfo_avoid_ros').touch()
    (prefix / 'share' / 'vfo_avoid_ros').mkdir()
    (prefix / 'share' / 'vfo_avoid_ros' / 'config').symlink_to(CONFIG)
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(prefix))
    return prefix / 'share' / 'vfo_avoid_ros'


def _load(name):
    """Import a launch file as launch does (it is not a module of any package)."""
    spec = importlib.util.spec_from_file_location(f'{name}_launch', LAUNCH[name])
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _nodes(name, **arguments):
    """Visit the LaunchDescription with these arguments; return the launch_ros Nodes.

    What `ros2 launch` does up to starting processes: arguments into the launch
    configurations, DeclareLaunchArgument fills in the defaults, the OpaqueFunction builds
    the nodes, and each Node performs its substitutions (name, namespace, parameter files,
    remaps) as its execute() does first.
    """
    from launch import LaunchContext
    from launch_ros.actions import Node

    description = _load(name).generate_launch_description()
    declared = {a.name for a in description.get_launch_arguments()}
    assert declared == ARGUMENTS[name]
    context = LaunchContext()
    context.launch_configurations.update(arguments)
    nodes, pending = [], [description]
    while pending:
        entity = pending.pop(0)
        if isinstance(entity, Node):
            entity._perform_substitutions(context)   # Node.execute's first step
            nodes.append((entity, context))
        else:
            pending[:0] = entity.visit(context) or []
    return nodes


def _command_words(node, context):
    """Return the node's command-line words that are plain text (parameter files, remaps)."""
    from launch.substitutions import TextSubstitution
    from launch.utilities import perform_substitutions

    return [perform_substitutions(context, subs) for subs in node.cmd
            if all(isinstance(s, TextSubstitution) for s in subs)]


class Described(NamedTuple):
    """A launched node as its command line gives it."""

    name: str                 # full name
    files: List[str]          # --params-file arguments, in order
    params: Dict[str, Any]    # the values those files give this node (later ones win)
    remaps: Dict[str, str]


def _applies(key, name):
    """Tell whether a parameter file section applies to the node ``name``, as rcl does.

    rcl's wildcards: ``/**`` stands for any namespace (none included), ``*`` for one token.
    """
    if key == '/**':
        return True
    pattern = re.escape('/' + key.lstrip('/')).replace(r'/\*\*', '(?:/[^/]+)*')
    pattern = pattern.replace(r'\*', '[^/]+')
    return re.fullmatch(pattern, name) is not None


def _described(nodes):
    """Summarise each node by its executable."""
    out = {}
    for node, context in nodes:
        assert node.node_package == 'vfo_avoid_ros'
        words = _command_words(node, context)
        files = [words[i + 1] for i, w in enumerate(words) if w == '--params-file']
        params = {}
        for path in files:
            for key, value in _yaml(path).items():
                if _applies(key, node.node_name):
                    params.update(value['ros__parameters'])
        out[node.node_executable] = Described(node.node_name, files, params,
                                              dict(node.expanded_remapping_rules or []))
    return out


def test_experiment_defaults_start_three_nodes_in_real_time(launch_api):
    described = _described(_nodes('experiment'))
    assert set(described) == set(EXPERIMENT_NODES)
    doc = _yaml(EXPERIMENT1)
    for executable, node in described.items():
        assert node.name == '/' + EXPERIMENT_NODES[executable]
        assert node.files[0] == str(launch_api / 'config' / 'experiment1.yaml')  # the share's
        assert not node.remaps
        assert node.params['use_sim_time'] is False
        assert section(doc, EXPERIMENT_NODES[executable]).items() <= node.params.items()
    assert described['drive_emulator'].params['clock_mode'] == 'system'


def test_experiment_records_only_when_asked(launch_api, tmp_path):
    assert 'recorder' not in _described(_nodes('experiment', record='false'))
    bag = tmp_path / 'bag'
    described = _described(_nodes('experiment', config=str(EXPERIMENT1), record='true',
                                  bag=str(bag)))
    recorder = described['recorder']
    assert recorder.name == '/' + RECORDER_NODE and recorder.files[0] == str(EXPERIMENT1)
    assert recorder.params == {'use_sim_time': False, 'output': str(bag)}


def test_experiment_namespace_keeps_the_file_values(launch_api):
    described = _described(_nodes('experiment', config=str(EXPERIMENT1), namespace='robot1'))
    doc = _yaml(EXPERIMENT1)
    for executable, node in EXPERIMENT_NODES.items():
        launched = described[executable]
        assert launched.name == f'/robot1/{node}'
        assert launched.files[0] != str(EXPERIMENT1)   # a copy keyed by the full names
        assert section(doc, node).items() <= launched.params.items()
        assert section(doc, node)


def test_experiment_own_clock_puts_the_others_on_simulated_time(launch_api):
    described = _described(_nodes('experiment', config=str(EXPERIMENT1),
                                  clock_mode='lockstep', record='true'))
    emulator = described['drive_emulator'].params
    assert emulator['clock_mode'] == 'lockstep' and emulator['use_sim_time'] is False
    for executable in ('scenario', 'controller', 'recorder'):
        assert described[executable].params['use_sim_time'] is True, executable
    assert described['controller'].params['trigger'] == 'pose'


def test_experiment_refuses_a_bad_file_or_argument(launch_api, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('vfo_controller:\n  ros__parameters:\n    k_one: 2.0\n', encoding='utf-8')
    with pytest.raises(ValueError, match='k_one'):
        _nodes('experiment', config=str(bad))
    with pytest.raises(RuntimeError, match='clock_mode'):
        _nodes('experiment', clock_mode='fast')
    with pytest.raises(Exception, match='maybe'):
        _nodes('experiment', record='maybe')


def _environments(nodes):
    """Return {executable: the additional environment the node starts with}."""
    from launch.utilities import perform_substitutions

    return {node.node_executable: {perform_substitutions(context, k):
                                   perform_substitutions(context, v)
                                   for k, v in (node.additional_env or [])}
            for node, context in nodes}


@pytest.mark.parametrize('name', ['robot', 'experiment'])
def test_nodes_start_on_udp_unless_the_transports_are_left_to_fast_dds(launch_api, name):
    """Fast DDS's shared memory stalled publishing on a busy machine: UDPv4 by default."""
    default = _environments(_nodes(name))
    assert default and all(env == {'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
                           for env in default.values())
    left = _environments(_nodes(name, dds_transports=''))
    assert set(left) == set(default) and all(env == {} for env in left.values())
    shm = _environments(_nodes(name, dds_transports='SHM'))
    assert all(env == {'FASTDDS_BUILTIN_TRANSPORTS': 'SHM'} for env in shm.values())


def test_robot_defaults_remap_odom_and_cmd_vel(launch_api):
    described = _described(_nodes('robot'))
    assert set(described) == {'controller'}
    controller = described['controller']
    assert controller.name == '/' + CONTROLLER_NODE
    assert controller.files[0] == str(launch_api / 'config' / 'robot.yaml')
    assert controller.params['use_sim_time'] is False
    assert controller.params['pose_source'] == 'odometry'
    assert controller.remaps['odom'] == '/diff_drive_controller/odom'
    assert controller.remaps['cmd_vel'] == '/diff_drive_controller/cmd_vel'
    assert controller.remaps['reference'] == 'reference'
    assert controller.remaps['obstacles'] == 'obstacles'


def test_robot_arguments_set_remaps_namespace_and_sim_time(launch_api):
    described = _described(_nodes(
        'robot', odom_topic='/odometry/filtered', cmd_vel_topic='/base/cmd_vel',
        reference_topic='/planner/path', obstacles_topic='perception/obstacles',
        wheel_velocities_topic='/wheel_velocity_controller/commands', namespace='/r2',
        use_sim_time='true'))
    controller = described['controller']
    assert controller.name == '/r2/' + CONTROLLER_NODE
    assert controller.remaps == {
        'odom': '/odometry/filtered', 'cmd_vel': '/base/cmd_vel', 'pose': 'pose',
        'reference': '/planner/path', 'obstacles': 'perception/obstacles',
        'wheel_velocities': '/wheel_velocity_controller/commands'}
    robot = section(_yaml(CONFIG / 'robot.yaml'), CONTROLLER_NODE)
    assert controller.params == dict(robot, use_sim_time=True)


def _actions(name, **arguments):
    """Visit the LaunchDescription as _nodes does; return every action it yields.

    Nodes are not visited (that would start them); nor are events emitted.
    """
    from launch import LaunchContext
    from launch.actions import EmitEvent
    from launch_ros.actions import Node

    context = LaunchContext()
    context.launch_configurations.update(arguments)
    seen, pending = [], [_load(name).generate_launch_description()]
    while pending:
        entity = pending.pop(0)
        seen.append(entity)
        if not isinstance(entity, (Node, EmitEvent)):
            pending[:0] = entity.visit(context) or []
    return seen


@pytest.mark.parametrize('name', ['robot', 'experiment'])
@pytest.mark.parametrize('autostart', ['true', 'false'])
def test_lifecycle_starts_the_managed_controller_and_autostart_configures_and_activates(
        launch_api, name, autostart):
    from launch.actions import EmitEvent, RegisterEventHandler
    from launch_ros.actions import LifecycleNode
    from lifecycle_msgs.msg import Transition

    actions = _actions(name, lifecycle='true', autostart=autostart)
    (managed,) = [a for a in actions if isinstance(a, LifecycleNode)]
    assert managed.node_executable == 'controller_lifecycle'
    emitted = [a.event.transition_id for a in actions if isinstance(a, EmitEvent)]
    for action in actions:   # the activation waits for configure to succeed
        if isinstance(action, RegisterEventHandler):
            emitted += [e.event.transition_id for e in action.event_handler.entities]
    assert emitted == ([Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_ACTIVATE]
                       if autostart == 'true' else [])


def test_robot_under_an_including_files_namespace_keeps_its_parameters(launch_api):
    # PushRosNamespace('/fleet') in a launch file that includes this one sets ros_namespace
    described = _described(_nodes('robot', ros_namespace='/fleet', namespace='r2'))
    controller = described['controller']
    assert controller.name == '/fleet/r2/' + CONTROLLER_NODE
    robot = section(_yaml(CONFIG / 'robot.yaml'), CONTROLLER_NODE)
    assert controller.params == dict(robot, use_sim_time=False)


# -- with the ros2 CLI: colcon build, then the real `ros2 launch` -------------------------
def _missing_for_ros2_launch():
    """Return why `ros2 launch` cannot run here, or ''."""
    if not have_colcon():
        return NO_COLCON
    missing = _missing('launch', 'launch_ros', 'ros2launch')
    if missing:
        return missing
    if shutil.which('ros2', path=str(BIN)) is None:
        return 'the ros2 command is not installed (../shared/wheels)'
    return ''


needs_ros2_launch = pytest.mark.skipif(bool(_missing_for_ros2_launch()),
                                       reason=_missing_for_ros2_launch() or 'ok')


@pytest.fixture(scope='module')
def install(tmp_path_factory):
    """Build the package once for the end-to-end tests of this module."""
    return build(tmp_path_factory.mktemp('launch_ws'))


#: exec argv[1:] with SIGINT at its default disposition. A test run started in the
#: background of a non-interactive shell (a CI runner, nohup) has SIGINT ignored, which
#: every child inherits through exec, and `ros2 launch` then never sees its Ctrl-C (seen:
#: still running 60 s after SIGINT). rclpy's nodes install their own handlers.
SIGINT_DEFAULT_EXEC = ('import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); '
                       'os.execv(sys.argv[1], sys.argv[1:])')


class Launched:
    """`ros2 launch` in its own process group, its output read as it comes."""

    def __init__(self, install, arguments, cwd, domain=None):
        self.domain = next_domain_id() if domain is None else domain
        env = sourced_env(install, ROS_DOMAIN_ID=str(self.domain),
                          ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
        self.proc = subprocess.Popen(
            [sys.executable, '-c', SIGINT_DEFAULT_EXEC, str(BIN / 'ros2'), 'launch',
             'vfo_avoid_ros', *arguments], cwd=cwd, env=env, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True, start_new_session=True)
        self.lines = []
        self.last_output = time.monotonic()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line)
            self.last_output = time.monotonic()

    @property
    def output(self):
        return ''.join(self.lines)

    def check_alive(self):
        assert self.proc.poll() is None, f'ros2 launch exited early:\n{self.output}'

    def interrupt(self):
        """Ctrl-C: SIGINT to ros2 launch only (it forwards it); return its exit code.

        A launch still running DEADLINE later fails with its output and what is left of
        its process group, so that a hang says where it is.
        """
        self.proc.send_signal(signal.SIGINT)
        try:
            code = self.proc.wait(timeout=DEADLINE)
        except subprocess.TimeoutExpired:
            tree = subprocess.run(['ps', '-o', 'pid,ppid,stat,etime,args', '-g',
                                   str(self.proc.pid)], capture_output=True, text=True).stdout
            raise AssertionError(f'ros2 launch still running {DEADLINE:g} s after SIGINT; '
                                 f'processes:\n{tree}\noutput:\n{self.output}') from None
        self._reader.join(timeout=DEADLINE)
        return code

    def kill(self):
        """Leave nothing behind: SIGKILL the process group if anything is still running."""
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        if self.proc.poll() is None:
            self.proc.wait(timeout=DEADLINE)


@pytest.fixture
def harness_on():
    """Yield a function: a Harness on a given DDS domain (closed after the test)."""
    made = []

    def make(domain):
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        made.append((context, Harness(context)))
        return made[-1][1]

    yield make
    for context, harness in made:
        harness.close()
        rclpy.try_shutdown(context=context)


def _spin_while_launched(h, launched, done, what, step=None):
    """Spin until ``done()``; fail if the launch dies, or hangs (no output for DEADLINE)."""
    start = time.monotonic()
    while not done():
        launched.check_alive()
        now = time.monotonic()
        assert now - max(start, launched.last_output) < DEADLINE and now - start < PATIENCE, \
            f'no {what} after {now - start:.0f} s:\n{launched.output}'
        if step is not None:
            step()
        h.executor.spin_once(timeout_sec=0.05)


def _recorded(bag, scratch):
    """Return a function: the topics (message counts) of the bag being written, so far.

    It copies the bag's complete chunks (bag.recover.recover_bag into ``scratch``) at most
    every PEEK_PERIOD s, and in between gives the last answer.
    """
    last = {'at': -math.inf, 'topics': {}, 'peeks': 0}

    def topics():
        if time.monotonic() - last['at'] >= PEEK_PERIOD and bag.exists():
            last['peeks'] += 1
            last['topics'] = recover_bag(bag, scratch / f'peek{last["peeks"]}').topics
            last['at'] = time.monotonic()
        return last['topics']

    return topics


def _stopped_cleanly(launched, executables):
    code = launched.interrupt()
    out = launched.output
    for executable in executables:   # launch reports each child's exit
        assert re.search(rf'\[{executable}-\d+\]: process has finished cleanly', out), \
            f'{executable}:\n{out}'
    assert 'Traceback' not in out, out
    return code


@needs_ros2_launch
def test_ros2_launch_experiment_drives_the_wheels_and_records(install, harness_on, tmp_path):
    bag = tmp_path / 'bag'
    launched = Launched(install, ['experiment.launch.py',
                                  f'config:={install.share / "config" / "experiment1.yaml"}',
                                  'record:=true', f'bag:={bag}'], cwd=tmp_path)
    try:
        h = harness_on(launched.domain)
        wheels = h.collect(Float64MultiArray, '/wheel_velocities')
        _spin_while_launched(
            h, launched, lambda: any(np.any(np.asarray(m.data) != 0.0) for m in wheels)
            and f'to {bag}' in launched.output,    # and the recorder is past its start-up
            'non-zero wheel_velocities and a recording recorder')
        # let the recorder's subscriptions match and take 2 s of commands before stopping,
        # and the latched reference reach the bag (a large Path: on a busy machine a lost
        # fragment waits for the writer's next heartbeat)
        started = len(wheels)
        recorded = _recorded(bag, tmp_path)
        _spin_while_launched(h, launched, lambda: len(wheels) >= started + 90
                             and '/reference' in recorded(),
                             '2 s of wheel_velocities after the recorder started, and the '
                             'reference in the bag')
        assert all(len(m.data) == 2 and np.all(np.isfinite(m.data)) for m in wheels)
        code = _stopped_cleanly(launched, ('scenario', 'drive_emulator', 'controller',
                                           'recorder'))
    finally:
        launched.kill()
    assert code == 0, launched.output
    info = _yaml(bag / 'metadata.yaml')['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    assert counts['/wheel_velocities'] > 0 and counts['/reference'] == 1, counts


@needs_ros2_launch
@pytest.mark.parametrize('executable', ['controller', 'controller_lifecycle'])
def test_ros2_launch_robot_answers_remapped_odometry_with_twist(
        install, harness_on, tmp_path, executable):
    """Also the managed node (lifecycle:=true): configured and activated by the launch."""
    ns = unique_namespace()
    # relative remaps resolve in the namespace, absolute ones do not
    launched = Launched(install, [
        'robot.launch.py', f'namespace:={ns}', 'odom_topic:=base/odometry',
        f'cmd_vel_topic:={ns}/diff_drive/cmd_vel', 'reference_topic:=plan',
        f'lifecycle:={str(executable == "controller_lifecycle").lower()}'], cwd=tmp_path)
    try:
        h = harness_on(launched.domain)
        twists = h.collect(TwistStamped, f'{ns}/diff_drive/cmd_vel')
        path_pub = h.publisher(type(lissajous_path(0)), f'{ns}/plan', qos.LATCHED)
        obstacles_pub = h.publisher(Float64MultiArray, f'{ns}/obstacles', qos.LATCHED)
        odom_pub = h.publisher(Odometry, f'{ns}/base/odometry')
        _spin_while_launched(h, launched, lambda: h.matched(path_pub) and h.matched(odom_pub),
                             'controller subscriptions')
        now = h.node.get_clock().now().nanoseconds
        path_pub.publish(lissajous_path(now, horizon=120.0))
        obstacles_pub.publish(obstacles_msg(np.array([OBSTACLE])))
        last = [0.0]

        def publish_odometry():
            if time.monotonic() - last[0] >= 0.05:    # 20 Hz, like a TurtleBot's /odom
                last[0] = time.monotonic()
                odom_pub.publish(odometry_msg(h.node.get_clock().now().nanoseconds, 0.68,
                                              -0.55, 2.2, 0.0, 0.0, 'map', 'base_link'))

        _spin_while_launched(h, launched, lambda: any(
            t.twist.linear.x != 0.0 or t.twist.angular.z != 0.0 for t in twists),
            'non-zero TwistStamped on the remapped cmd_vel', step=publish_odometry)
        assert all(np.isfinite([t.twist.linear.x, t.twist.angular.z]).all() for t in twists)
        code = _stopped_cleanly(launched, (executable,))
    finally:
        launched.kill()
    assert code == 0, launched.output


@needs_ros2_launch
def test_ros2_launch_robot_drives_the_diff_drive_plant_in_lockstep(
        install, harness_on, tmp_path):
    """robot.launch.py end to end: the controller as launched, on the diff-drive emulator.

    config/robot_line_obstacle.yaml gives the controller (robot.launch.py's params_file),
    the scenario and the emulator (plant: diff_drive, lockstep on /clock, here in the
    test's process): TwistStamped on cmd_vel, 50 Hz Odometry on odom; the robot goes round
    the obstacle on its Path, on the true motion.
    """
    config = CONFIG / 'robot_line_obstacle.yaml'
    doc = _yaml(config)
    launched = None
    h = None
    try:
        domain = next_domain_id()
        h = harness_on(domain)
        launched = Launched(install, [
            'robot.launch.py', f'params_file:={config}', f'namespace:={h.namespace}',
            'odom_topic:=odom', 'cmd_vel_topic:=cmd_vel', 'use_sim_time:=true'],
            cwd=tmp_path, domain=domain)
        from vfo_avoid_ros.nodes.drive_emulator import EmulatorNode
        from vfo_avoid_ros.nodes.scenario import ScenarioNode
        h.add(ScenarioNode, **section(doc, SCENARIO_NODE), use_sim_time=True)
        emulator = h.add(EmulatorNode, **section(doc, EMULATOR_NODE), clock_mode='lockstep',
                         lockstep_timeout=5.0)
        twists = h.collect(TwistStamped, 'cmd_vel')
        _spin_while_launched(h, launched, lambda: emulator.drive is not None
                             and emulator.drive.time >= 23.0,
                             '23 s of simulated time')
        x, y, _ = emulator.drive.pose
        truth = emulator.drive.monitor.summary()
        assert truth.delta_entries == 0 and truth.min_clearance > 0.05
        assert x > 2.0 and abs(y) < 0.05         # past the obstacle at 1.5 m, back on the Path
        assert twists and all(t.header.frame_id == 'base_link' for t in twists)
        assert max(abs(t.twist.linear.x) for t in twists) <= 0.5
        code = _stopped_cleanly(launched, ('controller',))
    finally:
        if launched is not None:
            launched.kill()
    assert code == 0, launched.output
