"""The code style, as ROS packages check it (ament_flake8's settings in setup.cfg): flake8
with pyflakes, pycodestyle and the docstring checks (flake8-docstrings), clean over the
whole tree."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_flake8_and_docstrings_clean():
    r = subprocess.run([sys.executable, "-m", "flake8", "--no-show-source", "."], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"flake8 found:\n{r.stdout[-6000:]}{r.stderr[-2000:]}"


def test_flake8_checks_docstrings():
    # The docstring plugin is loaded: a file with a docstring flake8 must reject fails.
    bad = "def f():\n    '''two\n    lines'''  \n"
    r = subprocess.run([sys.executable, "-m", "flake8", "--stdin-display-name", "x.py",
                        "-"], cwd=ROOT, input=bad, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode != 0 and ": D" in r.stdout, r.stdout + r.stderr


def test_no_core_function_over_60_lines():
    # One thing per function: the core's (and the nodes') functions stay short.
    import ast
    long = []
    for package in ("emg_hand_sim", "emg_classifier", "grasp_controller"):
        for f in sorted((ROOT / package).rglob("*.py")):
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    lines = node.end_lineno - node.lineno + 1
                    if lines > 60:
                        long.append(f"{f.relative_to(ROOT)}:{node.lineno} {node.name} {lines}")
    assert not long, long
