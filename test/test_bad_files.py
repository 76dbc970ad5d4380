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
    ("lateral: {preshape: [1, 2\n", "is not YAML"),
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


def only_line(out: str, *names) -> str:
    """The one line a process said that is not INFO, naming each of ``names``: a bad file
    or path is one line, never a traceback nor a message over several lines."""
    assert "Traceback" not in out, out
    said = [ln for ln in out.splitlines() if ln.strip() and not ln.startswith(
        ("[INFO]", "pybullet build time"))]       # PyBullet's banner at its import
    assert len(said) == 1, out
    for name in names:
        assert str(name) in said[0], (name, said[0])
    return said[0]


#: Bytes that are not UTF-8 (a Latin-1 'é' and a stray continuation byte).
NOT_UTF8 = b"# caf\xe9 \x80\n"


def not_utf8(path, text: str):
    path.write_bytes(NOT_UTF8 + text.encode())
    return path


@pytest.mark.parametrize("node, param, name, text", [
    ("grasp_controller", "grasp_file", "grasps.yaml", "lateral: {}\n"),
    ("emg_classifier", "model_file", "model.json", "{}\n"),
    ("emg_source", "scenario_file", "scenario.yaml", "steps: []\n"),
], ids=["grasp library", "model", "scenario"])
def test_a_start_up_file_that_is_not_utf8_is_one_line_and_exit_2(
        graph, tmp_path, node, param, name, text):
    bad = not_utf8(tmp_path / name, text)
    proc = graph.start(node, params={param: str(bad)}, node_name=node)
    assert proc.wait_exit(30) == 2
    assert "is not UTF-8 text" in only_line(proc.output(), bad, param)


def test_a_parameter_file_that_is_not_utf8_is_one_line_and_exit_2(graph, tmp_path):
    bad = not_utf8(tmp_path / "params.yaml", "emg_features:\n  ros__parameters: {}\n")
    proc = graph.start("emg_features", params_files=[bad])
    assert proc.wait_exit(30) == 2
    assert "is not UTF-8 text" in only_line(proc.output(), bad)


@pytest.mark.parametrize("node, param, name", [
    ("grasp_controller", "grasp_file", "grasps.yaml"),
    ("emg_source", "scenario_file", "scenario.yaml"),
], ids=["grasp library", "scenario"])
def test_a_yaml_syntax_error_is_one_line_with_its_place(graph, tmp_path, node, param, name):
    bad = tmp_path / name
    bad.write_text("a:\n  b: [1, 2\n  c: 3\n")
    proc = graph.start(node, params={param: str(bad)}, node_name=node)
    assert proc.wait_exit(30) == 2
    assert "is not YAML" in only_line(proc.output(), bad, "at line")


def bad_outputs(tmp_path):
    """Bag folders a recorder cannot create: (path, what its line says)."""
    (tmp_path / "a_file").write_text("not a folder")
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere" / "deeper")
    return {"dangling symlink": (tmp_path / "dangling", "exists already"),
            "under /proc": ("/proc/myo_hand_bag", "cannot create the bag"),
            "under a file": (tmp_path / "a_file" / "bag", "cannot create the bag"),
            "out of the working folder": ("../../myo_hand_escaped_bag", "leads out of")}


@pytest.mark.parametrize("case", ["dangling symlink", "under /proc", "under a file",
                                  "out of the working folder"])
def test_a_bag_folder_the_recorder_cannot_create_is_one_line_and_exit_2(graph, tmp_path,
                                                                        case):
    path, said = bad_outputs(tmp_path)[case]
    rec = graph.start("bag_recorder", params={"output": str(path)}, node_name="bag_recorder")
    assert rec.wait_exit(30) == 2
    assert said in only_line(rec.output(), "output")
    assert not (tmp_path / "nowhere").exists()


def test_a_resume_file_that_is_not_the_controllers_is_refused_and_kept(graph, tmp_path):
    theirs = tmp_path / "notes.json"
    theirs.write_text('{"shopping": ["milk"]}\n')
    ctl = graph.start("grasp_controller", params={"resume_file": str(theirs)},
                      node_name="grasp_controller")
    assert ctl.wait_exit(30) == 2
    assert "is not a resume file" in only_line(ctl.output(), theirs, "resume_file")
    assert theirs.read_text() == '{"shopping": ["milk"]}\n'


@pytest.mark.parametrize("value, said", [
    ("../../myo_hand_escaped_urdf", "leads out of"),
    ("{tmp}/a_file/urdf", "cannot write the URDF"),
], ids=["out of the working folder", "under a file"])
def test_a_urdf_folder_that_cannot_be_written_is_one_line_and_exit_2(graph, tmp_path, value,
                                                                     said):
    (tmp_path / "a_file").write_text("not a folder")
    sim = graph.start("hand_sim", params={"urdf_dir": value.format(tmp=tmp_path)},
                      node_name="hand_sim")
    assert sim.wait_exit(60) == 2
    assert said in only_line(sim.output(), "urdf_dir")


@pytest.mark.parametrize("how", ["-p", "params file"])
def test_a_misspelt_parameter_is_one_line_naming_it_and_the_nodes_parameters(
        graph, tmp_path, how):
    if how == "-p":
        ctl = graph.start("grasp_controller", params={"max_torqe": 0.3},
                          node_name="grasp_controller")
    else:
        f = tmp_path / "params.yaml"
        f.write_text("grasp_controller:\n  ros__parameters:\n    max_torqe: 0.3\n")
        ctl = graph.start("grasp_controller", params_files=[f])
    assert ctl.wait_exit(30) == 2
    said = only_line(ctl.output(), "'max_torqe'")
    assert "its parameters:" in said and "max_torque" in said and "stale_after" in said
