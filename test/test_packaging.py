"""ament_python packaging: colcon build installs what `ros2 run` and the params files need."""

import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys
import xml.etree.ElementTree as ET

from conftest import next_domain_id
import pytest

ROOT = Path(__file__).resolve().parents[1]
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


@pytest.mark.skipif(shutil.which('colcon', path=str(Path(sys.executable).parent)) is None,
                    reason='colcon is not installed in this environment')
def test_colcon_build_installs_executables_and_configs(tmp_path):
    ws = tmp_path / 'ws'
    src = ws / 'src' / 'vfo_avoid_ros'
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        '.venv', '.git', 'runs', 'build', 'install', 'log', '__pycache__', '*.egg-info'))
    colcon = str(Path(sys.executable).parent / 'colcon')
    env = dict(os.environ, PATH=f'{Path(sys.executable).parent}:{os.environ["PATH"]}')
    build = subprocess.run([colcon, 'build', '--packages-select', 'vfo_avoid_ros'], cwd=ws,
                           env=env, capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    prefix = ws / 'install' / 'vfo_avoid_ros'
    for name in EXECUTABLES:
        assert (prefix / 'lib' / 'vfo_avoid_ros' / name).is_file(), name
    config = prefix / 'share' / 'vfo_avoid_ros' / 'config'
    assert {f'experiment{n}.yaml' for n in range(1, 6)} <= {p.name for p in config.iterdir()}
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' /
            'vfo_avoid_ros').exists()
    # what `ros2 run vfo_avoid_ros controller --ros-args --params-file ...` executes
    site = next(prefix.glob('lib/python3*/site-packages'))
    run_env = dict(env, PYTHONPATH=str(site), ROS_DOMAIN_ID=str(next_domain_id()),
                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.Popen(
        [sys.executable, str(prefix / 'lib' / 'vfo_avoid_ros' / 'controller'), '--ros-args',
         '--params-file', str(config / 'experiment5.yaml')],
        cwd=tmp_path, env=run_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        out = ''
        for line in proc.stdout:
            out += line
            if 'no pose yet' in line or 'Traceback' in line:
                break
        proc.send_signal(signal.SIGINT)
        out += proc.communicate(timeout=20)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    assert 'omega_wheel_max 40 rad/s' in out       # the params file was applied
    assert str(site) in subprocess.run(
        [sys.executable, '-c', 'import vfo_avoid_ros; print(vfo_avoid_ros.__file__)'],
        env=run_env, cwd=tmp_path, capture_output=True, text=True).stdout
