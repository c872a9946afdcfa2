"""ament_python setup: installs the package, its config and its ROS executables."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'vfo_avoid_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'benchmarks', 'benchmarks.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('share/' + PACKAGE + '/launch', glob('launch/*.launch.py')),
        ('share/' + PACKAGE + '/rviz', glob('rviz/*.rviz')),
        ('share/' + PACKAGE + '/foxglove', glob('foxglove/*.json')),
        ('share/' + PACKAGE + '/config/campaigns', glob('config/campaigns/*.yaml')),
    ],
    install_requires=['setuptools', 'numpy', 'scipy', 'pyyaml', 'matplotlib', 'tqdm',
                      'rosbags>=0.11', 'mcap>=1.2', 'mcap-ros2-support>=0.5',
                      'dask>=2024.1', 'distributed>=2024.1'],
    extras_require={'test': ['pytest', 'hypothesis', 'ruff']},
    zip_safe=True,
    maintainer='vfo_avoid_ros developers',
    maintainer_email='vfo-avoid@example.com',
    description='VFO trajectory tracking with APF obstacle avoidance (ROS 2 Jazzy).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'controller = vfo_avoid_ros.nodes.controller:main',
            'controller_lifecycle = vfo_avoid_ros.nodes.lifecycle:main',
            'drive_emulator = vfo_avoid_ros.nodes.drive_emulator:main',
            'scenario = vfo_avoid_ros.nodes.scenario:main',
            'recorder = vfo_avoid_ros.nodes.recorder:main',
            'vfo_avoid = vfo_avoid_ros.app.cli:main',
        ],
    },
)
