"""Print docs/controller.md's transition table, its reasons and the state diagram from
grasp_controller.state_machine (a test checks that the file holds them)::

    tools/bootstrap.sh python tools/docs_states.py
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from grasp_controller.state_machine import REASONS, TRANSITIONS, Input, State  # noqa: E402

NAMES = {Input.OPEN: "H open", Input.CLOSE: "H close", Input.NONE: "no signal",
         Input.CONTACT: "contact", Input.LOST: "loss of contact", Input.GRASP: "grasp change"}


def transition_table() -> str:
    """Every state x every input: the next state, or 'stay'."""
    rows = ["| state | " + " | ".join(NAMES[i] for i in Input) + " |",
            "|---" * (len(Input) + 1) + "|"]
    for s in State:
        cells = [("**" + TRANSITIONS[(s, i)].title + "**") if TRANSITIONS[(s, i)] != s
                 else "stay" for i in Input]
        rows.append(f"| {s.title} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def reasons_table() -> str:
    """Why each non-trivial row is what it is."""
    rows = ["| row | why |", "|---|---|"]
    for (s, i), why in REASONS.items():
        rows.append(f"| {s.title}, {NAMES[i]} -> {TRANSITIONS[(s, i)].title} | {why} |")
    return "\n".join(rows)


def diagram() -> str:
    """The state machine drawn as a mermaid state diagram."""
    rows = ["```mermaid", "stateDiagram-v2", "    [*] --> Neutral"]
    rows += [f"    {s.title} --> {n.title}: {NAMES[i]}"
             for (s, i), n in TRANSITIONS.items() if n != s]
    return "\n".join(rows + ["```"])


def main():
    print(transition_table() + "\n\n" + reasons_table() + "\n\n" + diagram())


if __name__ == "__main__":
    main()
