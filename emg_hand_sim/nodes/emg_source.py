"""Node ``emg_source``: synthetic surface EMG from a scripted or live user intent.

Publishes raw EMG chunks on ``emg/raw`` (myo_hand/EmgRaw) stamped with the time of their
first sample, and the intent it expresses on ``emg/intent`` (myo_hand/UserIntent) at
every change. The intent comes from a scenario file (``intent_source: scenario``) or
from ``emg/intent_command`` (``intent_source: topic``). Which chunks are due and where the
intent changes within them: :mod:`emg_hand_sim.forearm.stream`.
"""
from __future__ import annotations

import math

from rclpy.duration import Duration
from rclpy.node import Node

from emg_hand_sim.common import qos
from emg_hand_sim.common.messages import emg_raw
from emg_hand_sim.common.declare import declare_validated, parse_wait_topics
from emg_hand_sim.common.links import linked_subscription
from emg_hand_sim.common.ratelimit import warner
from emg_hand_sim.common.startup import main_for
from emg_hand_sim.common.params import Param, ParameterError
from emg_hand_sim.common.paths import config_path
from emg_hand_sim.common.clock import ClockSteps
from emg_hand_sim.common.stamps import sec_to_stamp
from emg_hand_sim.forearm.recording import CHUNK_DURATION
from emg_hand_sim.forearm.scenario import Scenario, ScenarioError
from emg_hand_sim.forearm.stream import EmgStream
from emg_hand_sim.forearm.synthesis import ForearmConfig, SyntheticForearm, all_classes
from myo_hand.msg import EmgRaw, UserIntent

_FOREARM_DEFAULTS = ForearmConfig()

PARAMS = [
    Param("channels", 8, "1", "electrodes on the forearm ring", low=1, high=64),
    Param("sample_rate", 1000.0, "Hz", "EMG sample rate", low=200.0, high=4000.0),
    Param("chunk_duration", CHUNK_DURATION, "s", "duration of one published chunk", low=0.001,
          high=1.0),
    Param("intent_source", "scenario", "", "where the intent comes from",
          choices=("scenario", "topic")),
    Param("scenario_file", "", "", "scenario YAML (relative paths: the package's config/); "
          "empty: config/scenario_demo.yaml"),
    Param("start_delay", 0.0, "s", "time at rest before the scenario starts", low=0.0,
          high=3600.0),
    Param("wait_for_subscribers", 1, "1", "hold the scenario (at rest, publishing) until "
          "this many subscribers listen on emg/raw (0: start at once)", low=0, high=100),
    Param("wait_for_topics", [""], "", "also hold the scenario until the graph shows these "
          "subscriptions, each 'topic:count' (e.g. '/emg/features:1'); [''] for none"),
    Param("exit_when_done", False, "", "shut down once the scenario has ended"),
    Param("powerline_frequency", _FOREARM_DEFAULTS.powerline_frequency, "Hz",
          "power-line interference frequency (0: none)", low=0.0, high=1000.0),
    Param("powerline_amplitude", _FOREARM_DEFAULTS.powerline_amplitude, "V",
          "power-line interference amplitude", low=0.0, high=0.1),
    Param("ecg_amplitude", _FOREARM_DEFAULTS.ecg_amplitude, "V", "cardiac artefact peak",
          low=0.0, high=0.1),
    Param("motion_artifact_rate", _FOREARM_DEFAULTS.motion_artifact_rate, "1/s",
          "spontaneous motion artefacts per second", low=0.0, high=100.0),
    Param("baseline_wander_amplitude", _FOREARM_DEFAULTS.baseline_wander_amplitude, "V",
          "RMS of baseline wander", low=0.0, high=0.1),
    Param("amplifier_noise", _FOREARM_DEFAULTS.amplifier_noise, "V",
          "RMS electrode/amplifier noise", low=0.0, high=0.1),
    Param("electrode_shift_deg", 0.0, "deg", "rotation of the electrode ring (session)",
          low=-360.0, high=360.0),
    Param("gain_spread", _FOREARM_DEFAULTS.gain_spread, "1",
          "log-normal sigma of per-channel gains (session)", low=0.0, high=2.0),
    Param("subject_seed", 1, "1", "seed of the synthetic subject", low=0, high=2**31 - 1),
    Param("session_seed", 1, "1", "seed of the session (noise, gains)", low=0, high=2**31 - 1),
    Param("noise_seed", 0, "1", "seed of the signal's random processes within the session "
          "(0: the session's own)", low=0, high=2**31 - 1),
    Param("frame_id", "emg_armband", "", "frame_id of the raw EMG"),
]


class EmgSource(Node):
    def __init__(self):
        super().__init__("emg_source")
        params = declare_validated(self, PARAMS)
        self.params = params
        forearm_keys = set(ForearmConfig.field_names())
        cfg = ForearmConfig(**{k: params[k] for k in params if k in forearm_keys})
        self.arm = SyntheticForearm(cfg)
        self.fs = cfg.sample_rate
        chunk = max(1, int(round(params["chunk_duration"] * self.fs)))
        self.names = [f"ch{i}" for i in range(cfg.channels)]
        self.stream = EmgStream(self.arm, chunk, self._scenario())
        self.wait_topics = parse_wait_topics(params["wait_for_topics"])
        self.warn = warner(self)
        self.pub = self.create_publisher(EmgRaw, "emg/raw", qos.STREAM)
        self.intent_pub = self.create_publisher(UserIntent, "emg/intent", qos.CUES)
        self.cmd_sub = linked_subscription(self, UserIntent, "emg/intent_command",
                                           self.on_intent_command, qos.INTENT_COMMAND)
        self.sequence = 0
        self.clock = ClockSteps()
        self.timer = self.create_timer(chunk / self.fs, self.on_timer)
        self.get_logger().info(
            f"{cfg.channels} channels at {self.fs:g} Hz, chunks of {chunk} samples, "
            f"intent from {params['intent_source']}")

    def _scenario(self) -> Scenario | None:
        """The scenario file's scenario, or None where the intent comes from a topic."""
        if self.params["intent_source"] != "scenario":
            return None
        path = config_path(self.params["scenario_file"], "scenario_demo.yaml")
        try:
            scenario = Scenario.load(path, known_intents=all_classes())
        except ScenarioError as exc:
            raise ParameterError(f"parameter 'scenario_file': {exc}") from exc
        self.get_logger().info(f"scenario '{scenario.name}' from {path}: "
                               f"{len(scenario.steps)} steps, {scenario.duration:g} s")
        return scenario

    def on_intent_command(self, msg: UserIntent) -> None:
        """A live intent command, and every other one waiting behind it, each from now on:
        commands queued while the node could not run (a stall, a stop) are taken
        together, so that only the last of them shapes the EMG, none for the time it took
        to get to the next one."""
        self.command(msg)
        self.take_intent_commands()

    def take_intent_commands(self) -> None:
        """Every intent command received and not yet handled, in order."""
        for msg in self.cmd_sub.waiting(qos.INTENT_COMMAND.depth):
            self.command(msg)

    def command(self, msg: UserIntent) -> None:
        """One live intent command from now on, or its rejection."""
        if msg.intent not in self.arm.weights:
            self.warn.warn("intent", f"rejected intent command: unknown intent '{msg.intent}'")
            return
        if not (math.isfinite(msg.level) and 0.0 <= msg.level <= 1.0):
            self.warn.warn("level", f"rejected intent command: level {msg.level!r} outside [0, 1]")
            return
        self.stream.command(msg.intent, float(msg.level),
                            self.get_clock().now().nanoseconds * 1e-9)

    def on_timer(self) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        stream = self.stream
        back = self.clock.back(now)
        if back:
            stream.rebase(back)
            self.get_logger().warning(
                f"the clock went back by {back:.3f} s (its source restarted): the EMG and "
                f"the scenario go on from where they were, stamped on the new clock")
        if stream.t0 is None:
            if now <= 0.0:
                return          # simulated time not started yet
            stream.start(now)
            # From now on the timer fires as each chunk ends (a period after t0), not up to
            # a period later: it had started counting before the clock did.
            self.timer.reset()
        if stream.scenario is not None and stream.scenario_t0 is None and self._ready():
            stream.begin_scenario(now, self.params["start_delay"])
        self.take_intent_commands()     # before the chunks they shape, however many are due
        for chunk in stream.due(now):
            for t, intent in chunk.changes:
                self.publish_intent(intent, t)
            self.publish_chunk(chunk)
        if self.params["exit_when_done"] and stream.finished(now):
            self.finish()

    def _ready(self) -> bool:
        """Whether the subscribers the scenario waits for listen."""
        return (self.pub.get_subscription_count() >= self.params["wait_for_subscribers"]
                and all(self.count_subscribers(t) >= n for t, n in self.wait_topics))

    def finish(self) -> None:
        """The scenario has ended: let reliable subscribers receive the last chunks, then
        end the process."""
        self.get_logger().info("scenario finished")
        self.timer.cancel()
        acked = self.pub.wait_for_all_acked(Duration(seconds=5.0))
        acked = self.intent_pub.wait_for_all_acked(Duration(seconds=1.0)) and acked
        if not acked:
            self.get_logger().warning("not every subscriber acknowledged the last chunks")
        raise SystemExit(0)

    def publish_intent(self, intent, t: float) -> None:
        msg = UserIntent()
        msg.header.stamp = sec_to_stamp(t, type(msg.header.stamp))
        msg.header.frame_id = self.params["frame_id"]
        msg.intent, msg.level = intent[0], float(intent[1])
        self.intent_pub.publish(msg)

    def publish_chunk(self, chunk) -> None:
        self.pub.publish(emg_raw(chunk.t_first, self.params["frame_id"], self.fs, self.names,
                                 chunk.samples, self.sequence, self.get_fully_qualified_name()))
        self.sequence += 1


def main() -> None:
    main_for(EmgSource)


if __name__ == "__main__":
    main()
