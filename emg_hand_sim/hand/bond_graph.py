"""Underactuation of a digit as a bond graph (Peerdeman et al., Fig. 4), pure Python.

The graph of one digit, from its actuator to its n flexion joints::

    MSe ──▶ TF(1/r_a) ──▶ 0 ──┬──▶ TF(r_1) ──▶ 1 ──┬── C  (k_1)
    (tau_a)             (F)   │               (w_1) ├── R  (b_1)
                              │                     └── I  (the multibody: link inertia,
                              │                            gravity, contact)
                              ├──▶ TF(r_2) ──▶ 1 ── C, R, I      (joint 2)
                              └──▶ ...                           (joint n)

* MSe, the modulated effort source: the actuator torque ``tau_a`` [N m] from the controller.
* TF(1/r_a): the motor pulley of radius ``r_a`` [m] turns it into the tendon force
  ``F = tau_a / r_a`` [N] (and the tendon velocity into the motor's, ``w_a = v / r_a``).
* 0-junction: one tendon, one force ``F`` on every branch; the flows (tendon velocities
  taken up at each joint) add: ``v = sum_i v_i``.
* TF(r_i): the tendon's moment arm at joint ``i`` (its pulley radius ``r_i`` [m]): joint
  torque ``r_i F``, tendon velocity ``v_i = r_i w_i``.
* 1-junction per joint: one joint velocity ``w_i``, efforts add. Its C element is the
  joint's stiffness ``k_i`` [N m/rad] about the rest angle ``theta0_i`` (below the joint's
  extension stop: the spring is pre-loaded, holding the digit open), its R element the
  joint friction ``b_i`` [N m s/rad], and the I element is the multibody the torque
  acts on (integrated by the simulator's own step, :mod:`emg_hand_sim.simulator`; by
  Bullet only under ``contact_model: bullet``; by :func:`simulate_chain` in tests).

Reading the efforts off the 1-junction of joint ``i`` gives the torque on the multibody::

    tau_i = r_i tau_a / r_a  -  k_i (theta_i - theta0_i)  -  b_i w_i

and the power balance of the graph: the power in, ``P_in = tau_a w_a = F sum_i r_i w_i``,
equals the rate of the energy stored in the C elements and the I elements plus the
dissipation ``sum_i b_i w_i^2`` (plus the power delivered to contacts and gravity).

A joint starts to flex when its share of the tendon force exceeds its spring's preload,
``r_i F > k_i (lower_i - theta0_i)``: the joints flex in the order of
``k_i (lower_i - theta0_i) / r_i`` — by default MCP first, then PIP, then DIP, and for
the thumb CMC, MCP, IP — and when one phalanx is blocked by an object, the tendon force
keeps rising and the joints distal to it keep wrapping.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from emg_hand_sim.common.jit import kernel
from emg_hand_sim.hand.model import DIGITS


@dataclass(frozen=True)
class JointStop:
    """A joint's end stop: beyond its range the joint's 1-junction has a one-sided C and R
    more (the bone, capsule and ligaments that end a finger joint's motion, or a
    prosthetic finger's hard stop). The damping grows from 0 at the stop's edge to its
    full value at ``damping_depth``, so that the stop's torque is continuous as a joint
    reaches it."""

    stiffness: float = 200.0        # [N m/rad]
    damping: float = 0.5            # [N m s/rad]
    damping_depth: float = 0.002    # [rad]


#: The hand's joint stops: stiff against the joints' springs and the tendon. The springs'
#: pre-load holds a joint 0.05-0.12 mrad into its extension stop, the largest actuator
#: torque (0.2 N m) presses one at most 1.2 mrad into its flexion stop.
JOINT_STOP = JointStop()


@kernel
def stop_element(theta, lower, upper, stiffness, damping, damping_depth):
    """A joint's penetration beyond its range [rad] (negative below ``lower``) and its
    stop's stiffness [N m/rad] and damping [N m s/rad] there (of a :class:`JointStop`'s
    values; numba takes them as arguments: it would freeze module constants into its
    cache), 0 within the range; the stop's torque is ``-k pen - b omega``."""
    pen = min(theta - lower, 0.0) + max(theta - upper, 0.0)
    if pen == 0.0:
        return 0.0, 0.0, 0.0
    return pen, stiffness, damping * min(1.0, abs(pen) / damping_depth)


def stop_elements(theta, lower, upper, stop: JointStop = JOINT_STOP):
    """:func:`stop_element` of every joint: arrays (penetration, stiffness, damping)."""
    out = np.array([stop_element(float(t), float(lo), float(hi), stop.stiffness,
                                 stop.damping, stop.damping_depth)
                    for t, lo, hi in np.broadcast(theta, lower, upper)])
    return out[:, 0], out[:, 1], out[:, 2]


@kernel
def one_junction_torque(r, tendon_force, k, theta, theta0, b, omega):
    """The effort sum of a joint's 1-junction, the torque on the multibody [N m]:
    tau_i = r_i F - k_i (theta_i - theta0_i) - b_i w_i (elementwise over joints)."""
    return r * tendon_force - k * (theta - theta0) - b * omega


@dataclass(frozen=True)
class DigitBondGraph:
    """One digit's bond graph: the TF moduli, C and R elements of its flexion joints."""

    joints: tuple[str, ...]
    r: np.ndarray            # [m] tendon moment arm per joint (TF moduli)
    k: np.ndarray            # [N m/rad] joint stiffness (C)
    theta0: np.ndarray       # [rad] spring rest angle (pre-load)
    b: np.ndarray            # [N m s/rad] joint friction (R)
    r_actuator: float = 0.01  # [m] motor pulley (TF 1/r_a)
    lower: tuple[float, ...] = ()  # [rad] the joints' extension stops (the open digit)

    def tendon_force(self, tau_a: float) -> float:
        """F = tau_a / r_a [N], through TF(1/r_a)."""
        return tau_a / self.r_actuator

    def joint_torques(self, tau_a: float, theta, omega) -> np.ndarray:
        """Torques on the multibody at each joint [N m] (the 1-junction efforts)."""
        return one_junction_torque(self.r, self.tendon_force(tau_a), self.k,
                                   np.asarray(theta, float), self.theta0, self.b,
                                   np.asarray(omega, float))

    def holding_torque(self, theta) -> float:
        """The smallest actuator torque [N m] at which no joint's spring pulls it open from
        the posture ``theta``: r_a max_i k_i (theta_i - theta0_i) / r_i. With it, every
        joint's share of the tendon force at least balances its spring; what the actuator
        adds beyond it presses the digit onto what it touches."""
        spring = self.k * (np.asarray(theta, float) - self.theta0)
        return self.r_actuator * max(0.0, float(np.max(spring / self.r)))

    def actuator_velocity(self, omega) -> float:
        """Motor velocity [rad/s]: the tendon velocity sum_i r_i w_i through TF(1/r_a)."""
        return float(np.dot(self.r, omega)) / self.r_actuator

    def power_in(self, tau_a: float, omega) -> float:
        return tau_a * self.actuator_velocity(omega)

    def stored_energy(self, theta) -> float:
        d = np.asarray(theta, float) - self.theta0
        return float(0.5 * np.sum(self.k * d * d))

    def dissipation(self, omega) -> float:
        w = np.asarray(omega, float)
        return float(np.sum(self.b * w * w))

    def onset_order(self, lower) -> list[str]:
        """The joints in the order they start to flex under a slowly rising torque."""
        start = self.k * (np.asarray(lower, float) - self.theta0) / self.r
        return [self.joints[i] for i in np.argsort(start, kind="stable")]


@dataclass(frozen=True)
class TendonDesign:
    """A hand design's underactuation, as factors on the default bond graph of every
    digit (1: the defaults of :func:`default_digit`)."""

    moment_arm: float = 1.0    # [1] on every joint's tendon moment arm r_i
    stiffness: float = 1.0     # [1] on every joint's stiffness k_i
    friction: float = 1.0      # [1] on every joint's friction b_i

    def __post_init__(self):
        for name in ("moment_arm", "stiffness", "friction"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0.1 <= value <= 10.0):
                raise ValueError(f"tendon design '{name}' = {value!r}: a factor in [0.1, 10]")


def default_digit(digit: str, joints, lower, design: TendonDesign = TendonDesign()
                  ) -> DigitBondGraph:
    """Default parameters: moment arms decreasing distally, each spring pre-loaded 0.2 rad
    beyond its joint's extension stop ``lower``, so that the proximal joint leads (the
    order of a human digit closing); the thumb's stiffness increasing distally, the
    fingers' equal, so that 0.14 N m (within the actuator's 0.15) holds a finger at all
    its flexion stops, Section IV's fully flexed finger; each scaled by ``design``.
    Stiffness of the order of the passive joint stiffness of the fingers (0.03-0.3 N m/rad,
    e.g. Kamper et al. 2002; Esteki & Mansour 1996) and of prosthetic finger springs."""
    n = len(joints)
    if digit == "thumb":
        r = np.array([0.012, 0.009, 0.007])[:n]
        k = np.array([0.08, 0.10, 0.12])[:n]
    else:
        r = np.array([0.010, 0.008, 0.006])[:n]
        k = np.array([0.05, 0.05, 0.05])[:n]
    theta0 = np.asarray(lower, float) - 0.2
    # Joint friction (viscous) of the order measured for human finger joints, 0.005-0.03
    # N m s/rad (Kamper et al. 2002, MCP): with the phalanges' small inertia it sets the
    # closing speed (about 10 rad/s at the maximum torque), as a real finger's does.
    b = (np.array([0.012, 0.008, 0.005]) if digit == "thumb"
         else np.array([0.010, 0.006, 0.004]))[:n]
    return DigitBondGraph(tuple(joints), design.moment_arm * r, design.stiffness * k, theta0,
                          design.friction * b, 0.01, tuple(float(x) for x in lower))


def hand_bond_graphs(model, design: TendonDesign = TendonDesign()
                     ) -> dict[str, DigitBondGraph]:
    """The bond graph of every digit of a hand model (``HandModel``) under ``design``: its
    flexion joints, proximal to distal, with their extension stops."""
    out = {}
    for d in DIGITS:
        joints = model.flexion_joints(d)
        out[d] = default_digit(d, joints, [model.joint(j).lower for j in joints], design)
    return out


def simulate_chain(bg: DigitBondGraph, tau_a, inertia, t_end: float, lower=None, upper=None,
                   blocked: dict | None = None, max_step: float = 1e-4):
    """Integrate the digit's bond graph with decoupled joint inertias (the I elements)
    and the joints' end stops (:func:`stop_elements`), for tests of the graph.

    ``tau_a(t)`` is the actuator torque; ``blocked = {joint index: angle}`` holds joints at
    an angle (a flow source of zero, as a phalanx stopped by an object). Returns
    ``(t, theta, omega, power_in, stored, dissipated)`` arrays, where ``stored`` includes
    the kinetic energy and the end stops' elastic energy, and ``dissipated`` the
    friction and end-stop damping power.
    """
    from scipy.integrate import solve_ivp
    n = len(bg.joints)
    J = np.asarray(inertia, float)
    lower = np.full(n, -np.inf) if lower is None else np.asarray(lower, float)
    upper = np.full(n, np.inf) if upper is None else np.asarray(upper, float)
    blocked = blocked or {}
    free = np.array([i not in blocked for i in range(n)])

    def stop_torque(theta, omega):
        pen, k, b = stop_elements(theta, lower, upper)
        return -k * pen - b * omega

    def rhs(t, y):
        theta, omega = y[:n], y[n:]
        tau = bg.joint_torques(tau_a(t), theta, omega)
        acc = np.where(free, (tau + stop_torque(theta, omega)) / J, 0.0)
        return np.concatenate([np.where(free, omega, 0.0), acc])

    # Start at rest: on the extension stop, where the pre-loaded springs hold the digit.
    theta0 = np.where(np.isfinite(lower), lower, 0.0)
    for i, a in blocked.items():
        theta0[i] = a
    y0 = np.concatenate([theta0, np.zeros(n)])
    t_eval = np.linspace(0.0, t_end, int(t_end / max_step) + 1)
    sol = solve_ivp(rhs, (0.0, t_end), y0, t_eval=t_eval, rtol=1e-9, atol=1e-12,
                    method="LSODA")
    theta, omega = sol.y[:n].T, sol.y[n:].T
    p_in = np.array([bg.power_in(tau_a(t), w) for t, w in zip(sol.t, omega)])
    stored, diss = [], []
    for th, w in zip(theta, omega):
        pen, k, b = stop_elements(th, lower, upper)
        stored.append(bg.stored_energy(th) + 0.5 * np.sum(J * w * w * free)
                      + 0.5 * np.sum(k * pen * pen))
        diss.append(bg.dissipation(w) + np.sum(b * w * w))
    return sol.t, theta, omega, p_in, np.array(stored), np.array(diss)
