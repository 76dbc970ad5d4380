"""The Fig. 3 state machine: every state x every input, table-driven, and properties over
random input sequences (hypothesis)."""
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grasp_controller.state_machine import (OPEN_STATES, REASONS, TRANSITIONS, GraspStateMachine,
                                            Input, State, classify)

NEU, CLO, HLD, EXT, SQZ, OPG = State   # Neutral, Closing, Hold, Extend, Squeeze, Opening
OPEN, CLOSE, NONE, CONTACT, LOST, GRASP = Input

# The expected table, written out independently of the module (rows: state; columns: OPEN,
# CLOSE, NONE, CONTACT, LOST, GRASP -> next state). GRASP never changes the state.
EXPECTED = {
    NEU: (EXT, CLO, NEU, NEU, NEU, NEU),
    CLO: (NEU, CLO, CLO, HLD, CLO, CLO),
    HLD: (OPG, SQZ, HLD, HLD, CLO, HLD),
    SQZ: (OPG, SQZ, HLD, SQZ, CLO, SQZ),
    EXT: (EXT, CLO, NEU, EXT, EXT, EXT),
    OPG: (OPG, CLO, NEU, OPG, OPG, OPG),
}


@pytest.mark.parametrize("state", list(State))
@pytest.mark.parametrize("inp", list(Input))
def test_every_transition(state, inp):
    sm = GraspStateMachine(grasp="lateral")
    sm.state = state
    sm.feed(inp, new_grasp="tripod")
    assert sm.state == EXPECTED[state][int(inp)]
    assert TRANSITIONS[(state, inp)] == EXPECTED[state][int(inp)]
    # The grasp changes only while open.
    assert sm.grasp == ("tripod" if inp == GRASP and state in OPEN_STATES else "lateral")


def test_every_row_that_changes_something_is_explained():
    for (s, i), nxt in TRANSITIONS.items():
        if nxt != s or i == GRASP or (s, i) in ((CLO, NONE), (HLD, NONE)):
            assert (s, i) in REASONS, (s, i)


@pytest.mark.parametrize("state", [NEU, EXT, OPG])
def test_no_closing_without_a_grasp(state):
    sm = GraspStateMachine(grasp="")
    sm.state = state
    assert not sm.feed(CLOSE) and sm.state == state


def test_dashed_states_exit_without_signal():
    for state, back in ((SQZ, HLD), (EXT, NEU), (OPG, NEU)):
        sm = GraspStateMachine("power")
        sm.state = state
        assert sm.feed(NONE) and sm.state == back


def test_classify_signal():
    assert classify(0.5, 0.1) == CLOSE and classify(-0.5, 0.1) == OPEN
    assert classify(0.05, 0.1) == NONE and classify(None, 0.1) == NONE


def test_the_papers_lateral_sequence():
    # Fig. 7: grasp selection (Neutral, preshape), close signal (Closing), contact (Hold).
    sm = GraspStateMachine()
    sm.feed(GRASP, new_grasp="lateral")
    assert sm.state == NEU and sm.grasp == "lateral"
    sm.feed(CLOSE)
    assert sm.state == CLO
    for _ in range(10):
        sm.feed(NONE)
    assert sm.state == CLO                       # Closing goes on by itself
    sm.feed(CONTACT)
    assert sm.state == HLD
    sm.feed(OPEN)
    sm.feed(NONE)
    assert sm.state == NEU


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(list(Input)),
                          st.sampled_from(["", "lateral", "tripod", "power"])), max_size=60))
def test_invariants_over_random_sequences(seq):
    sm = GraspStateMachine()
    for inp, g in seq:
        before_state, before_grasp = sm.state, sm.grasp
        sm.feed(inp, new_grasp=g)
        # No Closing (or any closed state) without a selected grasp.
        if sm.state in (CLO, HLD, SQZ):
            assert sm.grasp
        # The grasp changes only while the hand is open.
        if sm.grasp != before_grasp:
            assert before_state in OPEN_STATES and inp == GRASP
        # Hold and Squeeze are reached only from Closing (contact) or each other.
        if sm.state == HLD and before_state != HLD:
            assert before_state in (CLO, SQZ)
        if sm.state == SQZ and before_state != SQZ:
            assert before_state == HLD
        # A state change always follows the table.
        if sm.state != before_state:
            assert TRANSITIONS[(before_state, inp)] == sm.state
