"""Print the README's transition table and diagram from grasp_controller.state_machine."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from grasp_controller.state_machine import REASONS, TRANSITIONS, Input, State  # noqa: E402

NAMES = {Input.OPEN: "H open", Input.CLOSE: "H close", Input.NONE: "no signal",
         Input.CONTACT: "contact", Input.LOST: "loss of contact", Input.GRASP: "grasp change"}


def main():
    print("| state | " + " | ".join(NAMES[i] for i in Input) + " |")
    print("|---" * (len(Input) + 1) + "|")
    for s in State:
        cells = []
        for i in Input:
            n = TRANSITIONS[(s, i)]
            cells.append(("**" + n.title + "**") if n != s else "stay")
        print(f"| {s.title} | " + " | ".join(cells) + " |")
    print()
    print("| row | why |")
    print("|---|---|")
    for (s, i), why in REASONS.items():
        print(f"| {s.title}, {NAMES[i]} -> {TRANSITIONS[(s, i)].title} | {why} |")
    print()
    print("```mermaid")
    print("stateDiagram-v2")
    print("    [*] --> Neutral")
    for (s, i), n in TRANSITIONS.items():
        if n != s:
            print(f"    {s.title} --> {n.title}: {NAMES[i]}")
    print("```")


if __name__ == "__main__":
    main()
