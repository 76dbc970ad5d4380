"""The stale bound of the deciding stages (emg_hand_sim.common.freshness): a message is
judged by its EMG's age on the receiver's clock, at every boundary of the verdicts."""
import pytest

from emg_hand_sim.common.freshness import (AHEAD, FRESH, NO_CLOCK, OTHER, OTHER_CLOCK, STALE,
                                           Freshness)


@pytest.mark.parametrize("age, verdict", [
    (0.0, FRESH), (0.25, FRESH), (0.2501, STALE), (3.0, STALE),
    (-0.25, FRESH), (-0.2501, AHEAD), (-5.0, AHEAD),
    (OTHER_CLOCK + 1.0, OTHER), (-(OTHER_CLOCK + 1.0), OTHER),
    # simulated time (100 s) judged against wall time, and the other way round
    (1.7e9 - 100.0, OTHER), (100.0 - 1.7e9, OTHER)])
def test_a_message_is_judged_by_the_age_of_its_emg(age, verdict):
    f = Freshness(0.25)
    now = 1000.0
    assert f.judge(now - age, now) == verdict
    assert f.stale == (verdict != FRESH)
    assert f.age == pytest.approx(age)


def test_nothing_is_fresh_before_the_receivers_clock_started():
    f = Freshness(0.25)
    assert f.judge(0.0, 0.0) == NO_CLOCK and f.stale
    assert f.judge(0.1, 0.1) == FRESH


def test_the_stale_flag_follows_the_last_message_and_the_rejections_are_counted():
    f = Freshness(0.1)
    assert f.judge(9.0, 10.0) == STALE and f.stale
    assert f.judge(9.5, 10.0) == STALE and f.stale
    assert f.judge(9.95, 10.0) == FRESH and not f.stale
    assert f.rejected == 2


def test_each_verdict_is_explained_with_the_bound_and_the_way_out():
    f = Freshness(0.25)
    f.judge(7.0, 10.0)
    assert "3.000 s old" in f.explain(STALE, "sensing vector")
    assert "stale_after 0.25 s" in f.explain(STALE, "sensing vector")
    f.judge(1.7e9, 10.0)
    assert "use_sim_time" in f.explain(OTHER, "sensing vector")
    f.judge(11.0, 10.0)
    assert "1.000 s ahead" in f.explain(AHEAD, "sensing vector")


def test_what_is_said_the_other_clock_once_and_nothing_of_the_fresh():
    f = Freshness(0.25)
    assert f.report(f.judge(9.9, 10.0), "window") is None
    assert f.report(f.judge(0.0, 0.0), "window") is None           # no clock yet
    assert "use_sim_time" in f.report(f.judge(1.7e9, 10.0), "window")
    assert f.report(f.judge(1.7e9, 10.0), "window") is None        # once
    assert "old by its EMG" in f.report(f.judge(7.0, 10.0), "window")
    assert "old by its EMG" in f.report(f.judge(7.0, 10.0), "window")   # each time


def test_taking_a_message_says_why_not_and_whether_the_stale_flag_changed():
    f, said = Freshness(0.25), []
    assert f.take(9.9, 10.0, "window", lambda k, t: said.append(k)) and not f.changed
    assert not f.take(7.0, 10.0, "window", lambda k, t: said.append(k)) and f.changed
    assert not f.take(7.5, 10.0, "window", lambda k, t: said.append(k)) and not f.changed
    assert f.take(9.95, 10.0, "window", lambda k, t: said.append(k)) and f.changed
    assert said == [STALE, STALE]


@pytest.mark.parametrize("bound", [0.0, -1.0, float("nan")])
def test_a_bound_that_is_not_positive_is_refused(bound):
    with pytest.raises(ValueError):
        Freshness(bound)
