"""Write docs/parameters.md from the nodes' parameter specifications (a test checks that
the file is what this writes)::

    tools/bootstrap.sh python tools/docs_params.py
"""
import importlib
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from emg_hand_sim.common.params import markdown_table  # noqa: E402

NODES = {
    "emg_source": "emg_hand_sim.nodes.emg_source",
    "emg_features": "emg_classifier.nodes.emg_features",
    "emg_replay": "emg_hand_sim.nodes.emg_replay",
    "emg_brainflow": "emg_hand_sim.nodes.emg_brainflow",
    "intent_keyboard": "emg_hand_sim.nodes.intent_keyboard",
    "bag_recorder": "emg_hand_sim.nodes.bag_recorder",
    "emg_classifier": "emg_classifier.nodes.emg_classifier",
    "hand_sim": "emg_hand_sim.nodes.hand_sim",
    "grasp_controller": "grasp_controller.nodes.grasp_controller",
    "task_player": "emg_hand_sim.nodes.task_player",
}

HEAD = """# Node parameters

Every parameter is declared read-only with its range; a bad value stops the node at
start-up with exit code 2 and a message naming the parameter and its accepted range, and
so does a value given for a parameter the node does not have (a misspelt name). Paths a
node writes to, when relative, stay inside the working folder. Defaults live in
`config/<node>.yaml` (checked against the code by the tests). This file is written by
`tools/docs_params.py` from the nodes' specifications.
"""


def text() -> str:
    """The whole of docs/parameters.md."""
    parts = [HEAD]
    for node, module in NODES.items():
        specs = importlib.import_module(module).PARAMS
        parts.append(f"## `{node}`\n\n{markdown_table(specs)}\n")
    return "\n".join(parts)


def main():
    (ROOT / "docs" / "parameters.md").write_text(text())


if __name__ == "__main__":
    main()
