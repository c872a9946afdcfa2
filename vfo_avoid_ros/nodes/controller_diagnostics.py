"""The controller node's diagnostics: the values it reports and their /diagnostics topic.

``status_values`` gathers the values from the node's collaborators (the node's
``status()``); ``ControllerDiagnostics`` publishes them every ``diagnostics_period`` on
the steady clock as diagnostic_msgs/DiagnosticArray (nodes.controller_status turns them
into statuses), counted as the node's diagnostics activity (nodes.activity).
"""

from __future__ import annotations

from collections import Counter
import math
import time
from typing import Any, Callable, Dict, Mapping, Sequence

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock
from rclpy.node import Node
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.scene import SceneIssue
from vfo_avoid_ros.conversion.messages import diagnostic_array
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.activity import Activity, ActivityLog
from vfo_avoid_ros.nodes.command_outputs import CommandOutputs
from vfo_avoid_ros.nodes.command_spacing import CommandSpacing
from vfo_avoid_ros.nodes.controller_status import (
    controller_statuses,
    flags,
    severity_of,
    state_name,
)
from vfo_avoid_ros.nodes.loop_stats import LoopStatistics
from vfo_avoid_ros.nodes.pose_intake import PoseIntake
from vfo_avoid_ros.nodes.progress_watch import ProgressWatch
from vfo_avoid_ros.nodes.slow_inputs import SlowInputs


def refused_counts(inputs: SlowInputs, intake: PoseIntake) -> Counter:
    """Return the refused messages per input topic ('pose', 'reference', 'obstacles')."""
    refused = Counter(inputs.refused)
    if intake.refused:
        refused['pose'] = intake.refused
    return refused


def status_values(now: float, pose_timeout: float, period: float, *,
                  outputs: CommandOutputs, inputs: SlowInputs, intake: PoseIntake,
                  stats: LoopStatistics, controller: VfoController, progress: ProgressWatch,
                  spacing: CommandSpacing) -> Dict[str, Any]:
    """Return the controller's state as the diagnostics report it (plain values).

    ``now``: node-clock time [s]; ``period``: the diagnostics period, the rates' window.
    """
    last = outputs.last
    reference = inputs.reference
    return {
        'state': state_name(last),
        'stop_reason': '' if last is None else last.reason_text,
        'severity': severity_of(last),
        **flags(last),
        'pose_age_s': intake.age(now),
        **stats.rates(time.monotonic(), period),
        'pose_timeout_s': pose_timeout,
        'obstacles': len(controller.obstacles),
        'reference_s': math.nan if reference is None else reference.duration,
        'refused': dict(refused_counts(inputs, intake)),
        'guard_interventions': outputs.guard_interventions,
        'scene_issues': len(inputs.scene_issues),
        **progress.values(),
        'commands_deferred': spacing.deferred,
        **inputs.timing.values(),
    }


class ControllerDiagnostics:
    """The /diagnostics publisher of a controller node and its timer."""

    def __init__(self, node: Node, period: float, steady: Clock, activity: ActivityLog,
                 status: Callable[[], Mapping[str, Any]], pose_topic: str,
                 scene_issues: Callable[[], Sequence[SceneIssue]]) -> None:
        """Publish every ``period`` s of ``steady`` time.

        ``status``: the values (``status_values``); ``scene_issues``: the scene checks'
        findings in force.
        """
        self._node, self._activity, self._status = node, activity, status
        self._pose_topic, self._scene_issues = pose_topic, scene_issues
        self._publisher = node.create_publisher(DiagnosticArray, '/diagnostics',
                                                qos.RELIABLE, event_callbacks=qos.no_events())
        node.create_timer(period, self.publish, clock=steady)

    def publish(self) -> None:
        """Publish the statuses now."""
        with self._activity.doing(Activity.DIAGNOSTICS):
            statuses = controller_statuses(self._node.get_fully_qualified_name(),
                                           self._status(), self._pose_topic,
                                           self._scene_issues())
            self._publisher.publish(diagnostic_array(
                self._node.get_clock().now().nanoseconds, statuses))
