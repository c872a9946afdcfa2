"""``vfo_avoid experiment``: a whole experiment through the ROS nodes, recorded and analysed.

Scenario, controller and drive emulator run in one process on one executor (lockstep
simulated time by default), with the recorder writing DIR/bag. The bag is then analysed
exactly as ``vfo_avoid analyse`` does: DIR/summary.json and DIR/figures/*.png.
"""

from __future__ import annotations

from pathlib import Path
import shutil
import sys
from typing import Any, Dict, Optional

from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from tqdm import tqdm
from vfo_avoid_ros.bag.analysis import load_run
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.evaluation.report import print_table, write_run
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.graph import run_lockstep
from vfo_avoid_ros.nodes.recorder import Recorder


class ClockProgress(Node):
    """Advances a progress bar with the simulated clock."""

    def __init__(self, bar: tqdm, **kwargs: Any) -> None:
        super().__init__('experiment_progress', start_parameter_services=False, **kwargs)
        self._bar = bar
        self.create_subscription(Clock, '/clock', self._on_clock, qos.CLOCK)

    def _on_clock(self, msg: Clock) -> None:
        done = int(msg.clock.sec)
        if done > self._bar.n:
            self._bar.update(done - self._bar.n)


def run_experiment(config: Path, out: Path, duration: Optional[float] = None,
                   real_time: bool = False, progress: bool = True,
                   shown_as: Optional[Path] = None) -> Dict[str, Any]:
    """Run, record and analyse one experiment file; return the summary.

    ``shown_as``: the folder the summary and the printed lines name (``out`` is then a
    temporary folder that ``app.outputs.staged_output`` moves there on success).
    """
    experiment = load_experiment(config)
    T = experiment.duration if duration is None else float(duration)
    bag = out / 'bag'
    shown = out if shown_as is None else Path(shown_as)
    if bag.exists():
        raise FileExistsError(f'{bag} exists: a recorded run is not replaced here '
                              '(vfo_avoid experiment --overwrite removes it first)')
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(config, out / 'params.yaml')  # what `replay --rerun-controller` reuses
    bar = tqdm(total=round(T), unit='s', desc=config.stem, leave=False,
               disable=not (progress and sys.stderr.isatty()))

    def recorder(context: Context, namespace: str) -> Node:
        return Recorder(context=context, namespace=namespace, parameter_overrides=[
            Parameter('output', value=str(bag)), Parameter('use_sim_time', value=not real_time)])

    def progress_node(context: Context, namespace: str) -> Node:
        return ClockProgress(bar, context=context, namespace=namespace)

    try:
        result = run_lockstep(config, T, extra_nodes=[recorder, progress_node],
                              real_time=real_time)
    finally:
        bar.close()
    run = load_run(bag)
    extra = {'source': f'ROS graph ({"real time" if real_time else "lockstep sim time"}), '
                       f'bag {shown / "bag"}',
             'wall_time_s': round(result.wall_time, 3),
             'real_time_factor': round(T / result.wall_time, 2) if result.wall_time else None,
             'frames_sent': result.frames_sent, 'frames_lost': result.frames_lost,
             'messages': run.counts, 'measured_on': run.pose_source}
    summary = write_run(out, run.trace, run.obstacles, experiment.controller.omega_wheel_max,
                        config.stem, extra, true_pose=run.true_pose, truth=run.truth,
                        robot_radius=experiment.controller.robot_radius)
    print_table(config.stem, summary)
    print(f'bag: {shown / "bag"}\nsummary: {shown / "summary.json"}\n'
          f'figures: {shown / "figures"}')
    return summary
