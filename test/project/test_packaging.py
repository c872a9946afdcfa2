"""ament_python packaging: colcon build installs what `ros2 run` and the params files need."""

import re
import signal
import subprocess
import sys
import threading
import xml.etree.ElementTree as ET

from colcon_ws import build, have_colcon, NO_COLCON, ROOT
from conftest import next_domain_id
import pytest

EXECUTABLES = ('controller', 'drive_emulator', 'scenario', 'recorder', 'vfo_avoid')


def test_package_xml_declares_every_ros_import():
    deps = {e.text for e in ET.parse(ROOT / 'package.xml').getroot()
            if e.tag in ('exec_depend', 'depend')}
    imported = set()
    for path in (ROOT / 'vfo_avoid_ros').rglob('*.py'):
        for m in re.finditer(r'^\s*(?:from|import) (\w+_msgs|rclpy|rcl_interfaces)\b',
                             path.read_text(), re.M):
            imported.add(m.group(1))
    assert imported and imported <= deps, imported - deps


def test_setup_cfg_puts_scripts_where_ros2_run_looks():
    text = (ROOT / 'setup.cfg').read_text()
    assert 'script_dir=$base/lib/vfo_avoid_ros' in text
    assert 'install_scripts=$base/lib/vfo_avoid_ros' in text


@pytest.mark.skipif(not have_colcon(), reason=NO_COLCON)
def test_colcon_build_installs_executables_and_configs(tmp_path):
    install = build(tmp_path / 'ws')
    prefix, site, env = install.prefix, install.site, install.env
    for name in EXECUTABLES:
        assert (prefix / 'lib' / 'vfo_avoid_ros' / name).is_file(), name
    config = install.share / 'config'
    assert {f'experiment{n}.yaml' for n in range(1, 6)} | {'robot.yaml'} <= {
        p.name for p in config.iterdir()}
    for installed in ('launch/experiment.launch.py', 'launch/robot.launch.py',
                      'rviz/vfo_avoid.rviz', 'foxglove/vfo_avoid_layout.json',
                      'config/ros2_control_wheels.yaml'):
        assert (install.share / installed).is_file(), installed
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' /
            'vfo_avoid_ros').exists()
    # what `ros2 run vfo_avoid_ros controller --ros-args --params-file ...` executes
    run_env = dict(env, PYTHONPATH=str(site), ROS_DOMAIN_ID=str(next_domain_id()),
                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.Popen(
        [sys.executable, str(prefix / 'lib' / 'vfo_avoid_ros' / 'controller'), '--ros-args',
         '--params-file', str(config / 'experiment5.yaml')],
        cwd=tmp_path, env=run_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    hang = threading.Timer(120.0, proc.kill)     # only a hang gets here
    hang.start()
    try:
        out = ''
        for line in proc.stdout:                  # the start-up line, then stop it
            out += line
            if 'pose timeout' in line or 'Traceback' in line:
                break
        proc.send_signal(signal.SIGINT)
        out += proc.communicate(timeout=60)[0]
    finally:
        hang.cancel()
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    assert 'omega_wheel_max 40 rad/s' in out       # the params file was applied
    assert str(site) in subprocess.run(
        [sys.executable, '-c', 'import vfo_avoid_ros; print(vfo_avoid_ros.__file__)'],
        env=run_env, cwd=tmp_path, capture_output=True, text=True).stdout
