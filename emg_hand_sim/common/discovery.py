"""Input links as a node's log reports them (pure Python, no rclpy).

Discovery between processes started together takes from milliseconds to seconds: two
processes can each have found the rest of the graph and not yet each other (seen:
hand_sim and grasp_controller linked 2.3-2.8 s after the controller had its sensing
vectors, 1 run in 5 on a loaded machine, until the middleware's next periodic
announcement), and a third process's view of the graph does not show that. So every
subscribing node logs, from its own side, each change in the number of publishers its
subscription takes messages from (checked 4 times a second), one line per change::

    input /hand/actuator_command: 1 publisher(s) matched

and whoever starts a graph (the main job, the tests) waits for these lines before it
starts a scenario. :func:`input_links` reads them back.
"""
from __future__ import annotations

import re

LINK_LINE = "input {topic}: {count} publisher(s) matched"

#: Each node's inputs that these lines report, as the node resolves them by default: what a
#: graph's starter waits for (one publisher each).
INPUTS = {
    "emg_features": ("/emg/raw",),
    "emg_classifier": ("/emg/features",),
    "grasp_controller": ("/sensing_vector", "/joint_states", "/hand/contacts", "/object/pose"),
    "hand_sim": ("/hand/actuator_command",),
    "task_player": ("/grasp_controller/state", "/object/pose", "/hand/contacts",
                    "/hand/base_pose", "/emg/intent"),
}


def linked(node: str, count: int = 1) -> dict[str, int]:
    """``{topic: count}`` over the node's :data:`INPUTS`, for :func:`missing_links`."""
    return {t: count for t in INPUTS[node]}


_LINK_RE = re.compile(r"input (\S+): (\d+) publisher\(s\) matched")


def link_line(topic: str, count: int) -> str:
    return LINK_LINE.format(topic=topic, count=count)


def input_links(log_text: str) -> dict[str, int]:
    """Topic -> publishers matched now (the last line per topic) in a node's log."""
    out = {}
    for m in _LINK_RE.finditer(log_text):
        out[m.group(1)] = int(m.group(2))
    return out


def missing_links(log_text: str, wanted: dict[str, int]) -> dict[str, int]:
    """The wanted links (topic -> at least this many publishers) the log does not show
    yet, with the count it shows (0 when none)."""
    have = input_links(log_text)
    return {t: have.get(t, 0) for t, n in wanted.items() if have.get(t, 0) < n}
