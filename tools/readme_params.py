"""Print the README's parameter tables from the nodes' parameter specifications.

    tools/bootstrap.sh python tools/readme_params.py
"""
import importlib
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from emg_hand_sim.common.params import markdown_table  # noqa: E402

NODES = {
    "emg_source": "emg_hand_sim.nodes.emg_source",
    "emg_features": "emg_classifier.nodes.emg_features",
    "emg_replay": "emg_hand_sim.nodes.emg_replay",
    "bag_recorder": "emg_hand_sim.nodes.bag_recorder",
    "emg_classifier": "emg_classifier.nodes.emg_classifier",
    "hand_sim": "emg_hand_sim.nodes.hand_sim",
    "grasp_controller": "grasp_controller.nodes.grasp_controller",
}


def main():
    for node, module in NODES.items():
        specs = importlib.import_module(module).PARAMS
        print(f"#### `{node}`\n")
        print(markdown_table(specs))
        print()


if __name__ == "__main__":
    main()
