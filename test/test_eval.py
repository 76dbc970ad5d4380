"""Suites of grasp trials (hand-eval): suite files expanded into trials, bad ones refused
in one line; the serial run and the run on a local Ray instance give the same results
trial by trial, with every socket of the Ray run on loopback; the table written."""
import math
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import yaml

from emg_hand_sim.common import netns
from emg_hand_sim.evaluation import cli
from emg_hand_sim.evaluation.plots import plot_metric, plot_success, success_grid
from emg_hand_sim.evaluation.runner import rows_equal, run_rows
from emg_hand_sim.evaluation.suite import (SuiteError, base_spec, combinations, load_suite,
                                           suite_parts, trial_spec)
from harness import ROOT, model_of_other_channels

SHORT = {"rest": 0.5, "preshape": 0.8, "hold": 0.5, "disturbance": 1.5, "settle": 0.5,
         "open": 0.5, "end": 0.3}


def write(tmp_path, suite) -> str:
    path = tmp_path / "suite.yaml"
    path.write_text(yaml.safe_dump(suite))
    return str(path)


def test_the_default_suite_crosses_each_grasp_with_the_objects_it_suits():
    suite = load_suite(ROOT / "config" / "eval_grasps.yaml")
    rows = combinations(suite)
    pairs = {(r["grasp"], r["object"]) for r in rows}
    assert len(rows) == len(pairs) * 2 * 3           # two masses, three users
    assert pairs == {(g, o) for g, objs in suite["objects_for"].items() for o in objs}
    assert [r["seed"] for r in rows] == list(range(len(rows)))
    spec = trial_spec(rows[1], suite["objects"], base_spec(suite))
    assert spec.obj.mass == rows[1]["mass"] and spec.forearm.subject_seed == 2


def test_the_design_suite_sweeps_the_tendons_into_the_hand_and_its_controller():
    from emg_hand_sim.evaluation.trial import TrialLoop
    from emg_hand_sim.hand.bond_graph import hand_bond_graphs
    suite = load_suite(ROOT / "config" / "eval_design.yaml")
    rows = combinations(suite)
    assert len(rows) == 2 * 3 * 3 * 2
    row = next(r for r in rows if r["moment_arm_scale"] == 1.25 and r["stiffness_scale"] == 2.0)
    spec = trial_spec(row, suite["objects"], base_spec(suite))
    loop = TrialLoop(spec)
    try:
        default = hand_bond_graphs(loop.sim.model)
        for d, bg in loop.sim.digits.items():
            np.testing.assert_allclose(bg.r, 1.25 * default[d].r, rtol=1e-12)
            np.testing.assert_allclose(bg.k, 2.0 * default[d].k, rtol=1e-12)
            np.testing.assert_allclose(bg.b, default[d].b, rtol=1e-12)
            # Twice the springs on 1.25 times the arms: 1.6 times the torque to hold a posture.
            posture = np.array(bg.lower) + 0.5
            assert bg.holding_torque(posture) == pytest.approx(
                1.6 * default[d].holding_torque(posture), rel=1e-12)
        # The controller holds the springs of the hand it drives, not the default hand's.
        assert loop.controller.bond_graph is loop.sim.digits
    finally:
        loop.sim.close()


def test_the_tasks_geometry_and_approach_are_factors_on_top_of_the_grasps_approach(tmp_path):
    """object_xy, carry and the approach's roll and pitch set the task; the approach's
    factors replace only what they name of the grasp's approach in the suite."""
    suite = load_suite(write(tmp_path, {
        "task": "pick_and_place",
        "factors": {"grasp": ["power"], "object_xy": [[0.05, -0.2]], "carry": [[0.1, 0.1]],
                    "approach_roll": [120.0, 150.0], "approach_pitch": 15.0},
        "approaches": {"power": {"roll": 90, "at": [0.095, 0.0, 0.028]}}}))
    specs = [trial_spec(r, {}, base_spec(suite)) for r in combinations(suite)]
    assert [s.pick_and_place.approach.roll for s in specs] == [120.0, 150.0]
    for s in specs:
        task = s.pick_and_place
        assert task.object_xy == (0.05, -0.2) and task.carry == (0.1, 0.1)
        assert task.approach.pitch == 15.0 and task.approach.at == (0.095, 0.0, 0.028)
    with pytest.raises(SuiteError, match="factor 'approach_roll'.*\\[0, 180\\] deg"):
        load_suite(write(tmp_path, {"factors": {"approach_roll": [200.0]}}))
    with pytest.raises(SuiteError, match="factor 'carry'.*"):
        load_suite(write(tmp_path, {"factors": {"carry": [[0.1]]}}))


def test_a_design_factor_out_of_its_range_is_refused_naming_it(tmp_path):
    with pytest.raises(SuiteError, match="factor 'stiffness_scale'.*range: \\[0.1, 10\\]"):
        load_suite(write(tmp_path, {"factors": {"stiffness_scale": [0.0]}}))


def test_the_contact_law_stiffness_and_damping_are_factors_bad_values_refused(tmp_path):
    suite = load_suite(write(tmp_path, {"factors": {"contact_normal": ["solved"],
                                                    "contact_damping": [3.0],
                                                    "contact_stiffness": [800.0]}}))
    spec = trial_spec(combinations(suite)[0], {}, base_spec(suite))
    assert spec.sim.contact_normal == "solved" and spec.sim.contact.damping == 3.0
    assert spec.sim.contact.stiffness == 800.0
    assert spec.sim.contact.friction == base_spec(suite).sim.contact.friction
    for factor, value, says in (("contact_normal", "exact", "one of"),
                                ("contact_stiffness", 0.0, "range: \\[1, 1e\\+06\\]"),
                                ("contact_damping", -1.0, "range: \\[0, 10000\\]")):
        with pytest.raises(SuiteError, match=f"factor '{factor}'.*{says}"):
            load_suite(write(tmp_path, {"factors": {factor: [value]}}))


def test_a_random_design_draws_its_trials_and_repetitions_get_their_own_seeds(tmp_path):
    suite = load_suite(write(tmp_path, {
        "design": "random", "trials": 5, "repetitions": 2, "seed": 10,
        "factors": {"level": {"range": [0.4, 0.8]}, "grasp": ["lateral", "tripod"]}}))
    rows = combinations(suite)
    assert len(rows) == 10 and [r["seed"] for r in rows] == list(range(10, 20))
    assert all(0.4 <= r["level"] <= 0.8 for r in rows)
    assert rows[0]["level"] == rows[1]["level"] != rows[2]["level"]


@pytest.mark.parametrize("suite, says", [
    ({"factors": {"elbow": [1]}}, "unknown factor"),
    ({"factors": {"grasp": ["lateral"]}, "design": "sobol"}, "design 'sobol'"),
    ({"factors": {"object": ["mug"]}}, "object 'mug'"),
    ({"factors": {"grasp": ["lateral"]}, "trials": 0}, "'trials'"),
    ({"factors": {"grasp": ["lateral"]}, "timing": {"lunch": 1.0}}, "unknown phase"),
    # Every factor as its node parameter accepts it, when the suite is loaded.
    ({"factors": {"mass": [-0.03]}}, "'mass' \\(the hand_sim parameter 'object_mass'\\).*"
                                     "outside its accepted range: \\[0, 5\\] kg"),
    ({"factors": {"mass": ["heavy"]}}, "'mass'.*'heavy' is not a number"),
    ({"factors": {"level": [1.7]}}, "factor 'level'.*outside .*\\[0, 1\\]"),
    ({"factors": {"level": {"range": [0.4, 1.7]}}}, "factor 'level'.*1.7"),
    ({"factors": {"max_torque": [50.0]}}, "the grasp_controller parameter 'max_torque'"),
    ({"factors": {"subject_seed": [1.5]}}, "'subject_seed'.*not an integer"),
    ({"factors": {"disturbance": ["wind"]}}, "'disturbance'.*'wind' is not accepted"),
    ({"factors": {"pull": [[0, 0, 500]]}}, "'pull'.*500 is outside"),
    ({"factors": {"grasp": ["tripd"]}}, "grasp 'tripd' is not in the grasp library"),
    ({"factors": {"grasp": ["tripod", "hook"]}, "objects_for": {"tripod": ["box"]},
      "objects": {"box": {"size": [0.02, 0.02, 0.02]}}}, "grasp 'hook' has no objects"),
    ({"factors": {"object": ["box"]}, "objects": {"box": {"size": [0.5]}}},
     "object 'box'.*object_size"),
    ({"factors": {"object": ["box"]}, "objects": {"box": {"size": [0.02], "mass": -1}}},
     "object 'box'.*object_mass"),
    ({"factors": {"model_file": ["/nonexistent/model.json"]}}, "factor 'model_file'"),
    # A suite of parts: each part checked as a suite, named by its place.
    ({"parts": []}, "'parts' must be a list of suites"),
    ({"parts": [{"factors": {"grasp": ["lateral"]}}, "tripod"]}, "'parts' must be a list"),
    ({"parts": [{"factors": {"grasp": ["lateral"]}},
                {"task": "box_and_blocks", "factors": {"grasp": ["tripd"]}}]},
     "parts\\[1\\]: grasp 'tripd' is not in the grasp library"),
    ({"seed": -1, "parts": [{"factors": {"grasp": ["lateral"]}}]}, "parts\\[0\\]: 'seed'"),
])
@pytest.mark.faults
def test_a_bad_suite_is_refused_naming_what(tmp_path, suite, says):
    with pytest.raises(SuiteError, match=says):
        load_suite(write(tmp_path, suite))


def test_the_command_says_a_bad_suite_in_one_line_and_exits_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("factors: [not, a, mapping\n")
    r = subprocess.run([sys.executable, "-m", "emg_hand_sim.evaluation.cli", str(bad)],
                       capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "hand-eval:" in r.stderr
    level = write(tmp_path, {"factors": {"level": ["high"]}})
    assert cli.main([level, "--workers", "0"]) == 2
    good = write(tmp_path, {"factors": {"grasp": ["lateral"]}})
    assert cli.main([good, "--workers", "0", "--heatmap", "grasp,elbow"]) == 2
    assert cli.main([good, "--workers", "0", "--metric", "beauty"]) == 2


def test_a_trial_that_raises_is_a_failed_row_and_the_others_run_on(tmp_path):
    """One trial's error (here a model of other channels, found when the trial runs)
    loses no other row: it is a failed row saying the error, the table is written, and
    the command exits 1 naming the trial."""
    other = model_of_other_channels(tmp_path)
    suite = write(tmp_path, {"factors": {"grasp": ["tripod"], "model_file": ["", str(other)]},
                             "timing": SHORT})
    r = subprocess.run([sys.executable, "-m", "emg_hand_sim.evaluation.cli", suite,
                        "--workers", "0", "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    said = [line for line in r.stderr.splitlines() if line.startswith("hand-eval:")]
    assert len(said) == 1 and said[0].startswith("hand-eval: trial 1 (seed 1) raised "
                                                 "ModelMismatch: "), said
    import pyarrow.parquet as pq
    rows = pq.read_table(tmp_path / "out" / "trials.parquet").to_pylist()
    assert [r["error"] == "" for r in rows] == [True, False]
    assert "channels" in rows[1]["error"] and not rows[1]["success"]
    assert math.isnan(rows[1]["hold_force"]) and not math.isnan(rows[0]["hold_force"])


def test_a_suite_of_two_tasks_runs_both_in_one_table(tmp_path):
    """A suite of parts (a grasp trial, a pick and place) is one run: the trials numbered
    through the parts, each part's seed and timing shared from the top, one table with
    each task's metrics (empty in the other task's rows), each task's plots; --limit
    counts through the parts."""
    import pyarrow.parquet as pq
    suite = write(tmp_path, {"seed": 3, "timing": SHORT, "parts": [
        {"factors": {"grasp": ["tripod"]}},
        {"task": "pick_and_place", "factors": {"grasp": ["power"], "object": ["bar"]},
         "objects": {"bar": {"size": [0.016, 0.016, 0.045], "mass": 0.05}},
         "approaches": {"power": {"roll": 90, "at": [0.095, 0.0, 0.028]}}}]})
    parts = [p.base for p in suite_parts(load_suite(suite))]
    assert [b.task for b in parts] == ["grasp", "pick_and_place"]
    assert all(b.timing.hold == SHORT["hold"] for b in parts)
    assert cli.main([suite, "--workers", "0", "--out", str(tmp_path / "out")]) == 0
    rows = pq.read_table(tmp_path / "out" / "trials.parquet").to_pylist()
    assert [(r["task"], r["trial"], r["seed"]) for r in rows] == [
        ("grasp", 0, 3), ("pick_and_place", 1, 4)]
    assert rows[0]["completion_time"] is None and rows[1]["peak_grip_force"] > 0
    assert rows[1]["success"] is None and rows[0]["hold_force"] > 0
    for name in ("grasp_success", "grasp_hold_force", "pick_and_place_success",
                 "pick_and_place_peak_grip_force"):
        assert (tmp_path / "out" / f"{name}.png").stat().st_size > 0, name
    assert cli.main([suite, "--workers", "0", "--limit", "1",
                     "--out", str(tmp_path / "one")]) == 0
    assert pq.read_table(tmp_path / "one" / "trials.parquet").num_rows == 1


def sockets_of_ray() -> list:
    """Every TCP/UDP socket of a Ray process now (ss -tunap): (local, peer)."""
    out = subprocess.run(["ss", "-tunap"], capture_output=True, text=True).stdout
    rows = []
    for line in out.splitlines()[1:]:
        parts = line.split()
        if len(parts) >= 6 and ("ray" in line or "raylet" in line or "gcs_server" in line):
            rows.append((parts[4], parts[5]))
    return rows


def host_of(address: str) -> str:
    return address.rsplit(":", 1)[0].strip("[]")


def on_loopback(address: str) -> bool:
    """A loopback address (a wildcard is not one)."""
    host = host_of(address)
    return host in ("::1", "::ffff:127.0.0.1") or host.startswith("127.")


def only_loopback_up() -> bool:
    """Whether this process's network has no address but loopback's (a namespace of
    tools/netns.sh): there a socket bound to every interface is bound to loopback alone."""
    out = subprocess.run(["ip", "-o", "addr"], capture_output=True, text=True).stdout
    return {line.split()[3] for line in out.splitlines()} <= {"127.0.0.1/8", "::1/128"}


def test_a_local_ray_instance_is_refused_outside_a_network_namespace(monkeypatch):
    if not netns.permitted():
        pytest.skip("this system permits no network namespace: nothing to refuse")
    monkeypatch.delenv(netns.INSIDE, raising=False)
    monkeypatch.delenv(netns.OPT_OUT, raising=False)
    rows = combinations({"factors": {"grasp": ["lateral"]}})
    with pytest.raises(RuntimeError, match="network namespace"):
        run_rows(rows, {}, base_spec({}), 2, lambda r: None)


def test_serial_and_ray_agree_trial_by_trial_and_ray_stays_on_loopback(tmp_path):
    suite = load_suite(write(tmp_path, {
        "seed": 5, "timing": SHORT,
        "factors": {"grasp": ["lateral", "tripod"], "pose_offset": 0.003}}))
    rows, base = combinations(suite), base_spec(suite)
    serial = run_rows(rows, {}, base, 0, lambda r: None)
    seen, stop = [], threading.Event()

    def watch():
        while not stop.is_set():
            seen.extend(sockets_of_ray())
            time.sleep(0.2)
    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        parallel = run_rows(rows, {}, base, 2, lambda r: None)
    finally:
        stop.set()
        watcher.join()
    assert rows_equal(parallel, serial)
    assert not rows_equal(parallel, serial[::-1])
    assert seen, "no socket of Ray's processes seen"
    # Every peer is loopback; a listening socket is on loopback, or on every interface
    # where loopback is the only one up.
    wildcard = {"0.0.0.0", "::", "*"}
    listening_ok = only_loopback_up()
    beyond = [s for s in seen if not (
        (on_loopback(s[0]) or (listening_ok and host_of(s[0]) in wildcard))
        and (on_loopback(s[1]) or (host_of(s[1]) in wildcard and s[1].endswith(":*"))))]
    assert not beyond, beyond[:5]
    parquet, csv = cli.write_table(parallel, tmp_path / "out")
    import pyarrow.parquet as pq
    table = pq.read_table(parquet)
    assert table.num_rows == len(rows) and "success" in table.column_names
    assert csv.read_text().count("\n") == len(rows) + 1
    import matplotlib.image as mpimg
    for png in (plot_success(parallel, "grasp", "pose_offset", tmp_path / "s.png"),
                plot_metric(parallel, "hold_force", tmp_path / "m.png")):
        assert mpimg.imread(png)[..., :3].std() > 0.05      # not a blank picture


def test_the_heat_maps_cells_are_the_success_rates_of_their_trials():
    rows = [{"grasp": g, "mass": m, "success": s} for g, m, s in (
        ("lateral", 0.03, True), ("lateral", 0.03, False), ("lateral", 0.08, True),
        ("tripod", 0.03, False))]
    xs, ys, grid = success_grid(rows, "grasp", "mass")
    assert xs == ["lateral", "tripod"] and ys == [0.03, 0.08]
    assert grid[0, 0] == 0.5 and grid[1, 0] == 1.0 and grid[0, 1] == 0.0
    assert np.isnan(grid[1, 1])                      # no tripod trial at 0.08 kg


def test_each_factor_that_becomes_a_node_parameter_has_that_parameters_range():
    import importlib
    from emg_hand_sim.evaluation.factors import NODE_PARAMETERS, OBJECT_FIELDS
    modules = {"hand_sim": "emg_hand_sim.nodes.hand_sim",
               "emg_source": "emg_hand_sim.nodes.emg_source",
               "grasp_controller": "grasp_controller.nodes.grasp_controller"}

    def node_param(node, name):
        return next(p for p in importlib.import_module(modules[node]).PARAMS if p.name == name)

    pairs = [(node_param(node, p.name), p) for node, p in NODE_PARAMETERS.values()]
    pairs += [(node_param("hand_sim", p.name), p) for p in OBJECT_FIELDS.values()]
    for theirs, ours in pairs:
        assert (ours.low, ours.high, ours.min_len, ours.max_len) == \
            (theirs.low, theirs.high, theirs.min_len, theirs.max_len), ours.name
        assert type(ours.default) is type(theirs.default), ours.name
        assert ours.choices is None or set(ours.choices) <= set(theirs.choices), ours.name
