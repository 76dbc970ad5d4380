"""What the paper's contact model knows of the scene, and what it tracks between steps.

Both back-ends (:mod:`~emg_hand_sim.simulator.contact_numpy`, the reference, and
:mod:`~emg_hand_sim.simulator.contact_compiled`, the default) take a :class:`ContactScene`
and share one signature::

    rows = backend(links, obj_state, apparent_inertia, tracked)

``links``: every link's state (:data:`~emg_hand_sim.simulator.kinematics.LINK_ROW`);
``obj_state``: the object's position, orientation (x, y, z, w), velocity and angular
velocity, or None; ``tracked``: the :class:`TrackedNormals`, moved on by the call.
``rows`` are the step's contacts (:func:`no_contacts` gives the layout); their torques
on the joints and their wrench on the object are the compiled kinematics'
(:func:`emg_hand_sim.simulator.kinematics.contact_wrenches`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from emg_hand_sim.simulator.contact import ContactParameters

OBJECT_MARGIN = 0.002     # [m] beyond its bounding sphere, no segment can touch the object
# Self contact: tip and middle phalanges of neighbouring digits, and thumb vs index.
NEIGHBOURS = (("thumb", "index"), ("index", "middle"), ("middle", "ring"), ("ring", "little"))


@dataclass
class ContactRecord:
    """One contact of a step: hand segment (a) against the object or another segment (b)."""

    body_a: str
    body_b: str
    point_a: np.ndarray
    point_b: np.ndarray
    normal: np.ndarray
    delta: float
    normal_force: float
    force: np.ndarray


def no_contacts():
    """No contact rows: (segment, other body) (0, 2); points on a and b, normal, force on
    b (0, 4, 3); Δ and normal force (0, 2)."""
    return np.zeros((0, 2), dtype=np.int64), np.zeros((0, 4, 3)), np.zeros((0, 2))


@dataclass
class ContactScene:
    """The hand's ellipsoids, the joints that move them, the object and the parameters."""

    seg_links: list            # Bullet link of each segment
    seg_radii: np.ndarray      # (S, 3) [m] the ellipsoids' semi-axes
    seg_chain: list            # per segment: (joint position, pivot segment) to the palm
    pair_i: np.ndarray         # self-contact pairs: segment i ...
    pair_j: np.ndarray         # ... against segment j
    params: ContactParameters
    dt: float                  # [s]
    obj_shape: str = ""        # "" (no object), "box" or "sphere"
    obj_half: np.ndarray = field(default_factory=lambda: np.zeros(3))  # [m] or (radius,)
    obj_mass: float = 0.0      # [kg]
    obj_inertia_min: float = 1.0    # [kg m^2]

    def __post_init__(self):
        #: [m] each segment's bounding radius, and each pair's summed bounding radii
        self.seg_bound = self.seg_radii.max(axis=1)
        self.pair_bound = self.seg_bound[self.pair_i] + self.seg_bound[self.pair_j]
        #: [m] segments whose centre lies farther than this plus their largest radius from
        #: the object's centre cannot touch it
        self.object_reach = float(np.linalg.norm(self.obj_half)) + OBJECT_MARGIN


@dataclass
class TrackedNormals:
    """The tracked closest-point normals: per segment against a sphere and per digit
    pair (``has``: a previous solution to start from); a pair is active while it is within
    reach of the solver."""

    obj_u: np.ndarray
    obj_has: np.ndarray
    pair_active: np.ndarray
    pair_u: np.ndarray
    pair_has: np.ndarray

    @classmethod
    def empty(cls, segments: int, pairs: int) -> "TrackedNormals":
        """Nothing tracked yet."""
        return cls(np.zeros((segments, 3)), np.zeros(segments, dtype=bool),
                   np.zeros(pairs, dtype=bool), np.zeros((pairs, 3)),
                   np.zeros(pairs, dtype=bool))

    def copy(self) -> "TrackedNormals":
        """An independent copy."""
        return TrackedNormals(*(x.copy() for x in self.arrays()))

    def arrays(self) -> tuple:
        """The five arrays, in the order of the fields."""
        return self.obj_u, self.obj_has, self.pair_active, self.pair_u, self.pair_has

    def forget(self) -> None:
        """Start every solution afresh (after a reset)."""
        self.pair_has[:] = False
        self.pair_active[:] = False
        self.obj_has[:] = False


def segment_chains(model, segments, joint_names) -> list:
    """For each segment: the movable joints between it and the palm (wrist excluded), each
    as (its position in ``joint_names``, the segment whose frame sits on its axis, for the
    lever to a contact)."""
    parent_joint = {j.child: j for j in model.joints}
    seg_idx = {s.name: k for k, s in enumerate(segments)}
    chains = []
    for s in segments:
        joints, link = [], s.name
        pivot = seg_idx.get(link)
        while link in parent_joint:
            j = parent_joint[link]
            if j.name in joint_names and not j.name.startswith("wrist"):
                if link in seg_idx:
                    pivot = seg_idx[link]
                joints.append((joint_names.index(j.name), pivot))
            link = j.parent
        chains.append(joints)
    return chains


def self_contact_pairs(segments) -> list:
    """The segment pairs of neighbouring digits that may touch: distal and middle
    phalanges (distal and proximal of the thumb) of one against the other's."""
    names = [s.name for s in segments]
    pairs = []
    for a, b in NEIGHBOURS:
        for sa in ("distal", "proximal") if a == "thumb" else ("distal", "intermediate"):
            for sb in ("distal", "intermediate"):
                pairs.append((names.index(f"{a}_{sa}"), names.index(f"{b}_{sb}")))
    return pairs
