"""What a node created since a moment (subscriptions, publishers, timers): released together.

A lifecycle node creates its topics and timers in on_configure and must destroy exactly
those in on_cleanup (its lifecycle services and parameter services stay). ``NodeEntities``
notes what the node holds when it is made and, on ``release``, destroys what came since,
whichever collaborator created it: a new collaborator needs no release code of its own.
"""

from __future__ import annotations

from typing import Any, Dict, List, Set

from rclpy.node import Node

#: the node's entity lists and the method that destroys one of each
KINDS = (('subscriptions', 'destroy_subscription'), ('publishers', 'destroy_publisher'),
         ('timers', 'destroy_timer'), ('clients', 'destroy_client'),
         ('services', 'destroy_service'), ('guards', 'destroy_guard_condition'))


def _held(node: Node, kind: str) -> List[Any]:
    return list(getattr(node, kind))


class NodeEntities:
    """The entities ``node`` creates from now on; ``release`` destroys them."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self._before: Dict[str, Set[int]] = {
            kind: {id(e) for e in _held(node, kind)}
            for kind in [k for k, _ in KINDS] + ['waitables']}

    def created(self, kind: str) -> List[Any]:
        """Return the entities of ``kind`` ('subscriptions', 'timers', ...) created since."""
        return [e for e in _held(self._node, kind) if id(e) not in self._before[kind]]

    def release(self) -> int:
        """Destroy what was created since; return how many entities that was.

        Waitables left once the rest is gone (an action server) are destroyed too.
        """
        released = 0
        for kind, destroy in KINDS:
            for entity in self.created(kind):
                getattr(self._node, destroy)(entity)
                released += 1
        for waitable in self.created('waitables'):
            destroy = getattr(waitable, 'destroy', None)
            if destroy is not None:
                destroy()
            if waitable in _held(self._node, 'waitables'):
                self._node.remove_waitable(waitable)
            released += 1
        return released
