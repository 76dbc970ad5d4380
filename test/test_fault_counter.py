"""make faults' table and count (conftest.pytest_terminal_summary), on a suite of its own:
a test that survives, one that passes and then fails its teardown, and a file that fails
to import (make faults goes on past it: --continue-on-collection-errors). Each counts
once; the count is printed with -m faults and not otherwise."""
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

CONFTEST = f"""
import importlib.util
_spec = importlib.util.spec_from_file_location("suite_conftest", {str(HERE / "conftest.py")!r})
_ours = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_ours)
pytest_terminal_summary = _ours.pytest_terminal_summary
"""
SUITE = {
    "test_good.py": "import pytest\n\n\n@pytest.mark.faults\ndef test_survives():\n"
                    "    assert True\n",
    "test_teardown.py": "import pytest\n\n\n@pytest.fixture\ndef broken():\n    yield\n"
                        "    raise RuntimeError('teardown')\n\n\n@pytest.mark.faults\n"
                        "def test_passes_then_errors(broken):\n    assert True\n",
    "test_import.py": "import no_such_module  # noqa: F401\n",
}


def run_suite(tmp_path, markexpr):
    (tmp_path / "conftest.py").write_text(CONFTEST)
    (tmp_path / "pytest.ini").write_text("[pytest]\nmarkers =\n    faults: a fault\n")
    for name, text in SUITE.items():
        (tmp_path / name).write_text(text)
    return subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider",
                           "--continue-on-collection-errors", "-m", markexpr, str(tmp_path)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)


def test_each_fault_test_counts_once_and_an_import_error_is_not_survived(tmp_path):
    out = run_suite(tmp_path, "faults").stdout
    assert "INTERNALERROR" not in out, out
    assert [line for line in out.splitlines() if line.startswith("faults_survived")] == \
        ["faults_survived: 1/3"], out
    table = out.split("tried\n", 1)[1].split("faults_survived")[0]
    rows = [line.split()[:2] for line in table.splitlines()]
    assert sorted(rows) == [["test_import.py", "error"],
                            ["test_passes_then_errors", "error"], ["test_survives", "survived"]]


def test_no_count_is_printed_without_the_fault_suite(tmp_path):
    for markexpr in ("not faults", "not slow"):        # the latter: make test's
        out = run_suite(tmp_path, markexpr).stdout
        assert "faults_survived" not in out and "INTERNALERROR" not in out, out
