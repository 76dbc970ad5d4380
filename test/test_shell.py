"""The shell that ``tools/bootstrap.sh bash`` gives runs the package's commands by name,
as the README and the docs tell a user to."""
import os
import subprocess

import pytest

from harness import ROOT


@pytest.mark.parametrize("command", ["emg-train", "hand-eval", "hand-render", "bag-recover"])
def test_the_shell_of_the_bootstrap_runs_the_commands_by_name(command):
    env = {**os.environ, "MYO_HAND_SKIP_BUILD": "1"}
    run = subprocess.run([str(ROOT / "tools" / "bootstrap.sh"), "bash", "-c",
                          f"{command} --help"], capture_output=True, text=True, timeout=120,
                         env=env, cwd="/")
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert "usage:" in run.stdout.lower(), run.stdout[-2000:]
