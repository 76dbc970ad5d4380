"""The input-link lines of the nodes' logs (emg_hand_sim.common.discovery), as the main job
and the tests read them back."""
from emg_hand_sim.common.discovery import input_links, link_line, missing_links

LOG = "\n".join([
    "[INFO] [1.0] [grasp_controller]: grasps lateral, tripod from /x/grasps.yaml",
    "[INFO] [1.1] [grasp_controller]: " + link_line("/sensing_vector", 1),
    "[INFO] [1.2] [grasp_controller]: " + link_line("/joint_states", 1),
    "[INFO] [3.9] [grasp_controller]: " + link_line("/sensing_vector", 2),
    "[INFO] [4.0] [grasp_controller]: " + link_line("/joint_states", 0),
])


def test_the_last_line_per_topic_is_the_link_now():
    assert input_links(LOG) == {"/sensing_vector": 2, "/joint_states": 0}
    assert input_links("no such lines") == {}


def test_missing_links_names_what_is_short_with_what_is_seen():
    assert missing_links(LOG, {"/sensing_vector": 2}) == {}
    assert missing_links(LOG, {"/sensing_vector": 3, "/joint_states": 1, "/object/pose": 1}) == {
        "/sensing_vector": 2, "/joint_states": 0, "/object/pose": 0}


def test_every_nodes_inputs_are_documented():
    from pathlib import Path
    from emg_hand_sim.common.discovery import INPUTS, linked
    doc = Path(__file__).resolve().parents[1] / "docs" / "realtime_and_discovery.md"
    text = " ".join(doc.read_text().split())            # the paragraph wraps
    for node, topics in INPUTS.items():
        assert f"`{node}`: " + ", ".join(f"`{t}`" for t in topics) in text, node
    assert linked("grasp_controller", 2) == {t: 2 for t in INPUTS["grasp_controller"]}
