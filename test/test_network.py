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
