"""Key presses as intent: the core (emg_hand_sim.devices.keyboard) and the installed
``intent_keyboard`` node on a pseudo-terminal."""
import os
import pty
import subprocess
import time


from emg_hand_sim.devices.keyboard import KEY_MAP, KeyboardIntent


def test_a_held_key_holds_its_class_and_its_release_is_rest():
    k = KeyboardIntent(release_time=0.6, level=0.5)
    assert k.current() == ("rest", 0.0)
    assert k.key("c", 0.0) and k.current() == ("hand_close", 0.5)
    # The terminal's repeats after its first delay (0.5 s), then every 33 ms.
    for t in (0.5, 0.533, 0.566, 0.6):
        assert not k.key("c", t)
        assert not k.tick(t + 0.01)
    assert not k.tick(1.19) and k.current() == ("hand_close", 0.5)
    assert k.tick(1.21) and k.current() == ("rest", 0.0)
    assert not k.tick(2.0)


def test_digits_set_the_level_space_rests_other_keys_do_nothing():
    k = KeyboardIntent()
    assert not k.key("7", 0.0) and k.level == 0.7       # at rest: nothing to change
    assert k.key("O", 0.1) and k.current() == ("hand_open", 0.7)   # either case
    assert k.key("0", 0.2) and k.current() == ("hand_open", 1.0)
    assert k.key("t", 0.3) and k.current() == ("select_tripod", 1.0)
    assert not k.key("?", 0.4) and k.current() == ("select_tripod", 1.0)
    assert k.key(" ", 0.5) and k.current() == ("rest", 0.0)


def test_every_key_holds_a_class_the_forearm_knows():
    from emg_hand_sim.forearm.synthesis import all_classes
    assert set(KEY_MAP.values()) <= set(all_classes())
    assert len(set(KEY_MAP.values())) == len(KEY_MAP) == len(all_classes()) - 1


def test_the_node_on_a_terminal_sends_the_keys_intent(graph, ros_node):
    import rclpy
    from myo_hand.msg import UserIntent

    from harness import Collector, executable, spin_until, wait_matched
    got = Collector(ros_node, UserIntent, "/emg/intent_command")
    main, child = pty.openpty()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.Popen([str(executable("intent_keyboard")), "--ros-args", "-p",
                             "repeat_period:=0.2"], stdin=child, stdout=child, stderr=child,
                            env=env, close_fds=True)
    os.close(child)
    screen = b""
    try:
        # Our side matching the node's publisher does not mean the node's side has matched
        # us: hold c (repeats every 50 ms) until its intent, sent again every 0.2 s, comes.
        wait_matched(ros_node, got.sub, timeout=30)
        os.write(main, b"8")
        end = time.monotonic() + 20
        while not any(m.intent == "hand_close" for m in got.msgs):
            assert time.monotonic() < end, "no hand_close while c was held"
            os.write(main, b"c")
            rclpy.spin_once(ros_node, timeout_sec=0.05)
        for _ in range(10):                      # held another 0.5 s
            os.write(main, b"c")
            time.sleep(0.05)
        spin_until(ros_node, lambda: got.msgs[-1].intent == "rest", 5, "the release")
        screen = os.read(main, 65536)
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        os.close(main)
    runs = [(m.intent, round(m.level, 2)) for m in got.msgs]
    runs = [r for i, r in enumerate(runs) if i == 0 or runs[i - 1] != r]
    # Rest until c, the class at the level set by 8 while c repeats, then rest again.
    assert runs[-2:] == [("hand_close", 0.8), ("rest", 0.0)], runs
    assert set(runs) <= {("rest", 0.0), ("hand_close", 0.8)}, runs
    assert b"hand_close" in screen and b"hold a key" in screen
    assert proc.returncode in (0, -15), proc.returncode


def test_without_a_terminal_the_node_stops_with_exit_2():
    from harness import executable
    r = subprocess.run([str(executable("intent_keyboard"))], stdin=subprocess.DEVNULL,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "terminal" in r.stderr + r.stdout and "Traceback" not in r.stderr
