"""``controller_lifecycle`` executable: the controller as a managed (lifecycle) node.

The same node as ``controller`` (nodes.controller.ControllerNode: the same collaborators,
the same step), under rclpy.lifecycle's state machine, as Nav2's servers are:

``configure``   declares and checks the parameters (an invalid one: the transition fails
                and says why) and creates the subscriptions, publishers, timers and the
                input thread (the input process starts with the first input); the
                outputs are silent and no control step runs
``activate``    commands go out: a control step per pose or tick, as ``controller``
``deactivate``  one exact zero command (waited for, as at Ctrl-C), then silence; a
                FollowPath goal being followed is aborted (nodes.follow_path) and new
                goals are rejected until activate
``cleanup``     destroys what configure created and stops the input thread and process;
                the parameters stay declared with their values
``shutdown``    from every state: a zero command if active, then as cleanup

A separate executable, not a parameter of ``controller``: the node's class must be known
before it exists, and a parameter is read only once it does. ``autostart: true``
configures and activates at start (no lifecycle manager); else the lifecycle services
(``~/change_state``, ``~/get_state``) drive it: Nav2's lifecycle_manager, launch_ros's
LifecycleNode with ChangeState events (``launch/robot.launch.py lifecycle:=true``) or
``ros2 lifecycle set /vfo_controller configure``.
"""

from __future__ import annotations

import sys
from typing import Any, List, Optional

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from vfo_avoid_ros.config.nodes import LifecycleParams
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.controller import ControllerNode, NODE_NAME, SWITCH_INTERVAL
from vfo_avoid_ros.nodes.node_entities import NodeEntities
from vfo_avoid_ros.nodes.params import ParameterSet
from vfo_avoid_ros.nodes.pose_intake import ReceivedPose
from vfo_avoid_ros.nodes.runtime import run_node

SUCCESS = TransitionCallbackReturn.SUCCESS
FAILURE = TransitionCallbackReturn.FAILURE


class LifecycleControllerNode(ControllerNode, LifecycleNode):
    """ControllerNode whose wiring is made in on_configure and released in on_cleanup.

    ``configured``: what configure created (None: unconfigured).
    """

    def __init__(self, *, realtime: bool = False, **kwargs: Any) -> None:
        """``realtime``: take realtime_priority on the thread that configures (main())."""
        LifecycleNode.__init__(self, NODE_NAME, **kwargs)   # not ControllerNode's wiring
        qos.quiet_parameter_events(self)
        self._realtime = realtime
        self.configured: Optional[NodeEntities] = None
        self.lifecycle_params = ParameterSet(self, LifecycleParams)
        if self.lifecycle_params.value.autostart and self.trigger_configure() == SUCCESS:
            self.trigger_activate()

    @property
    def active(self) -> bool:
        """Tell whether commands go out (the active state)."""
        return self.configured is not None and self.outputs.enabled

    # -- transitions --------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        entities = NodeEntities(self)
        try:
            self.wire()
        except ValueError as err:   # an invalid parameter (nodes.params.ParameterSet)
            self.get_logger().error(f'configure failed: {err}')
            self._release(entities)
            return FAILURE
        self.outputs.enabled = False
        self.configured = entities
        if self._realtime:
            self.take_realtime_priority()
        self.get_logger().info('configured: inactive, no commands until activated')
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.outputs.enabled = True
        self.get_logger().info('active: commands on')
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._silence()
        self.get_logger().info('inactive: zero command sent, outputs silent')
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release(self.configured)
        self.get_logger().info('cleaned up: unconfigured')
        return SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.configured is not None:
            self._silence()
            self._release(self.configured)
        self.get_logger().info(f'shut down from {state.label}')
        return SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.configured is not None:
            self._silence()
            self._release(self.configured)
        return SUCCESS

    # -- what the transitions share -----------------------------------------------------
    def _silence(self) -> None:
        """Send one zero command (if active), keep the outputs silent, abort FollowPath."""
        ControllerNode.on_exit(self)
        self.outputs.enabled = False
        if self.follow_path is not None:
            self.follow_path.deactivate()

    def _release(self, entities: NodeEntities) -> None:
        """Stop the inputs, drop the parameter callbacks, destroy what configure created."""
        inputs = getattr(self, 'inputs', None)
        if inputs is not None:
            inputs.stop()
        for name in ('params', 'node_params'):
            parameters = self.__dict__.pop(name, None)
            if parameters is not None:
                parameters.release()
        entities.release()
        self.configured = None

    def _control(self, pose: Optional[ReceivedPose]) -> None:
        """Step only while active: an inactive node runs no law (poses are still taken)."""
        if self.outputs.enabled:
            super()._control(pose)

    # -- the end ------------------------------------------------------------------------
    def on_exit(self) -> None:
        """Stop the robot if active; called by main() before the node is destroyed."""
        if self.configured is not None:
            ControllerNode.on_exit(self)

    def destroy_node(self) -> None:
        """Release what configure created, then destroy the node."""
        if self.configured is not None:
            self._release(self.configured)
        LifecycleNode.destroy_node(self)


def main(args: Optional[List[str]] = None) -> int:
    """Entry point of the ``controller_lifecycle`` executable."""
    sys.setswitchinterval(SWITCH_INTERVAL)
    return run_node(lambda: LifecycleControllerNode(realtime=True), args)


if __name__ == '__main__':
    raise SystemExit(main())
