"""A node's clock watched (emg_hand_sim.common.clock): how far it went back, and whether
it has stopped on the steady clock."""
from emg_hand_sim.common.clock import CLOCK_BACK_TOLERANCE, ClockSteps, ClockWatch


def test_a_clock_that_goes_back_says_how_far():
    c = ClockSteps()
    assert c.back(5.0) == 0.0                       # the first reading
    assert c.back(5.0) == 0.0 and c.back(6.0) == 0.0
    assert c.back(6.0 - CLOCK_BACK_TOLERANCE / 2) == 0.0   # within the tolerance
    assert c.back(0.5) == 6.0 - CLOCK_BACK_TOLERANCE / 2 - 0.5
    assert c.back(0.6) == 0.0 and c.last == 0.6     # goes on from the new time


def test_a_clock_that_stops_is_said_once_and_its_return_too():
    w = ClockWatch(timeout=0.5)
    assert [w.update(0.0, s) for s in (0.0, 1.0, 2.0)] == [None] * 3    # not started yet
    assert w.update(1.0, 2.0) is None and w.update(1.1, 2.1) is None
    assert w.update(1.1, 2.5) is None                                    # 0.4 s still
    assert w.update(1.1, 2.7) == "stopped" and w.stopped
    assert w.update(1.1, 9.0) is None                                    # said once
    assert w.update(0.005, 9.1) == "running" and not w.stopped           # back (restarted)
