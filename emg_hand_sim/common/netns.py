"""A network namespace of the process's own, with only loopback up: where a program
starts something that may talk beyond 127.0.0.1 / ::1 even when told not to (a local Ray
instance does, between its own processes, over the machine's address), it runs again
inside one, where the system permits it (root, or unprivileged user namespaces), so
that nothing it starts can send traffic off the machine. Elsewhere (a user's own
machine without the permission) it runs as it is. ``tools/netns.sh`` is the same for
shell commands; ``MYO_HAND_NETNS=1`` marks a process inside, ``MYO_HAND_NO_NETNS=1``
turns it off.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

INSIDE = "MYO_HAND_NETNS"
OPT_OUT = "MYO_HAND_NO_NETNS"
_LOOPBACK_UP = 'ip link set lo up && exec "$@"'


def inside() -> bool:
    """Whether this process runs in such a namespace (or was told not to use one)."""
    return os.environ.get(INSIDE) == "1" or os.environ.get(OPT_OUT) == "1"


def permitted() -> bool:
    """Whether this system lets the process create a network namespace."""
    if not (shutil.which("unshare") and shutil.which("ip")):
        return False
    return subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode == 0


def command(argv: list) -> list:
    """``argv`` as run in a new network namespace with only loopback up."""
    return ["unshare", "-n", "env", f"{INSIDE}=1", "bash", "-c", _LOOPBACK_UP, "netns",
            *argv]


def run_isolated(argv: list) -> None:
    """Replace this process by ``argv`` in a namespace of its own, unless it is already
    inside one or the system does not permit it (then return, saying so on stderr)."""
    if inside():
        return
    if not permitted():
        print("[netns] network namespaces are not permitted here: running with the "
              "host's network", file=sys.stderr)
        return
    print("[netns] running in a network namespace with only loopback up", file=sys.stderr)
    sys.stderr.flush()
    sys.stdout.flush()
    os.execvp("unshare", command(argv))
