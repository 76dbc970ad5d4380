"""The hand model: Table I, masses, the ellipsoid inertia tensor, joints and their ranges,
and the URDF that PyBullet loads."""
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from emg_hand_sim.hand.model import HandModel
from emg_hand_sim.hand.urdf import write_urdf

# Table I of Peerdeman et al., transcribed again here: (a, b, c) / (breadth, breadth, length).
PAPER_TABLE_I = """
thumb carpal 0.10 0.10 0.06
thumb metacarpal 0.07 0.08 0.13
index metacarpal 0.10 0.12 0.23
middle metacarpal 0.09 0.13 0.22
ring metacarpal 0.09 0.14 0.21
little metacarpal 0.08 0.13 0.21
thumb proximal 0.05 0.05 0.10
index proximal 0.05 0.05 0.12
middle proximal 0.06 0.05 0.13
ring proximal 0.06 0.05 0.12
little proximal 0.05 0.05 0.10
index intermediate 0.05 0.05 0.07
middle intermediate 0.05 0.05 0.09
ring intermediate 0.04 0.05 0.08
little intermediate 0.04 0.04 0.06
thumb distal 0.05 0.06 0.08
index distal 0.04 0.05 0.05
middle distal 0.04 0.05 0.05
ring distal 0.04 0.05 0.05
little distal 0.04 0.04 0.05
"""


def test_segments_are_table_one():
    h = HandModel(length=0.2, breadth=0.09)
    rows = [r.split() for r in PAPER_TABLE_I.strip().splitlines()]
    assert len(h.segments) == len(rows) == 20 - 1 + 1 - 1 + 1  # 19 bones + thumb carpal = 20
    for digit, bone, a, b, c in rows:
        seg = h.segments[f"{digit}_{bone}"]
        assert seg.radii == pytest.approx((float(a) * 0.09, float(b) * 0.09, float(c) * 0.2))


def test_masses_from_the_literature():
    h = HandModel(body_mass=80.0)
    assert h.total_mass() == pytest.approx(0.0061 * 80.0)
    # In proportion to the ellipsoid volumes.
    v = {n: s.radii[0] * s.radii[1] * s.radii[2] for n, s in h.segments.items()}
    ratio = [s.mass / v[n] for n, s in h.segments.items()]
    assert np.ptp(ratio) < 1e-9 * np.mean(ratio)


def test_inertia_is_the_homogeneous_ellipsoid_tensor_monte_carlo():
    # Independent: integrate r^2 dm over a uniform ellipsoid by Monte Carlo sampling.
    rng = np.random.default_rng(0)
    h = HandModel()
    for name in ("index_proximal", "thumb_carpal", "middle_metacarpal"):
        seg = h.segments[name]
        a, b, c = seg.radii
        pts = rng.uniform(-1, 1, (400000, 3))
        pts = pts[np.sum(pts ** 2, axis=1) <= 1] * [a, b, c]
        x, y, z = pts.T
        mc = seg.mass * np.array([np.mean(y * y + z * z), np.mean(x * x + z * z),
                                  np.mean(x * x + y * y)])
        assert np.allclose(seg.inertia, mc, rtol=0.01), (name, seg.inertia, mc)


#: [deg] The cited ranges of motion, transcribed here from the sources: active flexion
#: from the straight digit, Hume et al. 1990 (MCP 0-100, taken as the AAOS's 90; PIP
#: 0-105; DIP 0-85; thumb MCP 0-56; IP 0-73); abduction, AAOS 1965 (fingers 20 each way,
#: thumb CMC palmar abduction 0-70, CMC flexion 0-45, thumb MCP 10 each way); the wrist,
#: AAOS (pronation and supination 80, flexion 80, extension 70).
CITED_DEG = {
    "mcp_flex": (0, 90), "mcp_abd": (-20, 20), "pip_flex": (0, 105), "dip_flex": (0, 85),
    "thumb_cmc_flex": (0, 45), "thumb_cmc_abd": (0, 70), "thumb_mcp_flex": (0, 56),
    "thumb_mcp_abd": (-10, 10), "thumb_ip_flex": (0, 73),
    "wrist_rotation": (-80, 80), "wrist_flexion": (-70, 80),
}


def test_joints_named_after_the_anatomy_with_cited_ranges():
    h = HandModel()
    names = [j.name for j in h.hand_joints]
    assert len(names) == 21
    for f in ("index", "middle", "ring", "little"):
        for j in ("mcp_flex", "mcp_abd", "pip_flex", "dip_flex"):
            assert f"{f}_{j}" in names
    for j in ("thumb_cmc_flex", "thumb_cmc_abd", "thumb_mcp_flex", "thumb_mcp_abd",
              "thumb_ip_flex"):
        assert j in names
    assert {"wrist_rotation", "wrist_flexion"} <= set(h.joint_names)
    for j in h.movable_joints:
        assert j.lower < j.upper
        key = j.name if j.name in CITED_DEG else "_".join(j.name.split("_")[1:])
        assert (math.degrees(j.lower), math.degrees(j.upper)) == \
            pytest.approx(CITED_DEG[key], abs=1e-9), j.name


def test_urdf_matches_the_model_and_loads_in_pybullet(tmp_path):
    import pybullet as p
    h = HandModel()
    path = write_urdf(h, tmp_path)
    root = ET.parse(path).getroot()
    joints = {j.get("name"): j for j in root.findall("joint")}
    for mj in h.movable_joints:
        lim = joints[mj.name].find("limit")
        assert float(lim.get("lower")) == pytest.approx(mj.lower)
        assert float(lim.get("upper")) == pytest.approx(mj.upper)
    c = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(str(path), useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE,
                          physicsClientId=c)
        revolute = {}
        for i in range(p.getNumJoints(body, physicsClientId=c)):
            info = p.getJointInfo(body, i, physicsClientId=c)
            if info[2] == p.JOINT_REVOLUTE:
                revolute[info[1].decode()] = i
            link = info[12].decode()
            if link in h.segments:
                dyn = p.getDynamicsInfo(body, i, physicsClientId=c)
                assert dyn[0] == pytest.approx(h.segments[link].mass, rel=1e-6)
                assert np.allclose(dyn[2], h.segments[link].inertia, rtol=1e-6)
        assert set(revolute) == set(h.joint_names) and len(revolute) == 23
    finally:
        p.disconnect(physicsClientId=c)


def test_digit_moving_excludes_the_palm():
    """Contacts count for a digit only on segments its flexion moves: the finger
    metacarpals and the thumb's carpal are the palm; the thumb's metacarpal moves (CMC)."""
    from emg_hand_sim.hand.model import DIGITS, HandModel
    m = HandModel()
    assert m.digit_moving("thumb_metacarpal") == "thumb"
    assert m.digit_moving("thumb_carpal") is None
    for d in DIGITS[1:]:
        assert m.digit_moving(f"{d}_metacarpal") is None
        for bone in ("proximal", "intermediate", "distal"):
            assert m.digit_moving(f"{d}_{bone}") == d
    assert m.digit_moving("object") is None
