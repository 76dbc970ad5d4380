"""The "held" criterion (emg_hand_sim.system.grip) on contacts made up to the rule."""
import pytest

from emg_hand_sim.hand.model import HandModel
from emg_hand_sim.system.grip import (digits_force, grip_force_needed, gripped_fraction,
                                      gripping)

HAND = HandModel()
NEED = grip_force_needed(0.05, 0.8)
THUMB = next(s for s in HAND.segments if HAND.digit_moving(s) == "thumb")
INDEX = next(s for s in HAND.segments if HAND.digit_moving(s) == "index")
PALM = next(s for s in HAND.segments if HAND.digit_moving(s) is None)


def test_the_force_needed_carries_the_weight_by_friction_on_two_sides():
    # 2 mu N = m g: 50 g at mu 0.8 needs 0.306 N.
    assert NEED == pytest.approx(0.05 * 9.81 / 1.6)


@pytest.mark.parametrize("contacts, held", [
    ([(THUMB, "object", 0.2), (INDEX, "object", 0.2)], True),       # two digits
    ([(THUMB, "object", 0.4), (PALM, "object", 0.5)], True),        # a digit and the palm
    ([(PALM, "object", 0.5)], False),                               # lying on the palm
    ([(THUMB, "object", 0.5)], False),                              # pushed from one side
    ([(THUMB, "object", 0.1), (PALM, "object", 0.5)], False),       # too light a press
    ([(THUMB, "object", 0.2), (INDEX, "table", 0.5)], False),       # not the object
    ([(THUMB, "object", 0.4), (INDEX, "object", 0.0)], False),      # a touch of no force
    ([], False)])
def test_gripping_needs_two_sides_and_the_digits_press(contacts, held):
    assert gripping(contacts, HAND, NEED) is held


def test_the_fraction_counts_messages():
    grip = [(THUMB, "object", 0.2), (INDEX, "object", 0.2)]
    assert gripped_fraction([grip, grip, [], grip], HAND, NEED) == 0.75
    assert gripped_fraction([], HAND, NEED) == 0.0


def test_the_digits_force_counts_the_digits_grip_not_the_palms_support():
    contacts = [(THUMB, "object", 0.4), (INDEX, "object", 0.3), (PALM, "object", 2.0),
                (INDEX, "table", 5.0), (THUMB, "object", -0.1)]
    assert digits_force(contacts, HAND) == pytest.approx(0.7)
    assert digits_force([(PALM, "object", 2.0)], HAND) == 0.0
