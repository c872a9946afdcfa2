"""What the launch files share: the controller as a plain node or as a managed one.

``controller_actions`` returns the launch actions that start the controller: the
``controller`` executable, or with ``lifecycle`` the ``controller_lifecycle`` executable
as a launch_ros LifecycleNode. With ``autostart`` the launch then configures it through
its lifecycle services (a ChangeState event) and activates it once configure has
succeeded (on the configuring -> inactive transition only, so a later deactivate stays
deactivated); without, the node waits unconfigured for Nav2's lifecycle_manager or
``ros2 lifecycle set``. Imported by launch files only (it needs launch and launch_ros).

``middleware_env`` is the environment the launch files give their nodes: Fast DDS's
transports (launch argument ``dds_transports``, default UDPv4). Fast DDS's shared-memory
transport, on by default, stopped every publication of a process for about 0.3 s when
other nodes joined the graph on a busy machine (docs/robustness.md, "Stalls"); loopback
UDP never did in the same runs.
"""

from __future__ import annotations

from typing import Any, Dict, List

from launch.actions import EmitEvent, RegisterEventHandler
from launch_ros.actions import LifecycleNode, Node
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
from lifecycle_msgs.msg import Transition

PACKAGE = 'vfo_avoid_ros'
#: launch argument -> (default, description): Fast DDS's builtin transports of the nodes
TRANSPORTS_ARGUMENT = {'dds_transports': (
    'UDPv4', "FASTDDS_BUILTIN_TRANSPORTS of the nodes ('': Fast DDS's default, shared memory "
    'and UDPv4; ignored under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, which forces shared '
    'memory)')}


def middleware_env(transports: str) -> Dict[str, str]:
    """Return the nodes' additional environment for ``dds_transports`` ({} for '')."""
    return {'FASTDDS_BUILTIN_TRANSPORTS': transports} if transports else {}


def _change(node: LifecycleNode, transition_id: int) -> EmitEvent:
    return EmitEvent(event=ChangeState(
        lifecycle_node_matcher=lambda action: action is node, transition_id=transition_id))


def controller_actions(lifecycle: bool, autostart: bool, **node: Any) -> List[Any]:
    """Return the actions that start the controller; ``node``: launch_ros Node arguments.

    ``node`` must name the node (``name``) and its ``namespace``: a LifecycleNode needs
    both.
    """
    if not lifecycle:
        return [Node(package=PACKAGE, executable='controller', **node)]
    managed = LifecycleNode(package=PACKAGE, executable='controller_lifecycle', **node)
    if not autostart:
        return [managed]
    activate = RegisterEventHandler(OnStateTransition(
        target_lifecycle_node=managed, start_state='configuring', goal_state='inactive',
        entities=[_change(managed, Transition.TRANSITION_ACTIVATE)]))
    return [activate, managed, _change(managed, Transition.TRANSITION_CONFIGURE)]
