"""The hand's actuation in the step: the digits' bond graphs on the flexion joints, and
Bullet's joint motors on the preshape and wrist joints."""
from __future__ import annotations

import numpy as np

from emg_hand_sim.hand.bond_graph import one_junction_torque

# J / 4 in the implicit scaling (a with a factor 4): a safety margin for the coupling
# between the joints, which G leaves out, and for J's change between its updates.
COUPLING_MARGIN = 4.0


class FlexionActuators:
    """Every digit's bond graph side by side: row m of the arrays is flexion joint
    ``joints[m]`` (a position among the movable joints) of digit ``digit[m]``.

    The joints' C and R elements are stiff against the phalanges' small inertia: they are
    integrated implicitly (backward Euler per joint, with its apparent inertia J and the
    torque G of gravity and the contacts held over the step)::

        J (w+ - w) / h = T - D w+ + G,  T = r F - k (theta - theta0),  D = b + h k,

    which Bullet's explicit step reproduces with the applied torque
    ``tau = (T - D w - a G) / (1 + a)``, ``a = h D / J``. At rest (tau = -G) that is
    T = -G: the equilibria are the bond graph's own; a only sets how fast they are
    reached. With G taken as 0, under load the tendon is weaker by 1 + a than the bond
    graph says.
    """

    def __init__(self, bond_graphs: dict, joint_positions: dict, dt: float):
        bgs = list(bond_graphs.values())
        self.digits = list(bond_graphs)
        self.joints = np.concatenate([joint_positions[d] for d in self.digits]).astype(int)
        self.digit = np.concatenate([np.full(len(bg.joints), m) for m, bg in enumerate(bgs)])
        self.r = np.concatenate([bg.r for bg in bgs])
        self.k = np.concatenate([bg.k for bg in bgs])
        self.theta0 = np.concatenate([bg.theta0 for bg in bgs])
        self.damping = np.concatenate([bg.b + dt * bg.k for bg in bgs])     # D = b + h k
        self.r_actuator = np.concatenate([np.full(len(bg.joints), bg.r_actuator)
                                          for bg in bgs])
        self.dt = dt

    def torques(self, actuator_torque: dict, pos, vel, inertia, external, out) -> None:
        """Write the applied torque of every flexion joint into ``out`` (by joint
        position) for the actuators' torques [N m], the joints' positions, velocities,
        apparent inertia and external torque G."""
        ids = self.joints
        tau_a = np.array([actuator_torque[d] for d in self.digits])
        tendon = tau_a[self.digit] / self.r_actuator          # the tendon forces F
        explicit = one_junction_torque(self.r, tendon, self.k, pos[ids], self.theta0,
                                       self.damping, vel[ids])
        a = COUPLING_MARGIN * self.dt * self.damping / inertia[ids]
        out[ids] = (explicit - a * external[ids]) / (1.0 + a)


class JointMotors:
    """Bullet's motors on the directly driven joints (preshape and wrist): position or
    velocity targets under a torque limit. A motor keeps its setting, so it is sent only
    when it changes."""

    def __init__(self, pb, client: int, body: int, joints: dict, ranges: dict,
                 limits: dict, default_speed: float):
        self.pb, self.client, self.body = pb, client, body
        self.joints = joints              # name -> (Bullet index, position among joints)
        self.ranges, self.limits = ranges, limits
        self.default_speed = default_speed
        self.reset()

    def reset(self) -> None:
        """Every driven joint holds its initial (zero) angle; nothing sent yet."""
        self.targets = {j: ("position", 0.0, 0.0) for j in self.joints}
        self.sent = {}

    def motor_setting(self, joint: str, pos) -> tuple:
        """(mode, position, speed) of the joint's motor now: a velocity target is 0 at a
        joint limit in the direction of motion."""
        mode, q, w = self.targets[joint]
        if mode == "position":
            return (mode, q, abs(w) if w else self.default_speed)
        x = pos[self.joints[joint][1]]
        lo, hi = self.ranges[joint]
        free = lo < x < hi or (x <= lo and w > 0) or (x >= hi and w < 0)
        return (mode, 0.0, w if free else 0.0)

    def send(self, pos) -> None:
        """Send every motor setting that changed, for the joints' positions ``pos``."""
        pb, c = self.pb, self.client
        for j in self.targets:
            motor = self.motor_setting(j, pos)
            if self.sent.get(j) == motor:
                continue
            self.sent[j] = motor
            ji = self.joints[j][0]
            if motor[0] == "position":
                pb.setJointMotorControl2(self.body, ji, pb.POSITION_CONTROL,
                                         targetPosition=motor[1], maxVelocity=motor[2],
                                         force=self.limits[j], physicsClientId=c)
            else:
                pb.setJointMotorControl2(self.body, ji, pb.VELOCITY_CONTROL,
                                         targetVelocity=motor[2], force=self.limits[j],
                                         physicsClientId=c)
