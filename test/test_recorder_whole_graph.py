"""The recorder over a minute of the whole graph (the main job's processes on simulated
time, seven grasps in a row): every message the pipeline published is in the bag. Counted
against what the publishers say and number: the raw chunks' sequence and the feature
windows' index without a gap, as many feature windows as emg_features published, one
decision per window, the hand's states and the clock at their fixed period."""
import re

import numpy as np
import pytest
import yaml

from emg_hand_sim.common.stamps import header_sec
from emg_hand_sim.forearm.recording import read_bag
from emg_hand_sim.system.demo import run_graph
from harness import ROOT

pytestmark = [pytest.mark.faults, pytest.mark.slow]

CYCLE = [("rest", 0.0, 1.0), ("select_lateral", 0.6, 0.6), ("rest", 0.0, 1.0),
         ("hand_close", 0.6, 0.6), ("rest", 0.0, 3.0), ("hand_open", 0.6, 0.8),
         ("rest", 0.0, 1.5)]
CYCLES = 7                    # 59.5 s of simulated time


def test_the_recorder_keeps_every_message_of_a_minute_of_the_graph(tmp_path, request):
    scenario = tmp_path / "minute.yaml"
    scenario.write_text(yaml.safe_dump({"name": "minute", "loop": False, "steps": [
        {"intent": i, "level": lv, "duration": d} for i, lv, d in CYCLE * CYCLES]}))
    bag = run_graph(tmp_path, str(scenario), pipeline_priority=0)
    msgs = read_bag(bag, {"/emg/raw", "/emg/features", "/sensing_vector", "/joint_states",
                          "/clock", "/emg/intent"})
    raw = [m for _, m in msgs["/emg/raw"]]
    feats = [m for _, m in msgs["/emg/features"]]
    log = (tmp_path / "logs" / "emg_features.log").read_text()
    said = re.search(r"received (\d+) raw chunks \(sequence (\d+) to (\d+)\), published (\d+) "
                     r"feature windows", log)
    assert said, log[-2000:]
    received, first_received, last_sequence, published = map(int, said.groups())
    lost = (last_sequence + 1 - len(raw)) + (published - len(feats))
    request.node.user_properties.append(("tried", f"{len(raw)} raw chunks, {len(feats)} "
                                                  f"windows, {CYCLES * 8.5:g} s of the graph"))
    request.node.user_properties.append(("lost", str(lost)))
    # Every raw chunk the source numbered, and every window emg_features published.
    # emg_features itself takes the stream volatile, and its reader can match the source's
    # writer after the source has begun publishing at rest (1.1 s and 1.65 s late seen): it
    # may miss the rest before the scenario, never a chunk of the scenario, never one after
    # the first it received.
    assert [m.sequence for m in raw] == list(range(last_sequence + 1))
    first_cue = next(m for _, m in msgs["/emg/intent"] if m.intent != "rest")
    scenario_start = header_sec(first_cue.header) - CYCLE[0][2]
    assert header_sec(raw[first_received].header) <= scenario_start
    assert received == last_sequence + 1 - first_received
    assert len(feats) == published
    assert [m.window_index for m in feats] == list(range(feats[0].window_index,
                                                         feats[0].window_index + published))
    # One decision per window (the classifier stamps each with its window's stamp).
    decisions = [header_sec(m.header) for _, m in msgs["/sensing_vector"]]
    assert decisions == [header_sec(m.header) for m in feats]
    # The hand's states and the clock at their fixed periods, from start to end.
    sim = yaml.safe_load((ROOT / "config" / "hand_sim.yaml").read_text())["hand_sim"][
        "ros__parameters"]
    for topic, rate in (("/joint_states", sim["publish_rate"]), ("/clock", sim["clock_rate"])):
        t = np.array([header_sec(m.header) if topic != "/clock" else
                      m.clock.sec + m.clock.nanosec * 1e-9 for _, m in msgs[topic]])
        steps = np.round(np.diff(t) * rate).astype(int)
        assert np.all(steps == 1), (topic, np.unique(steps, return_counts=True))
        assert t[-1] - t[0] > CYCLES * 8.5 - 1.0
