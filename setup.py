"""Plain-Python install of the pure-Python core: ``pip install -e .``.

This installs the three packages (signal processing, classifier, state machine, hand
model) for use without ROS. The ROS build (``colcon build``) does not use this file: it
installs the same packages through CMakeLists.txt (``ament_python_install_package``),
with the node executables of setup.cfg in ``lib/myo_hand``.
"""
from setuptools import find_packages, setup

setup(
    name="myo_hand",
    version="0.1.0",
    description="Simulated myoelectric hand prosthesis and EMG pipeline (Peerdeman et al.)",
    license="Apache-2.0",
    python_requires=">=3.10",
    packages=find_packages(include=["emg_hand_sim*", "emg_classifier*",
                                    "grasp_controller*"]),
    install_requires=["numpy>=1.24", "scipy>=1.10", "PyYAML>=6", "PyWavelets>=1.4",
                      "pybullet>=3.2", "numba>=0.58", "matplotlib>=3.7", "rosbags>=0.10",
                      "mcap>=1.2", "brainflow>=5.12"],
)
