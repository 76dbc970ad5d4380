"""Bad files given to the installed nodes and commands: a grasp library that is not YAML or
names a joint the hand lacks, a CSV of samples that is not numbers, a truncated CSV in a
calibration folder. Each is one line naming the file, exit code 2, never a traceback (the
model, parameters and bag files have theirs in test_classifier_node, test_emg_nodes and
test_replay)."""
import subprocess

import pytest

from harness import executable, share

pytestmark = pytest.mark.faults


def said_once(out: str, path) -> str:
    """The one line of ours in a process's output that names ``path``."""
    assert "Traceback" not in out, out
    lines = [ln for ln in out.splitlines() if "[myo_hand]" in ln or ln.startswith("emg-train")]
    assert len(lines) == 1 and str(path) in lines[0], out
    return lines[0]


@pytest.mark.parametrize("text, what", [
    ("lateral: {preshape: [1, 2\n", "cannot read grasp library"),
    ("lateral:\n  preshape: {pinky_abd: 0.1}\n", "pinky_abd"),
], ids=["not YAML", "an unknown joint"])
def test_a_bad_grasp_library_stops_the_controller(graph, tmp_path, text, what):
    bad = tmp_path / "grasps.yaml"
    bad.write_text(text)
    ctl = graph.start("grasp_controller",
                      params_files=[share("config", "grasp_controller.yaml")],
                      params={"grasp_file": str(bad)})
    assert ctl.wait_exit(30) == 2
    assert what in said_once(ctl.output(), bad)


def test_a_csv_that_is_not_numbers_stops_the_replay(graph, tmp_path):
    bad = tmp_path / "session.csv"
    bad.write_text("0.1,0.2\n0.3,volts\n")
    rep = graph.start("emg_replay", params={"source": str(bad), "sample_rate": 1000.0},
                      node_name="emg_replay")
    assert rep.wait_exit(30) == 2
    assert "not a numeric CSV" in said_once(rep.output(), bad)


def test_a_truncated_csv_in_a_calibration_folder_stops_emg_train(tmp_path):
    folder = tmp_path / "calibration"
    folder.mkdir()
    (folder / "rest_0.csv").write_text("0.1,0.2\n0.3,0.4\n")
    (folder / "hand_open_0.csv").write_text("0.1,0.2\n0.3,")
    r = subprocess.run([str(executable("emg-train")), "csv", str(folder), "--sample-rate",
                        "1000", "--out", str(tmp_path / "m.json")], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    said_once(r.stderr, folder)
