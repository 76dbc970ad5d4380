"""``hand-render``: an offscreen PNG of the hand in a given state (PyBullet's CPU renderer,
no display, no GPU).

    hand-render OUT.png [--joint index_mcp_flex=1.2 ...] [--object x,y,z]
    hand-render OUT.png --bag BAG [--time T]      # the state recorded at time T (default: last)

The state is joint angles (sensor_msgs/JointState names) and the object's position; from
a bag, the last /joint_states and /object/pose at or before T (seconds from the bag's first
joint state).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def render_state(out, joints: dict, object_position=None, object_orientation=None,
                 width=640, height=480, **camera) -> Path:
    from emg_hand_sim.simulation import HandSimulation, ObjectSpec, SimConfig
    spec = ObjectSpec()
    if object_position is not None:
        spec = ObjectSpec(position=tuple(object_position))
    sim = HandSimulation(SimConfig(), spec)
    try:
        unknown = [j for j in joints if j not in sim.joint_index]
        if unknown:
            raise ValueError(f"unknown joint(s) {unknown}; joints: {', '.join(sim.joint_names)}")
        for name, q in joints.items():
            sim.p.resetJointState(sim.hand, sim.joint_index[name], float(q),
                                  physicsClientId=sim.client)
        if object_position is not None and sim.object is not None:
            orn = object_orientation if object_orientation is not None else (0, 0, 0, 1)
            sim.p.resetBasePositionAndOrientation(sim.object, list(object_position), list(orn),
                                                  physicsClientId=sim.client)
        cam = dict(target=(0.09, 0.0, 0.02), distance=0.28, yaw=35.0, pitch=-30.0)
        cam.update(camera)
        return sim.render(out, width, height, **cam)
    finally:
        sim.close()


def state_from_bag(bag, at: float | None = None):
    from emg_hand_sim.recording import read_bag, stamp_sec
    msgs = read_bag(bag, {"/joint_states", "/object/pose"})
    js = [m for _, m in msgs.get("/joint_states", [])]
    if not js:
        raise ValueError(f"{bag}: no /joint_states")
    t0 = stamp_sec(js[0].header)
    pick = js[-1] if at is None else [m for m in js if stamp_sec(m.header) - t0 <= at][-1]
    t = stamp_sec(pick.header)
    joints = dict(zip(pick.name, pick.position))
    poses = [m for _, m in msgs.get("/object/pose", []) if stamp_sec(m.header) <= t]
    pos = orn = None
    if poses:
        q = poses[-1].pose
        pos = (q.position.x, q.position.y, q.position.z)
        orn = (q.orientation.x, q.orientation.y, q.orientation.z, q.orientation.w)
    return joints, pos, orn


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="hand-render", description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--joint", action="append", default=[], help="name=angle [rad]")
    ap.add_argument("--object", default=None, help="x,y,z [m]")
    ap.add_argument("--bag", default=None)
    ap.add_argument("--time", type=float, default=None, help="[s] from the bag's start")
    a = ap.parse_args(argv)
    orn = None
    if a.bag:
        joints, pos, orn = state_from_bag(a.bag, a.time)
    else:
        joints = {}
        for item in a.joint:
            name, _, value = item.partition("=")
            joints[name] = float(value)
        pos = tuple(float(v) for v in a.object.split(",")) if a.object else None
    print(render_state(a.out, joints, pos, orn))
    return 0


if __name__ == "__main__":
    sys.exit(main())
