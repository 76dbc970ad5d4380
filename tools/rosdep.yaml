# rosdep keys that package.xml uses and ros/rosdistro's rosdep/python.yaml did not define
# when checked (python3-pybullet-pip, python3-numpy, python3-scipy, python3-yaml,
# python3-matplotlib, python3-sklearn, python3-hypothesis and python3-pytest are defined
# there), or defined only for other platforms: python3-numba has Ubuntu bionic and focal
# only, not noble (24.04, Jazzy's). Add this file to rosdep's sources (docs/running.md, "On
# a ROS 2 Jazzy install").
python3-numba:
  debian: [python3-numba]
  fedora: [python3-numba]
  ubuntu: [python3-numba]
python3-pywt:
  debian: [python3-pywt]
  fedora: [python3-pywavelets]
  ubuntu: [python3-pywt]
python3-rosbags-pip:
  debian:
    pip:
      packages: [rosbags]
  fedora:
    pip:
      packages: [rosbags]
  ubuntu:
    pip:
      packages: [rosbags]
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  fedora:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-ray-pip:
  debian:
    pip:
      packages: [ray]
  fedora:
    pip:
      packages: [ray]
  ubuntu:
    pip:
      packages: [ray]
python3-pyarrow-pip:
  debian:
    pip:
      packages: [pyarrow]
  fedora:
    pip:
      packages: [pyarrow]
  ubuntu:
    pip:
      packages: [pyarrow]
python3-tqdm-pip:
  debian:
    pip:
      packages: [tqdm]
  fedora:
    pip:
      packages: [tqdm]
  ubuntu:
    pip:
      packages: [tqdm]
python3-brainflow-pip:
  debian:
    pip:
      packages: [brainflow]
  fedora:
    pip:
      packages: [brainflow]
  ubuntu:
    pip:
      packages: [brainflow]
