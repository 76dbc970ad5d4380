"""The simulator's settings (:class:`SimConfig`), which the hand_sim node's parameters
fill (:mod:`emg_hand_sim.nodes.hand_sim`)."""
from __future__ import annotations

from dataclasses import dataclass, field

from emg_hand_sim.hand.bond_graph import TendonDesign
from emg_hand_sim.hand.model import DEFAULT_BREADTH, DEFAULT_LENGTH
from emg_hand_sim.simulator.contact import ContactParameters

GRAVITY = 9.81                  # [m/s^2]
BACKENDS = ("compiled", "numpy")
CONTACT_MODELS = ("ellipsoid", "bullet")
CONTACT_NORMALS = ("per_contact", "solved")


@dataclass
class SimConfig:
    """The simulator's settings."""

    physics_rate: float = 1000.0            # [Hz]
    contact_model: str = "ellipsoid"        # "ellipsoid" or "bullet"
    # The ellipsoid model's normal forces: "per_contact", each over its pair's own
    # effective mass, or "solved", all together with the joints' implicit step and the
    # object (contact_solve: a static load rests at F / k)
    contact_normal: str = "solved"
    contact: ContactParameters = field(default_factory=ContactParameters)
    gravity: float = GRAVITY                # [m/s^2]
    preshape_max_torque: float = 0.5        # [N m] of the position-controlled hand joints
    wrist_max_torque: float = 5.0           # [N m] of the wrist joints
    preshape_speed: float = 2.0             # [rad/s] default speed limit
    # [rad/s] beyond this the state "exploded" (Bullet clamps joint speeds at 100 rad/s)
    max_speed: float = 95.0
    hand_length: float = DEFAULT_LENGTH     # [m]
    hand_breadth: float = DEFAULT_BREADTH   # [m]
    tendon: TendonDesign = field(default_factory=TendonDesign)   # the digits' bond graphs
    self_contact: bool = True
    # "compiled": the contact model as machine code in the one-call step (step,
    # contact_compiled); "numpy": the same computation in numpy, its reference
    # (reference_step).
    contact_backend: str = "compiled"
    # [m] the table's top under the hand: the object's contact with it is Bullet's, the
    # hand's the paper's ellipsoid-plane contact
    table_height: float = -0.08
    # Fixtures on the table the object meets (Bullet's contact), each a box (centre [m],
    # half extents [m]), as a test's walls and partition: the hand's contact with them is
    # not modelled (a task keeps the hand clear of them)
    fixtures: tuple = ()

    def __post_init__(self):
        allowed = {"contact_model": CONTACT_MODELS, "contact_normal": CONTACT_NORMALS,
                   "contact_backend": BACKENDS}
        for name, choices in allowed.items():
            if getattr(self, name) not in choices:
                raise ValueError(f"{name} '{getattr(self, name)}': one of {list(choices)}")
