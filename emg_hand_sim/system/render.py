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

CAMERA = dict(target=(0.09, 0.0, 0.02), distance=0.28, yaw=35.0, pitch=-30.0)


def render(sim, path, width: int = 640, height: int = 480, target=(0.1, 0.0, 0.0),
           distance: float = 0.35, yaw: float = 50.0, pitch: float = -35.0) -> Path:
    """An offscreen PNG of a simulation's current state from PyBullet's CPU renderer
    (TinyRenderer: no display, no GPU)."""
    pb, c = sim.pb, sim.picture_client()
    view = pb.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0, 2,
                                                physicsClientId=c)
    proj = pb.computeProjectionMatrixFOV(45, width / height, 0.01, 5.0, physicsClientId=c)
    _, _, rgba, _, _ = pb.getCameraImage(width, height, view, proj,
                                         renderer=pb.ER_TINY_RENDERER, physicsClientId=c)
    img = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3]
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    plt.imsave(path, img)
    return path


def render_state(out, joints: dict, object_position=None, object_orientation=None,
                 width=640, height=480, **camera) -> Path:
    """A picture of the hand at the joint angles [rad] and the object at its pose."""
    from emg_hand_sim.simulator.simulation import HandSimulation, ObjectSpec, SimConfig
    spec = ObjectSpec()
    if object_position is not None:
        spec = ObjectSpec(position=tuple(object_position))
    sim = HandSimulation(SimConfig(), spec)
    try:
        sim.set_joint_positions(joints)
        if object_position is not None and sim.object is not None:
            orn = object_orientation if object_orientation is not None else (0, 0, 0, 1)
            sim.set_object_pose(object_position, orn)
        return render(sim, out, width, height, **{**CAMERA, **camera})
    finally:
        sim.close()


def state_from_bag(bag, at: float | None = None):
    """Joint angles, object position and orientation recorded in a bag at ``at`` s from
    its first joint state (the last, when None)."""
    from emg_hand_sim.common.stamps import header_sec
    from emg_hand_sim.forearm.recording import read_bag
    msgs = read_bag(bag, {"/joint_states", "/object/pose"})
    js = [m for _, m in msgs.get("/joint_states", [])]
    if not js:
        raise ValueError(f"{bag}: no /joint_states")
    t0 = header_sec(js[0].header)
    pick = js[-1] if at is None else [m for m in js if header_sec(m.header) - t0 <= at][-1]
    t = header_sec(pick.header)
    joints = dict(zip(pick.name, pick.position))
    poses = [m for _, m in msgs.get("/object/pose", []) if header_sec(m.header) <= t]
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
