"""Scenario, controller and emulator in one process, one executor, lockstep simulated time.

``run_lockstep(config, duration)`` reads an experiment parameter file, builds the three
nodes with their sections of it (plus ``use_sim_time``, controller ``trigger: pose`` and
emulator ``clock_mode: lockstep``), waits until the controller has the reference and the
obstacles, then starts the emulator and spins until the controller answered the last
pose at or before ``duration``. It returns the controller_state rows as received on the
topic. Event for event this is the loop of plant.simulator.simulate, so the two agree
(up to the reference being the published Path's spline rather than the closed form).
Extra nodes (a recorder, say) can join the graph through factories.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path as FilePath
import time
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.params_file import load_experiment, section
from vfo_avoid_ros.control.state_row import rows_to_trace, STATE_FIELDS
from vfo_avoid_ros.conversion.messages import state_from_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.controller import ControllerNode
from vfo_avoid_ros.nodes.drive_emulator import EmulatorNode
from vfo_avoid_ros.nodes.params import parameter_overrides
from vfo_avoid_ros.nodes.scenario import ScenarioNode
import yaml

#: (context, namespace) -> a node to add to the graph's executor
NodeFactory = Callable[[Context, str], Node]
#: rows with t up to duration + this belong to the run [s]
TIME_EPS = 1e-9
SPIN_TIMEOUT = 0.1

#: what the graph imposes on each node, on top of the experiment file
FORCED: Dict[str, Dict[str, Any]] = {
    'scenario': {'use_sim_time': True},
    'vfo_controller': {'use_sim_time': True, 'trigger': 'pose'},
    'mtv3_emulator': {'use_sim_time': False, 'clock_mode': 'lockstep',
                      'publish_clock': True},
}
#: the same for a run on the wall clock (the controller on its own 45 Hz timer)
FORCED_REAL_TIME: Dict[str, Dict[str, Any]] = {
    'scenario': {'use_sim_time': False},
    'vfo_controller': {'use_sim_time': False},
    'mtv3_emulator': {'use_sim_time': False, 'clock_mode': 'system',
                      'publish_clock': False},
}


@dataclass
class GraphResult:
    """controller_state rows of one lockstep run and what it took."""

    rows: np.ndarray            # (N, len(STATE_FIELDS))
    duration: float             # simulated seconds
    wall_time: float            # wall-clock seconds of the lockstep part
    setup_time: float           # wall-clock seconds until the controller was ready
    frames_sent: int            # commands sent into the link (may include the one
    frames_lost: int            # answering the first pose after ``duration``)
    lockstep_timeouts: int
    #: the emulator's drive-rate ground truth (plant.ground_truth.TruthSummary.as_dict())
    truth: Optional[Dict[str, Any]] = None

    @property
    def trace(self) -> Dict[str, np.ndarray]:
        """One array per STATE_FIELDS name."""
        return rows_to_trace(self.rows)


class StateCollector(Node):
    """Keeps every controller_state row it receives."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('state_collector', start_parameter_services=False, **kwargs)
        self.rows: List[tuple] = []
        self.last_t = -math.inf
        self.create_subscription(Float64MultiArray, 'controller_state', self._on_state,
                                 qos.RELIABLE)

    def _on_state(self, msg: Float64MultiArray) -> None:
        row = state_from_msg(msg)
        self.rows.append(row)
        self.last_t = row[0]


def _sections(config: Union[str, FilePath]) -> Dict[str, Dict[str, Any]]:
    with open(config, encoding='utf-8') as f:
        doc = yaml.safe_load(f) or {}
    return {name: section(doc, name) for name in FORCED}


def _spin_until(executor: SingleThreadedExecutor, done: Callable[[], bool], deadline: float,
                what: str) -> None:
    while not done():
        if time.monotonic() > deadline:
            raise TimeoutError(f'lockstep graph: {what} did not happen in time')
        executor.spin_once(timeout_sec=SPIN_TIMEOUT)


def run_lockstep(config: Union[str, FilePath], duration: Optional[float] = None, *,
                 context: Optional[Context] = None, domain_id: Optional[int] = None,
                 namespace: str = '', extra_nodes: Sequence[NodeFactory] = (),
                 overrides: Optional[Mapping[str, Mapping[str, Any]]] = None,
                 timeout: Optional[float] = None, real_time: bool = False) -> GraphResult:
    """Run an experiment file through the three nodes in lockstep simulated time.

    Parameters
    ----------
    config
        Experiment parameter file (``config/experimentN.yaml``).
    duration
        Simulated seconds; default: the file's ``experiment.duration``.
    context
        An initialised rclpy Context to use; by default a new one is made (on
        ``domain_id``, or ROS_DOMAIN_ID) and shut down at the end.
    namespace
        Namespace of all nodes (the topics are relative).
    extra_nodes
        Factories ``(context, namespace) -> Node`` of nodes to run alongside, created
        before the simulated time starts.
    overrides
        ``{node name: {parameter: value}}`` on top of the file.
    timeout
        Wall-clock limit [s] (default 30 + 2 duration); TimeoutError past it.
    real_time
        Run on the wall clock instead: no /clock, the controller on its control_rate
        timer, the emulator paced by the system clock, for ``duration`` wall seconds.
    """
    experiment = load_experiment(config)  # validates the file
    T = experiment.duration if duration is None else float(duration)
    values = _sections(config)
    horizon = float(values['scenario'].get('path_horizon', 60.0))
    if math.isinf(experiment.scenario.duration) and horizon < 2.0 * (T + 1.0):
        # one Path covers the whole run: the scenario never needs to roll its window
        values['scenario']['path_horizon'] = 2.0 * (T + 1.0)
    for name, forced in (FORCED_REAL_TIME if real_time else FORCED).items():
        values[name].update(forced)
        values[name].update((overrides or {}).get(name, {}))
    own = context is None
    if own:
        context = Context()
        rclpy.init(context=context, domain_id=domain_id)
    deadline = time.monotonic() + (30.0 + 2.0 * T if timeout is None else timeout)
    executor = SingleThreadedExecutor(context=context)
    nodes: List[Node] = []

    def add(node: Node) -> Node:
        nodes.append(node)
        executor.add_node(node)
        return node

    def make(cls: type, name: str) -> Node:
        return add(cls(context=context, namespace=namespace,
                       parameter_overrides=parameter_overrides(values[name])))

    try:
        t0 = time.monotonic()
        collector = add(StateCollector(context=context, namespace=namespace))
        make(ScenarioNode, 'scenario')
        controller = make(ControllerNode, 'vfo_controller')
        for factory in extra_nodes:
            add(factory(context, namespace))
        _spin_until(executor, lambda: controller.ready, deadline,
                    'the controller receiving the reference and the obstacles')
        t1 = time.monotonic()
        emulator = make(EmulatorNode, 'mtv3_emulator')
        if real_time:
            end = time.monotonic() + T
            _spin_until(executor, lambda: time.monotonic() >= end, deadline + T,
                        f'{T:g} s of wall-clock time passing')
            kept = collector.rows
        else:
            _spin_until(executor, lambda: collector.last_t > T + TIME_EPS, deadline,
                        f'the simulated time reaching {T:g} s')
            kept = [r for r in collector.rows if r[0] <= T + TIME_EPS]
        t2 = time.monotonic()
        rows = np.array(kept, dtype=float).reshape(-1, len(STATE_FIELDS))
        link = emulator.drive.link
        return GraphResult(rows=rows, duration=T, wall_time=t2 - t1, setup_time=t1 - t0,
                           frames_sent=link.sent, frames_lost=link.lost,
                           lockstep_timeouts=emulator.lockstep_timeouts,
                           truth=emulator.drive.monitor.summary().as_dict())
    finally:
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        if own:
            rclpy.try_shutdown(context=context)
