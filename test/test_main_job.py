"""The main job end to end (make demo): synthetic EMG through features, classifier and
controller to the simulator, every node its own installed process, on simulated time;
the paper's lateral then tripod grasps; bag, figures, pictures, summary."""
import subprocess
import sys

from harness import ROOT


def test_main_job_performs_both_grasps(tmp_path):
    out = tmp_path / "demo"
    run = subprocess.run([sys.executable, "-m", "emg_hand_sim.demo", "--out", str(out)],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    from emg_hand_sim.figures import grasp_summary
    from emg_hand_sim.recording import read_bag
    bag = out / "bag"
    msgs = read_bag(bag)
    for topic in ("/emg/raw", "/emg/intent", "/emg/features", "/sensing_vector",
                  "/grasp_controller/state", "/hand/actuator_command", "/joint_states",
                  "/hand/contacts", "/object/pose", "/clock"):
        assert msgs.get(topic), topic
    summary = grasp_summary(bag)
    assert set(summary) == {"lateral", "tripod"}
    for grasp, s in summary.items():
        names = [n for _, n in s["states"]]
        assert names[0] == "Neutral" and names[-1] == "Neutral", (grasp, names)
        assert names.index("Closing") < names.index("Hold") < names.index("Opening"), names
        assert s["object_held"] and s["hold_force"] > 0.1
        assert s["cue_to_closing"] is not None and 0 < s["cue_to_closing"] < 0.6
    for name in ("fig7_lateral.png", "fig8_tripod.png", "hand_lateral.png", "hand_tripod.png",
                 "emg_features.png", "summary.txt"):
        assert (out / name).stat().st_size > 1000, name
    assert "object held: yes" in run.stdout
