"""Node ``emg_classifier``: EMG features in, the paper's sensing vector out.

Subscribes to ``emg/features`` (myo_hand/EmgFeatures) and publishes ``sensing_vector``
(myo_hand/SensingVector) for every features message, stamped with the features' stamp.
The model file (``model_file``) is checked against every features message: a message with
another feature set, channel order, window or sample rate is rejected with a
rate-limited warning saying what differs, like every other bad message (NaN, wrong
length). A stream that has never matched the model for ``mismatch_stop`` messages in a
row is a configuration error: the node stops with exit code 2. A features message whose
EMG window ended more than ``stale_after`` before it arrives (a stalled node's backlog;
emg_hand_sim.common.freshness) is not classified, with a rate-limited warning; the first
fresh one after such messages votes afresh.
"""
from __future__ import annotations


import numpy as np
from rclpy.node import Node

from emg_classifier.features import NONNEGATIVE
from emg_classifier.model import ClassifierModel, ModelFileError, ModelMismatch
from emg_classifier.sensing import SensingVectorBuilder
from emg_hand_sim.common import qos
from emg_hand_sim.common.freshness import STALE_AFTER, Freshness
from emg_hand_sim.common.declare import declare_validated
from emg_hand_sim.common.links import linked_subscription
from emg_hand_sim.common.ratelimit import warner
from emg_hand_sim.common.startup import main_for
from emg_hand_sim.common.params import Param, ParameterError
from emg_hand_sim.common.paths import config_path
from emg_hand_sim.common.stamps import header_sec
from myo_hand.msg import EmgFeatures, SensingVector

PARAMS = [
    Param("model_file", "", "", "classifier model (JSON from emg-train); relative paths: "
          "the package's config/; empty: config/default_model.json"),
    Param("vote_window", 1, "1", "majority vote over this many decisions", low=1, high=50),
    Param("rejection_threshold", 0.6, "1", "posterior below which a decision is rejected "
          "(no motion)", low=0.0, high=1.0),
    Param("grasp_confirm", 8, "1", "consecutive decisions of one grasp selection needed to "
          "change the grasp", low=1, high=100),
    Param("initial_grasp", "", "", "grasp before any selection ('' none)"),
    Param("stale_after", STALE_AFTER, "s", "a features message whose EMG window ended longer ago "
          "than this is not classified (a stalled node's backlog)", low=0.01, high=10.0),
    Param("mismatch_stop", 40, "1", "features messages in a row that do not match the model, "
          "with none matching before, after which the node stops (exit 2; 0: never)",
          low=0, high=1000000),
]


class EmgClassifierNode(Node):
    def __init__(self):
        super().__init__("emg_classifier")
        params = declare_validated(self, PARAMS)
        path = config_path(params["model_file"], "default_model.json")
        try:
            self.model = ClassifierModel.load(path)
        except ModelFileError as exc:
            raise ParameterError(f"parameter 'model_file': {exc}") from exc
        self.builder = SensingVectorBuilder(self.model, params["vote_window"],
                                            params["rejection_threshold"], params["initial_grasp"],
                                            params["grasp_confirm"])
        self.checked = False        # a features message has matched the model
        self.mismatches = 0         # in a row
        self.mismatch_stop = params["mismatch_stop"]
        self.freshness = Freshness(params["stale_after"])
        self.warn = warner(self)
        self.nonnegative = [i for i, f in enumerate(self.model.feature_names) if f in NONNEGATIVE]
        self.pub = self.create_publisher(SensingVector, "sensing_vector", qos.STREAM)
        linked_subscription(self, EmgFeatures, "emg/features", self.on_features, qos.STREAM_IN,
                            silent_after=qos.STREAM_SILENCE)
        ev = self.model.evaluation.get("heldout", {})
        self.get_logger().info(
            f"model {path}: {len(self.model.classes)} classes, features "
            f"{', '.join(self.model.feature_names)} x {len(self.model.channel_names)} channels"
            + (f", held-out accuracy {ev['accuracy'] * 100:.1f} %" if "accuracy" in ev else "")
            + (f", ring rotated by {self.model.rotation:.2f} electrode spacings since its "
               f"training" if self.model.rotation else ""))

    def on_features(self, msg: EmgFeatures) -> None:
        m = self.model
        try:
            m.check_stream(msg.feature_names, msg.channel_names, msg.window_length,
                           msg.window_increment, msg.sample_rate)
        except ModelMismatch as exc:
            self.mismatches += 1
            if not self.checked and self.mismatches == self.mismatch_stop:
                # The stream has never matched the model: a configuration error.
                self.get_logger().fatal(f"{exc} ({self.mismatches} messages in a row); "
                                        f"retrain with emg-train or fix emg_features' "
                                        f"parameters")
                raise SystemExit(2)
            self.warn.warn("names", f"rejected features message {msg.window_index}: {exc}")
            return
        self.checked, self.mismatches = True, 0
        n = len(m.feature_names) * len(m.channel_names)
        values = np.asarray(msg.values, dtype=float)
        if values.size != n:
            self.warn.warn("size", f"rejected features message {msg.window_index}: "
                           f"{values.size} values, expected {n}")
            return
        if not np.all(np.isfinite(values)):
            self.warn.warn("nan", f"rejected features message {msg.window_index}: NaN or "
                           f"infinite values")
            return
        values = values.reshape(len(m.feature_names), len(m.channel_names))
        if np.any(values[self.nonnegative] < 0):
            self.warn.warn("negative", f"rejected features message {msg.window_index}: "
                           f"negative values of {', '.join(NONNEGATIVE & set(m.feature_names))}")
            return
        if not self._fresh(msg):
            return
        sv = self.builder.update(values)
        out = SensingVector()
        out.header = msg.header
        out.grasp = sv.grasp
        out.hand, out.wrist_rotation = sv.hand, sv.wrist_rotation
        out.wrist_flexion = sv.wrist_flexion
        out.decision = sv.decision
        out.confidence = sv.confidence
        out.rejected = sv.rejected
        self.pub.publish(out)

    def _fresh(self, msg: EmgFeatures) -> bool:
        """Whether the window's EMG is recent enough to decide on; said when not. The
        first fresh window after stale ones votes afresh: no decision of the backlog
        carries into the user's present ones."""
        fresh = self.freshness.take(header_sec(msg.header), self.now(), "features window",
                                    self.warn.warn)
        if fresh and self.freshness.changed:
            self.builder.forget_votes()
            self.get_logger().info("features windows are fresh again: deciding afresh")
        return fresh

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9


def main() -> None:
    main_for(EmgClassifierNode)


if __name__ == "__main__":
    main()
