"""Without nav2_msgs the controller runs as before, with no FollowPath server."""

from __future__ import annotations

from vfo_avoid_ros.nodes import follow_path
from vfo_avoid_ros.nodes.controller import ControllerNode


def test_without_nav2_msgs_there_is_no_server_and_the_node_runs(h, monkeypatch):
    monkeypatch.setattr(follow_path, 'FollowPath', None)
    node = h.add(ControllerNode)
    assert node.follow_path is None
    assert not any(name.endswith('follow_path/_action/send_goal')
                   for name, _ in node.get_service_names_and_types())
    assert node.get_parameter('follow_path_action').value == 'follow_path'
