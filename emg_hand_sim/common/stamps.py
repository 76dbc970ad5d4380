"""Conversion between ROS stamps (``builtin_interfaces/Time``) and seconds (pure Python)."""
from __future__ import annotations


def stamp_to_sec(stamp) -> float:
    """Seconds [s] of a ``builtin_interfaces/Time`` (or any object with sec, nanosec)."""
    return stamp.sec + stamp.nanosec * 1e-9


def header_sec(header) -> float:
    """Seconds [s] of a ``std_msgs/Header``'s stamp."""
    return stamp_to_sec(header.stamp)


def sec_to_stamp(t: float, stamp_type):
    """A ``stamp_type`` (``builtin_interfaces/Time`` or a rosbags equivalent) for ``t`` s,
    rounded to the nanosecond."""
    ns = int(round(t * 1e9))
    return stamp_type(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
