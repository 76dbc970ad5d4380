"""The whole graph of the main job on a ROS 2 Jazzy install:

    ros2 launch myo_hand myo_hand.launch.py          # then, to record:  ros2 bag record -a -s mcap

The same nodes and parameter files as `make demo` (emg_hand_sim/system/demo.py), on
simulated time from hand_sim's /clock where a node keeps time (source, controller). Kept a
plain list so that test/test_launch_file.py can check that every executable and file it
names is installed.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch_ros.actions import Node

PACKAGE = "myo_hand"

# (executable, parameter file in config/, extra parameters)
NODES = [
    ("hand_sim", "hand_sim.yaml", {}),
    # The features node needs no clock: it stamps its output with the EMG's stamps. The
    # classifier judges each window's age on its clock (stale_after).
    ("emg_features", "emg_features.yaml", {}),
    ("emg_classifier", "emg_classifier.yaml", {"use_sim_time": True}),
    ("grasp_controller", "grasp_controller.yaml", {"use_sim_time": True}),
    # The scenario starts 3 s (one discovery announcement period) after the source sees
    # its subscriber: the other nodes may find each other that late
    # (docs/realtime_and_discovery.md); the main job waits for their logs' link lines.
    ("emg_source", "emg_source.yaml", {"use_sim_time": True, "exit_when_done": False,
                                       "wait_for_subscribers": 1, "start_delay": 3.0}),
]


def generate_launch_description():
    config = os.path.join(get_package_share_directory(PACKAGE), "config")
    return LaunchDescription([
        Node(package=PACKAGE, executable=exe, name=exe, output="screen",
             parameters=[os.path.join(config, params), extra])
        for exe, params, extra in NODES
    ])
