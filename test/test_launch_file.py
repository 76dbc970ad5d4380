"""The launch file (not runnable here: no launch / launch_ros among the wheels) names only
executables and parameter files that the install has, the same as the main job's."""
import ast

from harness import ROOT, executable, share


def launch_nodes():
    tree = ast.parse((ROOT / "launch" / "myo_hand.launch.py").read_text())
    for node in ast.walk(tree):
        named = isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "NODES"
                                                     for t in node.targets)
        if named:
            return ast.literal_eval(node.value)
    raise AssertionError("no NODES list in the launch file")


def test_every_executable_and_file_named_is_installed():
    nodes = launch_nodes()
    assert len(nodes) >= 5
    for exe, params, extra in nodes:
        assert executable(exe).exists(), exe
        assert share("config", params).is_file(), params
        assert isinstance(extra, dict)
    assert share("launch", "myo_hand.launch.py").is_file()


def test_launch_file_starts_the_main_jobs_nodes():
    from emg_hand_sim.system.demo import NODES as DEMO_NODES
    launched = {exe for exe, _, _ in launch_nodes()}
    # The main job adds only the recorder (on a ROS install: ros2 bag record -a).
    assert launched == set(DEMO_NODES) - {"bag_recorder"}
