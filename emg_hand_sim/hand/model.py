"""The biomechanical hand of Peerdeman et al., Section III and Table I (pure Python).

Segments
    Every phalanx, metacarpal and the thumb's carpal is an ellipsoid with semi-axes
    ``(a, b, c)`` = Table I's ratios times the hand breadth (a: across the hand, b: palmar
    depth) and the hand length (c: along the segment). The default hand is 0.182 m long
    and 0.081 m broad: the means of male (0.189 m x 0.087 m) and female (0.175 m x
    0.076 m) adults in Greiner's anthropometric survey (1991, US Army personnel), the
    usual reference for average hand dimensions.
Masses
    The hand segment's mass from the inertial-parameter literature, 0.61 % of body mass
    (de Leva 1996, adjusting Zatsiorsky-Seluyanov; Dempster 1955 gives 0.6 %): 0.445 kg
    for the default 73 kg adult. It is split over the 19 ellipsoids in proportion to their
    volumes ``4/3 pi a b c``, which lumps the palm's soft tissue (not an ellipsoid of
    Table I) into them. (Homogeneous ellipsoids at the hand's density, 1.16 g/cm^3, would
    weigh only 0.083 kg together: Table I's ellipsoids are slender.)
Inertia
    The homogeneous-ellipsoid tensor of the paper: ``Ixx = 0.2 m (b^2 + c^2)``,
    ``Iyy = 0.2 m (a^2 + c^2)``, ``Izz = 0.2 m (a^2 + b^2)`` about the centre, all other
    components 0, in the segment frame (x across, y palmar depth, z along the segment).
Joints
    Fingers: MCP flexion/extension and abduction/adduction, PIP and DIP flexion. Thumb:
    CMC and MCP each flexion/extension and abduction/adduction, IP flexion. 21 joints,
    plus the wrist (rotation, flexion/extension; the paper's future work). Ranges of
    motion: active ranges of Hume et al. (1990, "Functional range of motion of the joints
    of the hand", J Hand Surg 15A) and the AAOS (1965, "Joint Motion: Method of Measuring
    and Recording") — the paper's own references [27], [28] are of the same kind.
Frames
    Hand frame: origin at the wrist joint centre, z towards the fingertips, y out of the
    palm (palmar), x towards the thumb (radial) for a right hand.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field


#: Table I: (a, b, c) ratios; a, b relative to hand breadth, c relative to hand length.
TABLE_I: dict[str, dict[str, tuple[float, float, float]]] = {
    "thumb": {"carpal": (0.10, 0.10, 0.06), "metacarpal": (0.07, 0.08, 0.13),
              "proximal": (0.05, 0.05, 0.10), "distal": (0.05, 0.06, 0.08)},
    "index": {"metacarpal": (0.10, 0.12, 0.23), "proximal": (0.05, 0.05, 0.12),
              "intermediate": (0.05, 0.05, 0.07), "distal": (0.04, 0.05, 0.05)},
    "middle": {"metacarpal": (0.09, 0.13, 0.22), "proximal": (0.06, 0.05, 0.13),
               "intermediate": (0.05, 0.05, 0.09), "distal": (0.04, 0.05, 0.05)},
    "ring": {"metacarpal": (0.09, 0.14, 0.21), "proximal": (0.06, 0.05, 0.12),
             "intermediate": (0.04, 0.05, 0.08), "distal": (0.04, 0.05, 0.05)},
    "little": {"metacarpal": (0.08, 0.13, 0.21), "proximal": (0.05, 0.05, 0.10),
               "intermediate": (0.04, 0.04, 0.06), "distal": (0.04, 0.04, 0.05)},
}

FINGERS = ("index", "middle", "ring", "little")
DIGITS = ("thumb",) + FINGERS
DENSITY = 1160.0            # [kg/m^3] hand segment, Dempster (1955)
HAND_MASS_FRACTION = 0.0061  # of body mass, de Leva (1996)
DEFAULT_BODY_MASS = 73.0    # [kg]
DEFAULT_LENGTH = 0.182      # [m] Greiner (1991), mean of male and female
DEFAULT_BREADTH = 0.081     # [m]

D = math.pi / 180.0
#: Joint ranges of motion [rad] (lower, upper): flexion and abduction positive. Active
#: flexion from the straight (neutral) position, Hume et al. 1990 (MCP 0-100 -> 90 as in
#: the AAOS, PIP 0-105, DIP 0-85, thumb MCP 0-56, IP 0-73 deg); abduction AAOS 1965
#: (fingers about 20 each way, thumb CMC palmar abduction 0-70, thumb CMC flexion 0-45).
#: Passive hyperextension (MCP up to 45 deg) is not actuated and not modelled: the
#: flexion joints' lower limit is the straight digit, the rest pose of the paper.
RANGES = {
    "mcp_flex": (0.0, 90 * D), "mcp_abd": (-20 * D, 20 * D),
    "pip_flex": (0.0, 105 * D), "dip_flex": (0.0, 85 * D),
    "thumb_cmc_flex": (0.0, 45 * D), "thumb_cmc_abd": (0.0, 70 * D),
    "thumb_mcp_flex": (0.0, 56 * D), "thumb_mcp_abd": (-10 * D, 10 * D),
    "thumb_ip_flex": (0.0, 73 * D),
    # Wrist (AAOS): pronation 80 / supination 80, flexion 80 / extension 70 deg.
    "wrist_rotation": (-80 * D, 80 * D), "wrist_flexion": (-70 * D, 80 * D),
}


@dataclass(frozen=True)
class Segment:
    name: str                 # link name, e.g. "index_proximal"
    digit: str
    bone: str
    radii: tuple[float, float, float]   # [m] semi-axes a, b, c
    mass: float               # [kg]
    inertia: tuple[float, float, float]  # [kg m^2] Ixx, Iyy, Izz about the centre

    @property
    def length(self) -> float:
        return 2.0 * self.radii[2]


@dataclass(frozen=True)
class Joint:
    name: str                 # e.g. "index_mcp_flex"
    parent: str
    child: str
    axis: tuple[float, float, float]    # in the parent-side joint frame
    origin_xyz: tuple[float, float, float]  # [m] in the parent link frame
    origin_rpy: tuple[float, float, float]
    lower: float              # [rad]
    upper: float
    kind: str                 # "flexion", "abduction", "wrist"
    digit: str = ""


def ellipsoid_mass(radii, density=DENSITY) -> float:
    a, b, c = radii
    return density * 4.0 / 3.0 * math.pi * a * b * c


def ellipsoid_inertia(mass, radii) -> tuple[float, float, float]:
    """Peerdeman et al.: Ixx = 0.2 m (b^2 + c^2), Iyy = 0.2 m (a^2 + c^2),
    Izz = 0.2 m (a^2 + b^2)."""
    a, b, c = radii
    return (0.2 * mass * (b * b + c * c), 0.2 * mass * (a * a + c * c),
            0.2 * mass * (a * a + b * b))


@dataclass
class HandModel:
    length: float = DEFAULT_LENGTH
    breadth: float = DEFAULT_BREADTH
    body_mass: float = DEFAULT_BODY_MASS
    segments: dict = field(default_factory=dict)
    joints: list = field(default_factory=list)

    def __post_init__(self):
        if not (0.1 <= self.length <= 0.3 and 0.05 <= self.breadth <= 0.15
                and 20.0 <= self.body_mass <= 200.0):
            raise ValueError(f"hand length {self.length} m / breadth {self.breadth} m / body "
                             f"mass {self.body_mass} kg outside [0.1, 0.3] / [0.05, 0.15] / "
                             f"[20, 200]")
        self._build()
        self._digit_moving = {s: self._find_digit_moving(s) for s in self.segments}

    # ------------------------------------------------------------------ segments
    def radii(self, digit: str, bone: str) -> tuple[float, float, float]:
        ra, rb, rc = TABLE_I[digit][bone]
        return (ra * self.breadth, rb * self.breadth, rc * self.length)

    @property
    def hand_mass(self) -> float:
        return HAND_MASS_FRACTION * self.body_mass

    def _build(self):
        self.segments = self._segments()
        self.joints = self._wrist_joints() + [j for f in FINGERS for j in self._finger_joints(f)]
        self.joints += self._thumb_joints()

    def _segments(self) -> dict:
        """Every segment of Table I, the hand's mass shared in proportion to volume."""
        volumes = {(d, b): ellipsoid_mass(self.radii(d, b), 1.0)
                   for d, bones in TABLE_I.items() for b in bones}
        total = sum(volumes.values())
        segs = {}
        for (digit, bone), v in volumes.items():
            r = self.radii(digit, bone)
            m = self.hand_mass * v / total
            segs[f"{digit}_{bone}"] = Segment(f"{digit}_{bone}", digit, bone, r, m,
                                              ellipsoid_inertia(m, r))
        return segs

    @staticmethod
    def _wrist_joints() -> list:
        """Wrist: forearm -> wrist_link (rotation about z) -> palm (flexion about x)."""
        return [Joint("wrist_rotation", "forearm", "wrist_link", (0, 0, 1), (0, 0, 0),
                      (0, 0, 0), *RANGES["wrist_rotation"], "wrist"),
                Joint("wrist_flexion", "wrist_link", "palm", (-1, 0, 0), (0, 0, 0),
                      (0, 0, 0), *RANGES["wrist_flexion"], "wrist")]

    def _finger_joints(self, f: str) -> list:
        """A finger: its metacarpal fixed in the palm, side by side across x (index
        radial); MCP abduction (about y, the palmar axis; positive towards the thumb for
        every finger) then flexion (about x); PIP and DIP flexion."""
        B, L, segs = self.breadth, self.length, self.segments
        x_pos = {"index": 0.30 * B, "middle": 0.08 * B, "ring": -0.14 * B, "little": -0.34 * B}
        carpus = 0.04 * L     # carpal bones between the wrist centre and the metacarpal bases
        mc, prox = segs[f"{f}_metacarpal"], segs[f"{f}_proximal"]
        inter = segs[f"{f}_intermediate"]
        return [
            Joint(f"{f}_metacarpal_fixed", "palm", mc.name, (0, 0, 0), (x_pos[f], 0.0, carpus),
                  (0, 0, 0), 0.0, 0.0, "fixed", f),
            Joint(f"{f}_mcp_abd", mc.name, f"{f}_mcp_link", (0, 1, 0), (0, 0, mc.length),
                  (0, 0, 0), *RANGES["mcp_abd"], "abduction", f),
            Joint(f"{f}_mcp_flex", f"{f}_mcp_link", prox.name, (-1, 0, 0), (0, 0, 0),
                  (0, 0, 0), *RANGES["mcp_flex"], "flexion", f),
            Joint(f"{f}_pip_flex", prox.name, inter.name, (-1, 0, 0), (0, 0, prox.length),
                  (0, 0, 0), *RANGES["pip_flex"], "flexion", f),
            Joint(f"{f}_dip_flex", inter.name, f"{f}_distal", (-1, 0, 0),
                  (0, 0, inter.length), (0, 0, 0), *RANGES["dip_flex"], "flexion", f)]

    def _thumb_joints(self) -> list:
        """The thumb: its carpal fixed at the radial, palmar side of the wrist, pointing
        obliquely; the CMC at the carpal's distal end, the thumb column leaning 40 deg
        radially at rest, in the plane of the palm. Abduction (opposition: the thumb out of
        the palm's plane, palmar) about the column's -x; flexion (across the palm, ulnar)
        and the MCP / IP flexion about -y; MCP abduction about -x."""
        B, segs = self.breadth, self.segments
        carpal, mc = segs["thumb_carpal"], segs["thumb_metacarpal"]
        prox = segs["thumb_proximal"]
        return [
            Joint("thumb_carpal_fixed", "palm", carpal.name, (0, 0, 0),
                  (0.42 * B, 0.04 * B, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0, "fixed", "thumb"),
            Joint("thumb_cmc_abd", carpal.name, "thumb_cmc_link", (-1, 0, 0),
                  (0, 0, carpal.length), (0.0, 40 * D, 0.0), *RANGES["thumb_cmc_abd"],
                  "abduction", "thumb"),
            Joint("thumb_cmc_flex", "thumb_cmc_link", mc.name, (0, -1, 0), (0, 0, 0),
                  (0, 0, 0), *RANGES["thumb_cmc_flex"], "flexion", "thumb"),
            Joint("thumb_mcp_abd", mc.name, "thumb_mcp_link", (-1, 0, 0), (0, 0, mc.length),
                  (0, 0, 0), *RANGES["thumb_mcp_abd"], "abduction", "thumb"),
            Joint("thumb_mcp_flex", "thumb_mcp_link", prox.name, (0, -1, 0), (0, 0, 0),
                  (0, 0, 0), *RANGES["thumb_mcp_flex"], "flexion", "thumb"),
            Joint("thumb_ip_flex", prox.name, "thumb_distal", (0, -1, 0), (0, 0, prox.length),
                  (0, 0, 0), *RANGES["thumb_ip_flex"], "flexion", "thumb")]

    # ------------------------------------------------------------------ queries
    @property
    def movable_joints(self) -> list[Joint]:
        return [j for j in self.joints if j.kind != "fixed"]

    @property
    def hand_joints(self) -> list[Joint]:
        """The 21 joints of the hand (without the wrist)."""
        return [j for j in self.movable_joints if j.kind in ("flexion", "abduction")]

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.movable_joints]

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(f"unknown joint '{name}'; joints: {', '.join(self.joint_names)}")

    def flexion_joints(self, digit: str) -> list[str]:
        """The flexion joints the digit's actuator drives, proximal to distal."""
        return [j.name for j in self.joints if j.digit == digit and j.kind == "flexion"]

    def digit_moving(self, segment: str) -> str | None:
        """The digit whose flexion moves ``segment``; None for the palm's segments (the
        finger metacarpals, the thumb's carpal) and for names that are not segments.
        A digit touches an object only through segments it moves."""
        return self._digit_moving.get(segment)

    def _find_digit_moving(self, segment: str) -> str | None:
        """The first flexion joint on the way from ``segment`` to the palm names the digit."""
        parent = {j.child: j for j in self.joints}
        link = segment
        while link in parent:
            j = parent[link]
            if j.kind == "flexion" and j.digit in DIGITS:
                return j.digit
            link = j.parent
        return None

    def preshape_joints(self) -> list[str]:
        return [j.name for j in self.joints if j.kind in ("abduction", "wrist")]

    def total_mass(self) -> float:
        return sum(s.mass for s in self.segments.values())
