"""The hand's actuation in the step: the digits' bond graphs and the joints' end stops on
the flexion joints, and servos on the directly driven (preshape and wrist) joints, all
integrated in one implicit step over every joint with the multibody's mass matrix."""
from __future__ import annotations

import numpy as np

from emg_hand_sim.common import jit
from emg_hand_sim.common.jit import kernel
from emg_hand_sim.hand import bond_graph
from emg_hand_sim.hand.bond_graph import JOINT_STOP, one_junction_torque, stop_element
from emg_hand_sim.simulator import tree_ldl

#: [s] A position servo's velocity target is its position error over this (at most its
#: speed): the error decays with this time constant (Bullet's position motor, gain 0.1 at
#: 1 kHz, does the same).
SERVO_TIME_CONSTANT = 0.01
#: A driven joint's target kinds (the ``mode`` argument of
#: :meth:`JointActuation.set_target`).
SERVO_MODES = ("position", "velocity")


class JointActuation:
    """Every joint's torque for one step.

    The flexion joints carry every digit's bond graph side by side: row m of the flexion
    arrays is joint ``joints[m]`` (a position among the movable joints) of digit
    ``digit[m]``, with its range ``lower[m]``-``upper[m]``. Their C and R elements, and
    their end stops beyond the range (a one-sided C and R,
    :data:`~emg_hand_sim.hand.bond_graph.JOINT_STOP`), are stiff against the phalanges'
    small inertia. The driven joints (``servo_joints``) follow a position or velocity
    target through a servo, its torque within the joint's limit. All are integrated
    implicitly, backward Euler over every joint together with the mass matrix M and the
    torques G of gravity and the contacts held over the step::

        M (w+ - w) / h = E - D (w+ - w) + G,

    where the torque on the multibody at the end of the step is ``tau(w+) = E - D (w+ -
    w)``: for a flexion joint E is its 1-junction's effort at its position a step ahead,
    ``r F - k (theta + h w - theta0) - b w``, and its stop's ``-k_s pen - b_s w`` (pen
    the penetration a step ahead), D = b + h k + b_s + h k_s. A servo is a velocity
    constraint, like Bullet's joint motor: its row is ``w+ = v*``, v* its target
    velocity, and its torque what the row of M then needs, unless that exceeds its limit
    (saturated, its row has the limit for E and D = 0). The step solves
    ``(M + h D) dw = h (E + G)`` for the velocity change dw, G the external torques less
    the velocities' (Coriolis and centrifugal) torques; the simulation then integrates
    w+ = w + dw itself, and Bullet's explicit step reproduces w+ when it is applied
    ``tau = E - D dw``. At rest (tau = -G) that is
    the bond graph's own equilibrium; coupled through M, a chain whose proximal joint
    sits on its stop is held as firmly as a single joint. The system keeps the sparsity
    of the hand's tree (``parent``: each joint's nearest joint towards the base), and is
    solved by its LTDL factorisation (:mod:`~emg_hand_sim.simulator.tree_ldl`).
    """

    def __init__(self, bond_graphs: dict, joint_positions: dict, dt: float, lower, upper,
                 servos: dict, default_speed: float, parent: np.ndarray):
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
        # The servos: name -> (position among the joints, lower, upper, torque limit).
        self.servo_names = list(servos)
        rows = np.array([servos[j] for j in self.servo_names], float).reshape(-1, 4)
        self.servo_joints = rows[:, 0].astype(int)
        self.servo_range, self.servo_limit = rows[:, 1:3].copy(), rows[:, 3].copy()
        self.default_speed = default_speed
        self.parent = parent     # the joints' tree (tree_ldl.joint_parents)
        # The last step's factored system and the servos it held (joint_step).
        self.system = np.zeros((parent.size, parent.size))
        self.held = np.zeros(len(self.servo_names))
        self.reset()

    def reset(self) -> None:
        """Every driven joint holds its initial (zero) angle (in place: the compiled step
        holds these arrays)."""
        if not hasattr(self, "servo_mode"):
            n = len(self.servo_names)
            self.servo_mode = np.zeros(n, dtype=np.int64)     # index into SERVO_MODES
            self.servo_target = np.zeros(n)                   # [rad] position target
            self.servo_speed = np.zeros(n)                    # [rad/s]
        self.servo_mode[:] = 0
        self.servo_target[:] = 0.0
        self.servo_speed[:] = self.default_speed

    def actuator_speeds(self, vel) -> np.ndarray:
        """Each actuator's speed [rad/s] (by :attr:`digits`) at the joints' velocities
        ``vel`` (by joint position): its tendon's speed sum_i r_i w_i over its moment arm."""
        speed = np.zeros(len(self.digits))
        actuator_speeds(self.digit, self.r, self.joints, self.r_actuator, vel, speed)
        return speed

    def drive_power(self, tau_a, vel) -> float:
        """The actuators' power [W] summed over those that drive their digits (a positive
        power), at the actuators' torques ``tau_a`` (by :attr:`digits`) and the joints'
        velocities ``vel``: :meth:`actuator_speeds` without numpy's per-call cost (the
        trials take it at every step)."""
        return drive_power(tau_a, self.digit, self.r, self.joints, self.r_actuator, vel)

    def set_target(self, joint: str, mode: str, position: float, velocity: float) -> None:
        """A position target [rad], reached at most at ``velocity`` [rad/s] (0: the default
        speed), or a velocity target [rad/s], of the driven joint ``joint``."""
        s = self.servo_names.index(joint)
        self.servo_mode[s] = SERVO_MODES.index(mode)
        self.servo_target[s] = position
        if mode == "position":
            self.servo_speed[s] = abs(velocity) if velocity else self.default_speed
        else:
            self.servo_speed[s] = velocity

    def torques(self, actuator_torque: dict, pos, vel, mass_matrix, external, out,
                effort) -> np.ndarray:
        """Write the torque on every joint into ``out`` (by joint position), and what
        its joint state reports as effort into ``effort`` (a flexion joint's bond graph,
        its stop left out; a servo's torque), for the actuators' torques [N m], the
        joints' positions, velocities, mass matrix and external torque G; return the
        step's velocity change Δw."""
        tau_a = np.array([actuator_torque[d] for d in self.digits])
        return joint_step(self.joints, self.digit, self.r, self.k, self.theta0,
                          self.damping, self.r_actuator, self.lower, self.upper, self.stop,
                          self.servo_joints, self.servo_mode, self.servo_target,
                          self.servo_speed, self.servo_range, self.servo_limit, self.dt,
                          tau_a, pos, vel, mass_matrix, self.parent, external, out, effort,
                          self.system, self.held)


@kernel
def joint_step(joints, digit, r, k, theta0, damping, r_actuator, lower, upper, stop,
               s_joints, s_mode, s_target, s_speed, s_range, s_limit, h, tau_a, pos, vel,
               mass_matrix, parent, external, out, effort, system, held):
    """:meth:`JointActuation.torques` as machine code (its arrays as arguments; ``parent``
    the joints' tree, :func:`~emg_hand_sim.simulator.tree_ldl.joint_parents`). The stops
    that act and the servos that saturate are found by an active set: a stop acts where
    the joint ends the step beyond its range, and only while it pushes (a stop never
    pulls a joint back in); a servo saturates where its torque would exceed its limit, and
    lets go when its joint would pass its target velocity. Afterwards ``system`` (n, n)
    holds the last solve's system ``M + h D`` factored
    (:func:`~emg_hand_sim.simulator.tree_ldl.factor`), and ``held`` (per servo) 1 where the
    servo held its joint to its target (its row and column left the system), else 0."""
    n, nf, ns = pos.size, joints.size, s_joints.size
    e_base, d_base = np.zeros(n), np.zeros(n)
    theta, omega = pos[joints], vel[joints]
    for m in range(nf):
        tendon = tau_a[digit[m]] / r_actuator[m]               # the tendon force F
        e_base[joints[m]] = one_junction_torque(r[m], tendon, k[m], theta[m], theta0[m],
                                                damping[m], omega[m])
        d_base[joints[m]] = damping[m]
    v_goal = np.empty(ns)
    for s in range(ns):
        v_goal[s] = servo_velocity(s_mode[s], s_target[s], s_speed[s], s_range[s, 0],
                                   s_range[s, 1], pos[s_joints[s]])
    # The stops: their end (the range's bound), stiffness and damping; acting or not. The
    # servos: saturated at +-1 times their limit, or 0.
    bound, k_stop, b_stop = np.zeros(nf), np.zeros(nf), np.zeros(nf)
    acting = np.zeros(nf, dtype=np.bool_)
    for m in range(nf):
        acting[m] = _engage(theta[m] + h * omega[m], lower[m], upper[m], stop, m,
                            bound, k_stop, b_stop)
    saturated = np.zeros(ns)
    e, d, tau_s = np.empty(n), np.empty(n), np.zeros(ns)
    dw, dw_servo = np.zeros(n), v_goal - vel[s_joints]
    for _ in range(nf + ns + 1):
        _elements(e_base, d_base, joints, acting, theta, omega, h, bound, k_stop, b_stop,
                  s_joints, saturated, s_limit, e, d)
        _solve(mass_matrix, parent, h, e, d, external, s_joints, saturated, dw_servo, system,
               dw)
        for s in range(ns):       # what each servo's row of M needs: M dw / h = tau + G
            j = s_joints[s]
            row = 0.0
            for a in range(n):
                row += mass_matrix[j, a] * dw[a]
            tau_s[s] = row / h - external[j]
        changed = _update_acting(theta, omega, dw[joints], h, lower, upper, stop, bound,
                                 k_stop, b_stop, acting)
        if not (_update_saturated(tau_s, s_limit, v_goal, vel[s_joints] + dw[s_joints],
                                  saturated) or changed):
            break
    for a in range(n):
        out[a] = e[a] - d[a] * dw[a]
        effort[a] = out[a]
    for s in range(ns):
        held[s] = 1.0 if saturated[s] == 0.0 else 0.0
        if held[s] != 0.0:
            out[s_joints[s]] = effort[s_joints[s]] = tau_s[s]
    for m in range(nf):
        effort[joints[m]] = e_base[joints[m]] - d_base[joints[m]] * dw[joints[m]]
    return dw


@kernel
def actuator_speeds(digit, r, joints, r_actuator, vel, speed):
    """:meth:`JointActuation.actuator_speeds` as machine code, added into ``speed``
    (zeroed, one per actuator)."""
    for m in range(joints.size):
        speed[digit[m]] += r[m] * vel[joints[m]] / r_actuator[m]


@kernel
def drive_power(tau_a, digit, r, joints, r_actuator, vel):
    """:meth:`JointActuation.drive_power` as machine code."""
    speed = np.zeros(tau_a.size)
    actuator_speeds(digit, r, joints, r_actuator, vel, speed)
    total = 0.0
    for a in range(tau_a.size):
        total += max(0.0, tau_a[a] * speed[a])
    return total


@kernel
def _solve(mass_matrix, parent, h, e, d, external, s_joints, saturated, dw_servo, system,
           dw):
    """The step's velocity change into ``dw``: ``(M + h D) dw = h (E + G)``, with every
    servo that holds (not saturated) held to its constraint ``dw = dw_servo``: its row and
    column leave the system (its column times its known dw moves to the right-hand
    side), which keeps the system symmetric and as sparse as the hand's tree, solved by
    its LTDL factorisation (:mod:`~emg_hand_sim.simulator.tree_ldl`) in ``system``."""
    n = e.size
    for a in range(n):
        dw[a] = h * (e[a] + external[a])
        for b in range(a + 1):
            system[a, b] = mass_matrix[a, b]
        system[a, a] += h * d[a]
    for s in range(s_joints.size):
        if saturated[s] == 0.0:
            j = s_joints[s]
            for a in range(n):
                dw[a] -= mass_matrix[a, j] * dw_servo[s]
    for s in range(s_joints.size):
        if saturated[s] == 0.0:
            j = s_joints[s]
            for a in range(n):
                system[j, a] = system[a, j] = 0.0
            system[j, j] = 1.0
            dw[j] = dw_servo[s]
    tree_ldl.factor(system, parent)
    tree_ldl.solve_factored(system, parent, dw)


@kernel
def servo_velocity(mode, target, speed, lower, upper, q):
    """A driven joint's velocity target [rad/s] at angle ``q``: towards its position
    target (taken into its range) at most at ``speed`` (mode 0), or ``speed`` (mode 1),
    0 at the range's end in the direction of motion."""
    if mode == 0:
        goal = min(max(target, lower), upper)
        return min(max((goal - q) / SERVO_TIME_CONSTANT, -speed), speed)
    if (q <= lower and speed < 0.0) or (q >= upper and speed > 0.0):
        return 0.0
    return speed


@kernel
def _elements(e_base, d_base, joints, acting, theta, omega, h, bound, k_stop, b_stop,
              s_joints, saturated, s_limit, e, d):
    """Every joint's effort E and damping D into ``e`` and ``d``: the stops that act
    added to their joints, a saturated servo's limit in place of its damper."""
    e[:] = e_base
    d[:] = d_base
    for m in range(joints.size):
        if acting[m]:
            j = joints[m]
            e[j] -= k_stop[m] * (theta[m] + h * omega[m] - bound[m]) + b_stop[m] * omega[m]
            d[j] += b_stop[m] + h * k_stop[m]
    for s in range(s_joints.size):
        if saturated[s] != 0.0:
            e[s_joints[s]], d[s_joints[s]] = saturated[s] * s_limit[s], 0.0


@kernel
def _engage(theta, lower, upper, stop, m, bound, k_stop, b_stop):
    """Whether a joint at ``theta`` is beyond its range; if so its stop's bound,
    stiffness and damping into row ``m``."""
    pen, ks, bs = stop_element(theta, lower, upper, *stop)
    if pen == 0.0:
        return False
    bound[m], k_stop[m], b_stop[m] = theta - pen, ks, bs
    return True


@kernel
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


@kernel
def _update_saturated(tau_s, s_limit, v_goal, w_end, saturated):
    """After a solve: a servo whose torque exceeds its limit saturates; a saturated one
    whose joint would pass its target velocity lets go; whether anything changed."""
    changed = False
    for s in range(tau_s.size):
        if saturated[s] == 0.0:
            if abs(tau_s[s]) > s_limit[s]:
                saturated[s] = 1.0 if tau_s[s] > 0.0 else -1.0
                changed = True
        elif saturated[s] * (v_goal[s] - w_end[s]) < 0.0:
            saturated[s] = 0.0
            changed = True
    return changed


jit.refresh_if_stale(joint_step, jit, bond_graph, tree_ldl)
