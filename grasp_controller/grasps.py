"""The grasp library (``config/grasps.yaml``), validated against the hand model."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from emg_hand_sim.common.files import FileFault, load_yaml
from emg_hand_sim.hand.model import DIGITS, HandModel


class GraspLibraryError(ValueError):
    pass


@dataclass(frozen=True)
class Grasp:
    name: str
    preshape: dict          # joint -> target [rad]
    flexed: tuple           # actuators held flexed in the preshape
    closing: dict           # actuator -> delay [s] after entering Closing
    hold_torque: float      # [N m] per closing actuator in Hold, beyond its springs


def load_grasps(path, hand: HandModel | None = None, max_torque: float = math.inf) -> dict:
    """Load and validate: every joint and actuator name against the hand model, targets
    within the joints' ranges, delays >= 0, hold torque in (0, max_torque]."""
    hand = hand or HandModel()
    path = Path(path)
    try:
        data = load_yaml(path, "grasp library")
    except FileFault as exc:
        raise GraspLibraryError(str(exc)) from None
    if not isinstance(data, dict) or not data:
        raise GraspLibraryError(f"{path}: expected a mapping of grasp names")
    driven = set(hand.preshape_joints())
    out = {}
    for name, g in data.items():
        where = f"{path}: grasp '{name}'"
        if not isinstance(g, dict):
            raise GraspLibraryError(f"{where}: not a mapping")
        extra = set(g) - {"preshape", "flexed", "closing", "hold_torque"}
        if extra:
            raise GraspLibraryError(f"{where}: unknown key(s) {sorted(extra)}")
        pre = g.get("preshape") or {}
        for j, q in pre.items():
            if j not in driven:
                raise GraspLibraryError(f"{where}: preshape joint '{j}' is not a directly driven"
                                        f" joint of the hand; driven: {', '.join(sorted(driven))}")
            jt = hand.joint(j)
            if not isinstance(q, (int, float)) or not (jt.lower <= q <= jt.upper):
                raise GraspLibraryError(f"{where}: preshape {j} = {q!r} rad outside "
                                        f"[{jt.lower:.3f}, {jt.upper:.3f}]")
        flexed = tuple(g.get("flexed") or ())
        closing = dict(g.get("closing") or {})
        for a in flexed + tuple(closing):
            if a not in DIGITS:
                raise GraspLibraryError(f"{where}: unknown actuator '{a}'; actuators: "
                                        f"{', '.join(DIGITS)}")
        both = set(flexed) & set(closing)
        if both:
            raise GraspLibraryError(f"{where}: actuator(s) {sorted(both)} both flexed and closing")
        if not closing:
            raise GraspLibraryError(f"{where}: no closing actuators")
        for a, delay in closing.items():
            if not isinstance(delay, (int, float)) or delay < 0:
                raise GraspLibraryError(
                    f"{where}: closing delay of {a} = {delay!r} s must be >= 0")
        ht = g.get("hold_torque")
        if not isinstance(ht, (int, float)) or not (0 < ht <= max_torque):
            raise GraspLibraryError(f"{where}: hold_torque {ht!r} N m outside (0, {max_torque:g}]")
        out[name] = Grasp(name, {j: float(q) for j, q in pre.items()}, flexed,
                          {a: float(d) for a, d in closing.items()}, float(ht))
    return out
