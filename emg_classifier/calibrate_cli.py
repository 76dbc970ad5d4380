"""``emg-calibrate``: a guided calibration session on the live graph, then the model.

    emg-calibrate [--config config/calibration.yaml] --out model.json [--bag DIR]
    emg-calibrate --adapt MODEL [--sync] --out model2.json [--bag DIR]

The terminal shows each cue of the calibration file's protocol ("hand close, medium
force", with a countdown and a progress bar over the session,
:mod:`emg_classifier.calibration`); each cue goes out on ``/emg/intent`` (the cue the
recording is labelled with) and on ``/emg/intent_command`` (which the synthetic forearm,
``emg_source`` with ``intent_source: topic``, follows). The project's recorder
(``bag_recorder``) records ``/emg/raw`` and ``/emg/intent`` to the bag; at the end the
session trains the model as ``emg-train bag`` does and prints its held-out evaluation.
With ``--adapt MODEL`` it runs the calibration file's short ``adaptation`` session instead
(every class once, or with ``--sync`` the synchronisation gesture alone) and adapts the
model to it as ``emg-train adapt`` does.
Any ``/emg/raw`` publisher works: the synthetic forearm, a replay, ``emg_brainflow``.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from emg_classifier import train_cli
from emg_classifier.model import ClassifierModel
from emg_hand_sim.common.command import command_main
from emg_classifier.calibration import (REST, Cue, adaptation_schedule, cue_schedule,
                                        session_duration)

WAIT_STEP = 0.05        # [s] how often the session spins its node


def run(argv=None) -> int:
    """The session and the training; 0 when the model was written."""
    ap = argparse.ArgumentParser(prog="emg-calibrate", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default=None, help="calibration file (protocol, pipeline)")
    ap.add_argument("--out", required=True, help="model file to write")
    ap.add_argument("--bag", default=None, help="bag to record (must not exist; default: "
                    "a new folder beside the model)")
    ap.add_argument("--wait", type=float, default=30.0,
                    help="[s] to wait for an /emg/raw publisher and the recorder")
    ap.add_argument("--adapt", default=None, metavar="MODEL",
                    help="adapt this model with a short session instead of a calibration")
    ap.add_argument("--sync", action="store_true",
                    help="with --adapt: the synchronisation gesture alone (the rotation)")
    ap.add_argument("--force", action="store_true", help="write the model even when its "
                    "held-out accuracy is below the calibration file's "
                    "acceptance.min_accuracy (refused otherwise)")
    a = ap.parse_args(argv)
    config = a.config or str(train_cli.default_config())
    cfg = train_cli.load_config(config)
    if a.sync and not a.adapt:
        raise SystemExit("emg-calibrate: --sync goes with --adapt MODEL")
    if a.adapt:
        ClassifierModel.load(a.adapt)         # a bad model stops it before the cues
    cues = adaptation_schedule(cfg, a.sync) if a.adapt else cue_schedule(cfg)
    bag = Path(a.bag) if a.bag else Path(tempfile.mkdtemp(prefix="calibration_",
                                                          dir=Path(a.out).parent or "."))
    if a.bag is None:
        bag.rmdir()                     # the recorder creates it
    record_session(cues, bag, a.wait)
    print(f"recorded {bag}")
    if a.adapt:
        return train_cli.run(["adapt", a.adapt, str(bag), "--config", config, "--out", a.out])
    return train_cli.run(["bag", str(bag), "--config", config, "--out", a.out]
                         + (["--force"] if a.force else []))


def record_session(cues: list[Cue], bag: Path, wait: float) -> None:
    """Cue the session while the recorder records it into ``bag``."""
    import rclpy
    from emg_hand_sim.common import qos
    from emg_hand_sim.system.graph import Graph
    from emg_hand_sim.common.loopback import bind_to_loopback
    from myo_hand.msg import UserIntent
    bind_to_loopback()
    rclpy.init()
    node = rclpy.create_node("emg_calibrate")
    graph = Graph(Path(tempfile.mkdtemp(prefix="emg_calibrate_logs_")))
    try:
        pubs = [node.create_publisher(UserIntent, "emg/intent", qos.CUES),
                node.create_publisher(UserIntent, "emg/intent_command", qos.INTENT_COMMAND)]
        recorder = graph.start("bag_recorder", params={
            "output": str(bag), "topics": ["/emg/raw", "/emg/intent"]})
        _wait_for_graph(node, recorder, wait)
        _cue_all(node, pubs, cues)
        recorder_code = recorder.stop()
        if recorder_code not in (0, None):
            raise SystemExit(f"emg-calibrate: the recorder failed:\n{recorder.output()}")
    finally:
        graph.stop_all()
        node.destroy_node()
        rclpy.try_shutdown()


def _wait_for_graph(node, recorder, wait: float) -> None:
    """Until something publishes /emg/raw and the recorder listens to it and the cues."""
    import rclpy
    end = time.monotonic() + wait
    while not (node.count_publishers("/emg/raw") >= 1
               and node.count_subscribers("/emg/raw") >= 1
               and node.count_subscribers("/emg/intent") >= 1):
        if not recorder.alive():
            raise SystemExit(f"emg-calibrate: the recorder stopped:\n{recorder.output()}")
        if time.monotonic() > end:
            raise SystemExit(f"emg-calibrate: no /emg/raw publisher and recorder after "
                             f"{wait:g} s (start the EMG source first)")
        rclpy.spin_once(node, timeout_sec=WAIT_STEP)
    time.sleep(1.0)                 # the recorder subscribes, then opens its topics


def _cue_all(node, pubs, cues: list[Cue]) -> None:
    """Publish each cue at its time, the terminal showing it with a countdown over a
    progress bar of the session; rest at the end."""
    import rclpy
    from tqdm import tqdm
    total = session_duration(cues)
    with tqdm(total=round(total, 1), unit="s", file=sys.stdout, ncols=79,
              bar_format="{desc} |{bar}| {n:.0f}/{total:.0f} s") as bar:
        done = 0.0
        for k, cue in enumerate(cues):
            _publish(node, pubs, cue)
            start = time.monotonic()
            while (left := cue.duration - (time.monotonic() - start)) > 0:
                bar.set_description_str(f"[{k + 1}/{len(cues)}] {cue.text():<28} "
                                        f"{left:4.1f} s")
                rclpy.spin_once(node, timeout_sec=min(WAIT_STEP, left))
                bar.n = round(done + cue.duration - max(left, 0.0), 1)
                bar.refresh()
            done += cue.duration
    _publish(node, pubs, Cue(REST, 0.0, 0.0))
    rclpy.spin_once(node, timeout_sec=0.5)


def _publish(node, pubs, cue: Cue) -> None:
    from emg_hand_sim.common.stamps import sec_to_stamp
    from myo_hand.msg import UserIntent
    msg = UserIntent()
    msg.header.stamp = sec_to_stamp(node.get_clock().now().nanoseconds * 1e-9,
                                    type(msg.header.stamp))
    msg.intent, msg.level = cue.intent, float(cue.level)
    for pub in pubs:
        pub.publish(msg)


def main() -> None:
    """The ``emg-calibrate`` executable: a bad calibration file, no EMG source or a failed
    recording is one line (or the recorder's output) on stderr and exit code 2."""
    command_main("emg-calibrate", run)


if __name__ == "__main__":
    main()
