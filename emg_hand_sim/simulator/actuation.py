"""The hand's actuation in the step: the digits' bond graphs and the joints' end stops on
the flexion joints, and Bullet's joint motors on the preshape and wrist joints."""
from __future__ import annotations

import numba
import numpy as np

from emg_hand_sim.hand.bond_graph import JOINT_STOP, one_junction_torque, stop_element


class FlexionActuators:
    """Every digit's bond graph side by side: row m of the arrays is flexion joint
    ``joints[m]`` (a position among the movable joints) of digit ``digit[m]``, with its
    range ``lower[m]``-``upper[m]``.

    The joints' C and R elements, and their end stops beyond the range (a one-sided C and
    R, :data:`~emg_hand_sim.hand.bond_graph.JOINT_STOP`), are stiff against the
    phalanges' small inertia: they are integrated implicitly, backward Euler over the
    flexion joints together, with their mass matrix M (the other joints held by their
    motors) and the torques G of gravity and the contacts held over the step::

        M (w+ - w) / h = E - D (w+ - w) + G,

    where the torque on the multibody at the end of the step is ``tau(w+) = E - D (w+ -
    w)``: E the 1-junctions' efforts at the joints' positions a step ahead,
    ``r F - k (theta + h w - theta0) - b w`` and the stop's ``-k_s pen - b_s w`` (pen
    the penetration a step ahead), D = b + h k + b_s + h k_s. Bullet's explicit step
    reproduces w+ when it is applied ``tau = E - D dw`` with ``(M + h D) dw = h (E + G)``.
    At rest (tau = -G) that is the bond graph's own equilibrium; coupled through M, a
    chain whose proximal joint sits on its stop is held as firmly as a single joint.
    """

    def __init__(self, bond_graphs: dict, joint_positions: dict, dt: float, lower, upper):
        bgs = list(bond_graphs.values())
        self.digits = list(bond_graphs)
        self.joints = np.concatenate([joint_positions[d] for d in self.digits]).astype(int)
        self.digit = np.concatenate([np.full(len(bg.joints), m) for m, bg in enumerate(bgs)])
        self.r = np.concatenate([bg.r for bg in bgs])
        self.k = np.concatenate([bg.k for bg in bgs])
        self.theta0 = np.concatenate([bg.theta0 for bg in bgs])
        self.damping = np.concatenate([bg.b + dt * bg.k for bg in bgs])     # b + h k
        self.r_actuator = np.concatenate([np.full(len(bg.joints), bg.r_actuator)
                                          for bg in bgs])
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.stop = (JOINT_STOP.stiffness, JOINT_STOP.damping, JOINT_STOP.damping_depth)
        self.dt = dt

    def torques(self, actuator_torque: dict, pos, vel, mass_matrix, external, out,
                bond_graph) -> None:
        """Write the applied torque of every flexion joint into ``out`` (by joint
        position), and of it the bond graph's (the stop's left out) into ``bond_graph``,
        for the actuators' torques [N m], the joints' positions, velocities, mass matrix
        (by joint position) and external torque G."""
        tau_a = np.array([actuator_torque[d] for d in self.digits])
        flexion_step(self.joints, self.digit, self.r, self.k, self.theta0, self.damping,
                     self.r_actuator, self.lower, self.upper, self.stop, self.dt, tau_a,
                     pos, vel, mass_matrix, external, out, bond_graph)


@numba.njit(cache=True)
def flexion_step(joints, digit, r, k, theta0, damping, r_actuator, lower, upper, stop, h,
                 tau_a, pos, vel, mass_matrix, external, out, bond_graph):
    """:meth:`FlexionActuators.torques` as machine code (its arrays as arguments). The
    stops that act are found by an active set: a stop acts where the joint ends the step
    beyond its range, and only while it pushes (a stop never pulls a joint back in)."""
    n = joints.size
    effort, damp = np.empty(n), np.empty(n)
    theta, omega = np.empty(n), np.empty(n)
    for m in range(n):
        theta[m], omega[m] = pos[joints[m]], vel[joints[m]]
        tendon = tau_a[digit[m]] / r_actuator[m]               # the tendon force F
        effort[m] = one_junction_torque(r[m], tendon, k[m], theta[m], theta0[m], damping[m],
                                        omega[m])
        damp[m] = damping[m]
    # The stops: their end (the range's bound), stiffness and damping; acting or not.
    bound, k_stop, b_stop = np.zeros(n), np.zeros(n), np.zeros(n)
    acting = np.zeros(n, dtype=np.bool_)
    for m in range(n):
        acting[m] = _engage(theta[m] + h * omega[m], lower[m], upper[m], stop, m,
                            bound, k_stop, b_stop)
    # M's block of the flexion joints with each joint's own damping, once; every pass of
    # the active set adds its stops to a copy.
    base = np.empty((n, n))
    for a in range(n):
        for b in range(n):
            base[a, b] = mass_matrix[joints[a], joints[b]]
        base[a, a] += h * damp[a]
    system, rhs = np.empty((n, n)), np.empty(n)
    dw, solved = np.zeros(n), acting.copy()
    for _ in range(n + 1):
        system[:, :] = base
        for a in range(n):
            e, d = _with_stop(a, acting, effort, damp, theta, omega, h, bound, k_stop, b_stop)
            system[a, a] += h * (d - damp[a])
            rhs[a] = h * (e + external[joints[a]])
        dw = np.linalg.solve(system, rhs)
        solved = acting.copy()            # the stops of this solution
        if not _update_acting(theta, omega, dw, h, lower, upper, stop, bound, k_stop,
                              b_stop, acting):
            break
    for m in range(n):
        bond_graph[joints[m]] = effort[m] - damp[m] * dw[m]
        e, d = _with_stop(m, solved, effort, damp, theta, omega, h, bound, k_stop, b_stop)
        out[joints[m]] = e - d * dw[m]


@numba.njit(cache=True)
def _with_stop(m, acting, effort, damp, theta, omega, h, bound, k_stop, b_stop):
    """Joint m's effort E and damping D, its stop's C and R added where it acts."""
    if not acting[m]:
        return effort[m], damp[m]
    e = effort[m] - k_stop[m] * (theta[m] + h * omega[m] - bound[m]) - b_stop[m] * omega[m]
    return e, damp[m] + b_stop[m] + h * k_stop[m]


@numba.njit(cache=True)
def _engage(theta, lower, upper, stop, m, bound, k_stop, b_stop):
    """Whether a joint at ``theta`` is beyond its range; if so its stop's bound,
    stiffness and damping into row ``m``."""
    pen, ks, bs = stop_element(theta, lower, upper, *stop)
    if pen == 0.0:
        return False
    bound[m], k_stop[m], b_stop[m] = theta - pen, ks, bs
    return True


@numba.njit(cache=True)
def _update_acting(theta, omega, dw, h, lower, upper, stop, bound, k_stop, b_stop, acting):
    """After a solve: a stop that pulls is released, a joint that ends the step beyond its
    range gets its stop; whether anything changed."""
    changed = False
    for m in range(theta.size):
        w_end = omega[m] + dw[m]
        if acting[m]:
            push = -k_stop[m] * (theta[m] + h * w_end - bound[m]) - b_stop[m] * w_end
            if push * (bound[m] - 0.5 * (lower[m] + upper[m])) > 0.0:   # towards the bound
                acting[m] = False
                changed = True
        elif _engage(theta[m] + h * w_end, lower[m], upper[m], stop, m, bound, k_stop,
                     b_stop):
            acting[m] = True
            changed = True
    return changed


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
        """(mode, position, speed) of the joint's motor now, within the joint's range (its
        end stops): a position target is taken to the range, a velocity target is 0 at
        the range's end in the direction of motion."""
        mode, q, w = self.targets[joint]
        lo, hi = self.ranges[joint]
        if mode == "position":
            return (mode, min(max(q, lo), hi), abs(w) if w else self.default_speed)
        x = pos[self.joints[joint][1]]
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
