"""What each suite factor may be (pure Python): a factor that becomes a node parameter
has that parameter's range (its name and range here; a test checks them against the
nodes' own specifications), the others a range of their own. :func:`check_factor`
checks a factor's values, a range's ends included, when a suite is loaded, so that a bad
value is one line before any trial runs.
"""
from __future__ import annotations

from emg_hand_sim.common.params import Param, ParameterError, check
from emg_hand_sim.evaluation.trial import DISTURBANCES

#: [N] the largest pull on the object a suite may ask for, per axis.
MAX_PULL = 100.0

#: factor -> (node, its parameter of that name and range), for factors that are one.
NODE_PARAMETERS = {
    "mass": ("hand_sim", Param("object_mass", 0.03, "kg", "", low=0.0, high=5.0)),
    "hand_length": ("hand_sim", Param("hand_length", 0.19, "m", "", low=0.1, high=0.3)),
    "hand_breadth": ("hand_sim", Param("hand_breadth", 0.09, "m", "", low=0.05, high=0.15)),
    "contact_normal": ("hand_sim", Param("contact_normal", "solved", "", "",
                                         choices=("solved", "per_contact"))),
    "contact_stiffness": ("hand_sim", Param("contact_stiffness", 1.0, "N/m", "", low=1.0,
                                            high=1e6)),
    "contact_damping": ("hand_sim", Param("contact_damping", 1.0, "N s/m", "", low=0.0,
                                          high=1e4)),
    "subject_seed": ("emg_source", Param("subject_seed", 1, "1", "", low=0, high=2**31 - 1)),
    "session_seed": ("emg_source", Param("session_seed", 1, "1", "", low=0, high=2**31 - 1)),
    "electrode_shift_deg": ("emg_source", Param("electrode_shift_deg", 0.0, "deg", "",
                                                low=-360.0, high=360.0)),
    "amplifier_noise": ("emg_source", Param("amplifier_noise", 0.0, "V", "", low=0.0,
                                            high=0.1)),
    "max_torque": ("grasp_controller", Param("max_torque", 0.15, "N m", "", low=0.001,
                                             high=5.0)),
    "closing_speed": ("grasp_controller", Param("closing_speed", 2.0, "rad/s", "",
                                                low=0.01, high=20.0)),
    "flexed_torque": ("grasp_controller", Param("flexed_torque", 0.15, "N m", "", low=0.0,
                                                high=5.0)),
    "flexing_rate": ("grasp_controller", Param("flexing_rate", 0.15, "N m/s", "",
                                               low=0.001, high=100.0)),
    "slip_gain": ("grasp_controller", Param("slip_gain", 0.05, "N m/s", "", low=0.0,
                                            high=10.0)),
}

#: The factors that are no node's parameter.
OWN = {
    "level": Param("level", 0.6, "1", "the cues' contraction level", low=0.0, high=1.0),
    "pose_offset": Param("pose_offset", 0.0, "m", "the object's offset", low=0.0, high=0.05),
    "disturbance": Param("disturbance", "none", "", "", choices=DISTURBANCES),
    "moment_arm_scale": Param("moment_arm_scale", 1.0, "1", "", low=0.1, high=10.0),
    "stiffness_scale": Param("stiffness_scale", 1.0, "1", "", low=0.1, high=10.0),
    "friction_scale": Param("friction_scale", 1.0, "1", "", low=0.0, high=10.0),
    "pull": Param("pull", [0.0, 0.0, 1.0], "N", "", low=-MAX_PULL, high=MAX_PULL,
                  min_len=3, max_len=3),
    "reach_speed": Param("reach_speed", 0.5, "m/s", "the arm's peak speed", low=0.05,
                         high=2.0),
    "lift": Param("lift", 0.1, "m", "how high the object is lifted", low=0.02, high=0.3),
    "slow_speed": Param("slow_speed", 0.15, "m/s", "the arm's peak speed near the table",
                        low=0.02, high=1.0),
    "partition": Param("partition", 0.152, "m", "the Box and Block Test's partition's height",
                       low=0.0, high=0.3),
    "object_xy": Param("object_xy", [0.1, -0.1], "m", "where the object stands on the table",
                       low=-0.5, high=0.5, min_len=2, max_len=2),
    "carry": Param("carry", [0.0, 0.2], "m", "the target, from where the object stood",
                   low=-0.5, high=0.5, min_len=2, max_len=2),
    "approach_roll": Param("approach_roll", 180.0, "deg", "the forearm's roll from palm up",
                           low=0.0, high=180.0),
    "approach_pitch": Param("approach_pitch", 0.0, "deg", "the fingers' pitch down",
                            low=-90.0, high=90.0),
}

#: The factors whose every value is a vector (a list of them is a list of lists).
VECTORS = ("pull", "object_xy", "carry")


#: An object's fields, as hand_sim's object parameters accept them.
OBJECT_FIELDS = {
    "shape": Param("object_shape", "box", "", "", choices=("box", "sphere")),
    "size": Param("object_size", [0.01], "m", "", low=0.001, high=0.2, min_len=1, max_len=3),
    "mass": NODE_PARAMETERS["mass"][1],
    "position": Param("object_position", [0.0, 0.0, 0.0], "m", "", low=-1.0, high=1.0,
                      min_len=3, max_len=3),
}


def check_object(name: str, obj) -> None:
    """Raise ``ValueError`` naming the object and its field for a field hand_sim would
    refuse, or one it does not know."""
    if not isinstance(obj, dict) or "size" not in obj:
        raise ValueError(f"object '{name}': a mapping with a 'size'")
    unknown = sorted(set(obj) - set(OBJECT_FIELDS))
    if unknown:
        raise ValueError(f"object '{name}': unknown field(s) {unknown}; fields: "
                         f"{list(OBJECT_FIELDS)}")
    for field_, value in obj.items():
        try:
            check(OBJECT_FIELDS[field_], value)
        except ParameterError as exc:
            raise ValueError(f"object '{name}': {exc}") from None


def spec_of(factor: str) -> Param | None:
    """The accepted values of ``factor`` (None: checked elsewhere, as grasp, object and
    model_file are)."""
    if factor in NODE_PARAMETERS:
        return NODE_PARAMETERS[factor][1]
    return OWN.get(factor)


def check_factor(factor: str, values) -> None:
    """Raise ``ValueError`` naming the factor for a value it does not accept: each of a
    list's values, or a range's two ends."""
    p = spec_of(factor)
    if p is None:
        return
    numeric = isinstance(p.default, (int, float)) and not isinstance(p.default, bool)
    if isinstance(values, dict):
        ends = values.get("range")
        if not numeric or not (isinstance(ends, list) and len(ends) == 2):
            raise ValueError(f"factor '{factor}': a range is {{range: [low, high]}} of a "
                             f"number; accepted: {p.accepted()}")
        values = ends
    elif not isinstance(values, list) or (factor in VECTORS and values
                                          and not isinstance(values[0], list)):
        values = [values]
    where = (f" (the {NODE_PARAMETERS[factor][0]} parameter '{p.name}')"
             if factor in NODE_PARAMETERS else "")
    for v in values:
        try:
            check(p, v)
        except ParameterError as exc:
            raise ValueError(f"factor '{factor}'{where}: {exc}") from None
