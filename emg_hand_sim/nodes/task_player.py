"""Node ``task_player``: a person doing a task with the hand, on the node graph (core:
emg_hand_sim.evaluation.live_task). It plays trial ``trial`` of the suite file
``suite_file`` (a pick and place, as ``hand-eval`` runs it): it carries the forearm along
the arm's path on ``arm/base_pose`` (geometry_msgs/PoseStamped, the world frame, a stream
at ``pose_rate``, which ``hand_sim`` follows) and sends the user's intent to the EMG
source on ``emg/intent_command`` (myo_hand/UserIntent; ``emg_source`` with
``intent_source: topic``). The user acts on what it sees: ``grasp_controller/state``,
``object/pose``, ``hand/contacts`` and ``hand/base_pose`` (and ``emg/intent``, the
source's cue, which says the source hears it); each stage it enters is
published on ``task/stage`` (myo_hand/TaskStage). The task holds, the forearm where it is,
until its two command topics each have ``wait_for_subscribers`` subscribers matched and
each input has come once; with
``exit_when_done`` the node ends after the user's last stage.
"""
from __future__ import annotations

from geometry_msgs.msg import PoseStamped
from rclpy.duration import Duration
from rclpy.node import Node

from emg_hand_sim.common import qos
from emg_hand_sim.common.declare import declare_validated
from emg_hand_sim.common.links import linked_subscription
from emg_hand_sim.common.messages import world_pose
from emg_hand_sim.common.params import Param, ParameterError
from emg_hand_sim.common.paths import config_path
from emg_hand_sim.common.stamps import sec_to_stamp
from emg_hand_sim.common.startup import main_for
from emg_hand_sim.evaluation.live_task import LiveTask, mount_pose
from emg_hand_sim.evaluation.suite import SuiteError, suite_trial
from emg_hand_sim.evaluation.task_player import Seen, touches_table
from grasp_controller.state_machine import State
from myo_hand.msg import ControllerState, Contacts, TaskStage, UserIntent

PARAMS = [
    Param("suite_file", "eval_tasks.yaml", "", "the task suite (relative paths: the "
          "package's config/)"),
    Param("trial", 0, "1", "the suite's trial to play (its number, as hand-eval counts)",
          low=0, high=100000),
    Param("pose_rate", 200.0, "Hz", "arm poses per simulated second", low=10.0, high=2000.0),
    Param("wait_for_subscribers", 1, "1", "hold the task until arm/base_pose and "
          "emg/intent_command each have this many subscribers matched (0: start at once)",
          low=0, high=100),
    Param("exit_when_done", True, "", "shut down after the user's last stage"),
]


class TaskPlayerNode(Node):
    def __init__(self):
        super().__init__("task_player")
        p = declare_validated(self, PARAMS)
        self.params = p
        path = config_path(p["suite_file"], "eval_tasks.yaml")
        try:
            spec = suite_trial(path, p["trial"])
        except SuiteError as exc:
            raise ParameterError(f"parameter 'suite_file' / 'trial': {exc}") from None
        if spec.task != "pick_and_place":
            raise ParameterError(f"parameter 'suite_file': {path} is a '{spec.task}' "
                                 f"suite; task_player plays pick_and_place")
        self.live = LiveTask(spec, mount_pose(spec.sim))
        self.state = self.obj = self.forearm = None
        self.contacts = []
        self.arm_pub = self.create_publisher(PoseStamped, "arm/base_pose", qos.CONTROL)
        self.intent_pub = self.create_publisher(UserIntent, "emg/intent_command",
                                                qos.INTENT_COMMAND)
        self.stage_pub = self.create_publisher(TaskStage, "task/stage", qos.CUES)
        linked_subscription(self, ControllerState, "grasp_controller/state", self.on_state,
                            qos.LATEST)
        linked_subscription(self, PoseStamped, "object/pose", self.on_object, qos.LATEST)
        linked_subscription(self, Contacts, "hand/contacts", self.on_contacts, qos.LATEST)
        linked_subscription(self, PoseStamped, "hand/base_pose", self.on_forearm, qos.LATEST)
        linked_subscription(self, UserIntent, "emg/intent", self.on_source, qos.CUES)
        self.source_heard = False
        self.timer = self.create_timer(1.0 / p["pose_rate"], self.on_timer)
        self.get_logger().info(f"trial {p['trial']} of {path}: {spec.grasp} on "
                               f"{spec.obj.name or spec.obj.shape}")

    def on_state(self, msg: ControllerState) -> None:
        self.state = (State(msg.state).name, msg.grasp)

    def on_object(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        self.obj = (p.x, p.y, p.z)

    def on_contacts(self, msg: Contacts) -> None:
        self.contacts = [(c.body_b, c.normal_force) for c in msg.contacts]

    def on_forearm(self, msg: PoseStamped) -> None:
        p, o = msg.pose.position, msg.pose.orientation
        self.forearm = ((p.x, p.y, p.z), (o.x, o.y, o.z, o.w))

    def on_source(self, msg: UserIntent) -> None:
        self.source_heard = True

    def _ready(self) -> bool:
        """Whether the EMG source and the hand listen, and every input has come once. A
        message from each of them (the source's latched intent, the forearm's pose) says
        it has discovered this node, and so that its subscription takes what this node
        sends: the graph's view does not (it showed emg_source's subscription 1.8 s before
        the source took the intent sent to it, and the grasp's selection was lost)."""
        n = self.params["wait_for_subscribers"]
        return (self.source_heard and None not in (self.state, self.obj, self.forearm)
                and self.arm_pub.get_subscription_count() >= n
                and self.intent_pub.get_subscription_count() >= n)

    def on_timer(self) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        live = self.live
        if live.player is None:
            if now <= 0.0 or not self._ready():
                return
            live.begin(now, self.forearm)
            self.get_logger().info(f"the arm carries the hand to the task's start from "
                                   f"{now:.3f} s")
        self.publish_arm(now)
        if live.turn_due(now):
            self.take_turn(now)
        if live.player.done and self.params["exit_when_done"]:
            self.finish()

    def take_turn(self, now: float) -> None:
        """The user's turn on what it sees; its intent and stage published when new."""
        live = self.live
        seen = Seen(self.state[0], self.state[1], self.obj,
                    touches_table(self.obj[2], live.goal.rest_height, self.contacts),
                    hand_there=live.there(self.forearm[0]))
        turn = live.turn(now, seen)
        stamp = sec_to_stamp(now, type(PoseStamped().header.stamp))
        if turn.new_intent:
            msg = UserIntent()
            msg.header.stamp = stamp
            msg.intent, msg.level = turn.intent, live.level(turn.intent)
            self.intent_pub.publish(msg)
        if turn.new_stage:
            msg = TaskStage()
            msg.header.stamp = stamp
            msg.task, msg.stage = "pick_and_place", turn.stage
            self.stage_pub.publish(msg)
            self.get_logger().info(f"{now:.3f} s: {turn.stage}")

    def publish_arm(self, now: float) -> None:
        arm = self.live.player.arm(now)
        self.arm_pub.publish(world_pose(sec_to_stamp(now, type(PoseStamped().header.stamp)),
                                        arm.position, arm.orientation))

    def finish(self) -> None:
        """The task has ended: let its subscribers take the last messages, then end."""
        self.get_logger().info("task finished")
        self.timer.cancel()
        self.stage_pub.wait_for_all_acked(Duration(seconds=1.0))
        raise SystemExit(0)


def main() -> None:
    main_for(TaskPlayerNode)


if __name__ == "__main__":
    main()
