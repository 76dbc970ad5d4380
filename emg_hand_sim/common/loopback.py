"""The middleware bound to loopback where discovery is localhost-only (pure Python).

With ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, ROS 2 Jazzy's Fast DDS layer discovers
only peers on 127.0.0.1, but adds a UDP transport of its own whose sockets bind every
interface (``0.0.0.0``): a node then listens on the machine's other addresses too, and a
misconfigured network could reach it. So before rclpy starts, :func:`bind_to_loopback`
replaces that setting by the profile the package ships (``config/fastdds_loopback.xml``:
one UDP transport whose sockets bind 127.0.0.1, discovery by unicast to 127.0.0.1's
participant ports, no multicast, no shared memory), which is localhost-only discovery
too and binds nothing else. It leaves alone a process whose discovery range is not
LOCALHOST, one given a Fast DDS profile of the user's own, and another middleware.
"""
from __future__ import annotations

import os
from typing import MutableMapping

from emg_hand_sim.common.paths import config_dir

PROFILE_NAME = "fastdds_loopback.xml"
#: Where Fast DDS (2.x, Jazzy's) reads a default profile from.
PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"
RANGE_VARIABLE = "ROS_AUTOMATIC_DISCOVERY_RANGE"


def profile_path() -> str:
    """The shipped loopback profile."""
    return str(config_dir() / PROFILE_NAME)


def bind_to_loopback(environ: MutableMapping[str, str] = os.environ) -> bool:
    """Put the loopback profile in place of the LOCALHOST range in ``environ`` (before
    rclpy is initialised); whether it did."""
    ours = profile_path()
    given = environ.get(PROFILE_VARIABLE) or environ.get("FASTDDS_DEFAULT_PROFILES_FILE")
    if (environ.get(RANGE_VARIABLE) != "LOCALHOST" or given not in (None, "", ours)
            or environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") != "rmw_fastrtps_cpp"):
        return False
    environ[PROFILE_VARIABLE] = ours
    # The profile is the localhost-only setting: the range's own transport would bind
    # every interface again.
    environ[RANGE_VARIABLE] = "SYSTEM_DEFAULT"
    environ.pop("FASTDDS_BUILTIN_TRANSPORTS", None)
    return True
