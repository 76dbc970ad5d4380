"""The suite proves that nothing leaves loopback: `make test` runs it in a network
namespace with only loopback up where the system permits it (tools/netns.sh)."""
import os
import subprocess

import pytest


@pytest.mark.skipif(os.environ.get("MYO_HAND_NETNS") != "1",
                    reason="not in a network namespace (tools/netns.sh says why)")
def test_only_loopback_is_up():
    out = subprocess.run(["ip", "-o", "addr"], capture_output=True, text=True,
                         check=True).stdout
    addresses = [line.split()[3] for line in out.splitlines()]
    assert addresses and set(addresses) <= {"127.0.0.1/8", "::1/128"}, addresses


def test_localhost_discovery_becomes_the_shipped_loopback_profile():
    from emg_hand_sim.common.loopback import PROFILE_VARIABLE, bind_to_loopback, profile_path
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
    assert bind_to_loopback(env) and env == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT",
                                             PROFILE_VARIABLE: profile_path()}
    assert os.path.isfile(profile_path())
    again = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", PROFILE_VARIABLE: profile_path()}
    assert bind_to_loopback(again)               # a child of a process that applied it
    for left in ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, {},
                 {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", PROFILE_VARIABLE: "/my.xml"},
                 {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
                  "RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}):
        before = dict(left)
        assert not bind_to_loopback(left) and left == before


def sockets_of(pids) -> list[str]:
    """The local address of every UDP and TCP socket that a process of ``pids`` holds
    open for receiving (ss -tuln)."""
    out = subprocess.run(["ss", "-tulnpH"], capture_output=True, text=True,
                         check=True).stdout
    return [line.split()[4] for line in out.splitlines()
            if any(f"pid={pid}," in line for pid in pids)]


def on_loopback(address: str) -> bool:
    """Whether a socket's local address is a loopback address (not a wildcard)."""
    host = address.rsplit(":", 1)[0].strip("[]")
    return host == "::1" or host.startswith("127.")


@pytest.mark.faults
def test_no_node_binds_an_address_but_loopback(graph, ros_node):
    from emg_hand_sim.common.discovery import linked
    from harness import share, wait_linked
    from myo_hand.msg import EmgRaw
    pub = ros_node.create_publisher(EmgRaw, "/emg/raw", 10)     # this process's own sockets
    sim = graph.start("hand_sim", params_files=[share("config", "hand_sim.yaml")])
    ctl = graph.start("grasp_controller",
                      params_files=[share("config", "grasp_controller.yaml")])
    fe = graph.start("emg_features", params_files=[share("config", "emg_features.yaml")])
    wait_linked(ros_node, sim, linked("hand_sim"), procs=graph.procs)
    wait_linked(ros_node, fe, linked("emg_features"), procs=graph.procs)
    pids = [p.popen.pid for p in graph.procs] + [os.getpid()]
    sockets = sockets_of(pids)
    assert len(sockets) >= 3 * len(pids), sockets        # each process's own, seen
    assert all(on_loopback(a) for a in sockets), [a for a in sockets if not on_loopback(a)]
    assert pub.get_subscription_count() == 1 and ctl.alive()
