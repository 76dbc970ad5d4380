"""The hand's actuation in the step: the digits' bond graphs and the joints' end stops on
the flexion joints, and servos on the directly driven (preshape and wrist) joints, all
integrated in one implicit step over every joint with the multibody's mass matrix."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from emg_hand_sim.common import jit
from emg_hand_sim.common.jit import inline_kernel, kernel
from emg_hand_sim.hand import bond_graph
from emg_hand_sim.hand.bond_graph import JOINT_STOP, one_junction_torque, stop_element
from emg_hand_sim.simulator import tree_ldl
from emg_hand_sim.simulator.commands import JOINT_MODES

#: [s] A position servo's velocity target is its position error over this (at most its
#: speed): the error decays with this time constant (Bullet's position motor, gain 0.1 at
#: 1 kHz, does the same).
SERVO_TIME_CONSTANT = 0.01


class ActuationModel(NamedTuple):
    """The actuation's constants: the flexion joints' bond-graph rows (row m: joint
    ``joints[m]``, a position among the joints, of digit ``digit[m]``), the servos' rows
    (servo s drives joint ``s_joints[s]``) and the step ``h`` [s]."""

    joints: np.ndarray       # (F,) each flexion row's joint
    digit: np.ndarray        # (F,) its digit (the actuator's index)
    r: np.ndarray            # (F,) [m] its tendon's moment arm
    k: np.ndarray            # (F,) [N m/rad] its C element
    theta0: np.ndarray       # (F,) [rad] its C element's rest angle
    damping: np.ndarray      # (F,) [N m s/rad] b + h k
    r_actuator: np.ndarray   # (F,) [m] the actuator's moment arm on the tendon
    lower: np.ndarray        # (F,) [rad] its range
    upper: np.ndarray        # (F,) [rad]
    stop: tuple              # the end stops' stiffness, damping, damping depth (JOINT_STOP)
    s_joints: np.ndarray     # (S,) each servo's joint
    s_range: np.ndarray      # (S, 2) [rad] its joint's range
    s_limit: np.ndarray      # (S,) [N m] its torque limit
    h: float                 # [s] the step


class ActuationData(NamedTuple):
    """The actuation's commands and what its step computes."""

    s_mode: np.ndarray       # (S,) each servo's target kind: an index into JOINT_MODES
    s_target: np.ndarray     # (S,) [rad] its position target
    s_speed: np.ndarray      # (S,) [rad/s] its speed limit, or its velocity target
    tau_a: np.ndarray        # (D,) [N m] each actuator's commanded torque (DIGITS' order)
    torque: np.ndarray       # (n,) [N m] each joint's torque at the end of the step
    effort: np.ndarray       # (n,) [N m] what each joint reports as effort
    system: np.ndarray       # (n, n) the last solve's system M + h D, factored
    held: np.ndarray         # (S,) 1 where the servo held its joint to its target


class JointActuation:
    """Every joint's torque for one step.

    The flexion joints carry every digit's bond graph side by side: row m of the flexion
    arrays is joint ``joints[m]`` (a position among the movable joints) of digit
    ``digit[m]``, with its range ``lower[m]``-``upper[m]``. Their C and R elements, and
    their end stops beyond the range (a one-sided C and R,
    :data:`~emg_hand_sim.hand.bond_graph.JOINT_STOP`), are stiff against the phalanges'
    small inertia. The driven joints (``s_joints``) follow a position or velocity target
    through a servo, its torque within the joint's limit. All are integrated implicitly,
    backward Euler over every joint together with the mass matrix M and the torques G of
    gravity and the contacts held over the step::

        M (w+ - w) / h = E - D (w+ - w) + G,

    where the torque on the multibody at the end of the step is ``tau(w+) = E - D (w+ -
    w)``: for a flexion joint E is its 1-junction's effort at its position a step ahead,
    ``r F - k (theta + h w - theta0) - b w``, and its stop's ``-k_s pen - b_s w`` (pen
    the penetration a step ahead), D = b + h k + b_s + h k_s. A servo is a velocity
    constraint, like Bullet's joint motor: its row is ``w+ = v*``, v* its target
    velocity, and its torque what the row of M then needs, unless that exceeds its limit
    (saturated, its row has the limit for E and D = 0). The step solves
    ``(M + h D) dw = h (E + G)`` for the velocity change dw, G the external torques less
    the velocities' (Coriolis and centrifugal) torques; the step then integrates
    w+ = w + dw, and Bullet's explicit step reproduces w+ when it is applied
    ``tau = E - D dw``. At rest (tau = -G) that is the bond graph's own equilibrium;
    coupled through M, a chain whose proximal joint sits on its stop is held as firmly as
    a single joint. The system keeps the sparsity of the hand's tree (each joint's nearest
    joint towards the base), and is solved by its LTDL factorisation
    (:mod:`~emg_hand_sim.simulator.tree_ldl`).

    Its records: :attr:`model` (:class:`ActuationModel`) and :attr:`data`
    (:class:`ActuationData`), changed in place (the compiled step holds them).
    """

    def __init__(self, bond_graphs: dict, joint_positions: dict, dt: float, ranges,
                 servos: dict, default_speed: float, n_joints: int):
        bgs = list(bond_graphs.values())
        self.digits = list(bond_graphs)
        # The servos: name -> (position among the joints, lower, upper, torque limit).
        self.servo_names = list(servos)
        rows = np.array([servos[j] for j in self.servo_names], float).reshape(-1, 4)
        lower, upper = np.asarray(ranges, float).reshape(-1, 2).T
        self.model = ActuationModel(
            joints=np.concatenate([joint_positions[d] for d in self.digits]).astype(int),
            digit=np.concatenate([np.full(len(bg.joints), m) for m, bg in enumerate(bgs)]),
            r=np.concatenate([bg.r for bg in bgs]), k=np.concatenate([bg.k for bg in bgs]),
            theta0=np.concatenate([bg.theta0 for bg in bgs]),
            damping=np.concatenate([bg.b + dt * bg.k for bg in bgs]),
            r_actuator=np.concatenate([np.full(len(bg.joints), bg.r_actuator) for bg in bgs]),
            lower=lower.copy(), upper=upper.copy(),
            stop=(JOINT_STOP.stiffness, JOINT_STOP.damping, JOINT_STOP.damping_depth),
            s_joints=rows[:, 0].astype(int), s_range=rows[:, 1:3].copy(),
            s_limit=rows[:, 3].copy(), h=dt)
        n_servos = len(self.servo_names)
        self.data = ActuationData(
            s_mode=np.zeros(n_servos, dtype=np.int64), s_target=np.zeros(n_servos),
            s_speed=np.zeros(n_servos), tau_a=np.zeros(len(self.digits)),
            torque=np.zeros(n_joints), effort=np.zeros(n_joints),
            system=np.zeros((n_joints, n_joints)), held=np.zeros(n_servos))
        self.default_speed = default_speed
        self.reset()

    @classmethod
    def of_hand(cls, model, bond_graphs: dict, joint_names: list, servo_limits: dict,
                dt: float, default_speed: float) -> "JointActuation":
        """The actuation of a hand ``model``: the digits' ``bond_graphs`` on their flexion
        joints, a servo on each joint of ``servo_limits`` (name -> torque limit [N m]),
        the joints numbered as ``joint_names``."""
        position = {name: k for k, name in enumerate(joint_names)}
        flex = {d: [position[j] for j in bg.joints] for d, bg in bond_graphs.items()}
        ranges = [[model.joint(j).lower, model.joint(j).upper]
                  for bg in bond_graphs.values() for j in bg.joints]
        servos = {j: (position[j], model.joint(j).lower, model.joint(j).upper, limit)
                  for j, limit in servo_limits.items()}
        return cls(bond_graphs, flex, dt, ranges, servos, default_speed, len(joint_names))

    def reset(self) -> None:
        """Every actuator's torque 0, every driven joint holding its initial (zero)
        angle."""
        self.data.tau_a[:] = 0.0
        self.data.s_mode[:] = 0
        self.data.s_target[:] = 0.0
        self.data.s_speed[:] = self.default_speed

    def set_actuator_torque(self, digit: str, torque: float) -> None:
        """The commanded torque [N m] of a digit's flexion actuator."""
        self.data.tau_a[self.digits.index(digit)] = torque

    def actuator_speeds(self, vel) -> np.ndarray:
        """Each actuator's speed [rad/s] (by :attr:`digits`) at the joints' velocities
        ``vel`` (by joint position): its tendon's speed sum_i r_i w_i over its moment arm."""
        speed = np.zeros(len(self.digits))
        actuator_speeds(self.model, vel, speed)
        return speed

    def drive_power(self, vel) -> float:
        """The actuators' power [W] summed over those that drive their digits (a positive
        power), at the commanded torques and the joints' velocities ``vel``:
        :meth:`actuator_speeds` without numpy's per-call cost (the trials take it at every
        step)."""
        return drive_power(self.model, self.data.tau_a, vel)

    def set_target(self, joint: str, mode: str, position: float, velocity: float) -> None:
        """A position target [rad], reached at most at ``velocity`` [rad/s] (0: the default
        speed), or a velocity target [rad/s], of the driven joint ``joint``."""
        s, d = self.servo_names.index(joint), self.data
        d.s_mode[s] = JOINT_MODES.index(mode)
        d.s_target[s] = position
        if mode == "position":
            d.s_speed[s] = abs(velocity) if velocity else self.default_speed
        else:
            d.s_speed[s] = velocity


@inline_kernel
def joint_step(act, ad, chain, data, external):
    """The joints' implicit step (:class:`JointActuation`) as machine code: returns the
    velocity change Δw over the step at the joints' state and mass matrix in ``data``
    (a :class:`~emg_hand_sim.simulator.chain.ChainData`) under the ``external`` torques.
    The stops that act and the servos that saturate are found by an active set: a stop
    acts where the joint ends the step beyond its range, and only while it pushes (a stop
    never pulls a joint back in); a servo saturates where its torque would exceed its
    limit, and lets go when its joint would pass its target velocity. Into ``ad``: each
    joint's torque and effort (a flexion joint's bond graph, its stop left out; a servo's
    torque), the last solve's system ``M + h D`` factored
    (:func:`~emg_hand_sim.simulator.tree_ldl.factor`), and ``held`` (per servo) 1 where the
    servo held its joint to its target (its row and column left the system), else 0."""
    pos, vel, M, h = data.q, data.qd, data.M, act.h
    n, nf, ns, s_joints = pos.size, act.joints.size, act.s_joints.size, act.s_joints
    base = _bond_graph_elements(act, ad.tau_a, pos, vel)
    theta, omega = pos[act.joints], vel[act.joints]
    v_goal = np.empty(ns)
    for s in range(ns):
        v_goal[s] = servo_velocity(ad.s_mode[s], ad.s_target[s], ad.s_speed[s],
                                   act.s_range[s, 0], act.s_range[s, 1], pos[s_joints[s]])
    # The stops: their end (the range's bound), stiffness and damping; acting or not. The
    # servos: saturated at +-1 times their limit, or 0.
    stops = (np.zeros(nf), np.zeros(nf), np.zeros(nf))
    ranges = (act.lower, act.upper, act.stop)
    acting = np.zeros(nf, dtype=np.bool_)
    for m in range(nf):
        acting[m] = _engage(ranges, theta[m] + h * omega[m], m, stops)
    saturated = np.zeros(ns)
    e, d, tau_s = np.empty(n), np.empty(n), np.zeros(ns)
    dw, dw_servo = np.zeros(n), v_goal - vel[s_joints]
    joints, servos = act.joints, (s_joints, act.s_limit)
    parent, system = chain.joint_parent, ad.system
    for _ in range(nf + ns + 1):
        _elements(joints, servos, h, base, acting, theta, omega, stops, saturated, e, d)
        _solve(s_joints, h, M, parent, e, d, external, saturated, dw_servo, system, dw)
        for s in range(ns):       # what each servo's row of M needs: M dw / h = tau + G
            j = s_joints[s]
            row = 0.0
            for a in range(n):
                row += M[j, a] * dw[a]
            tau_s[s] = row / h - external[j]
        changed = _update_acting(ranges, h, theta, omega, dw[joints], stops, acting)
        if not (_update_saturated(tau_s, act.s_limit, v_goal, vel[s_joints] + dw[s_joints],
                                  saturated) or changed):
            break
    _efforts(act, ad, base, e, d, dw, tau_s, saturated)
    return dw


@inline_kernel
def _bond_graph_elements(act, tau_a, pos, vel):
    """Each joint's 1-junction effort and damping b + h k, without its stop (0 on the
    servos' joints)."""
    n = pos.size
    e_base, d_base = np.zeros(n), np.zeros(n)
    for m in range(act.joints.size):
        j = act.joints[m]
        tendon = tau_a[act.digit[m]] / act.r_actuator[m]          # the tendon force F
        e_base[j] = one_junction_torque(act.r[m], tendon, act.k[m], pos[j], act.theta0[m],
                                        act.damping[m], vel[j])
        d_base[j] = act.damping[m]
    return e_base, d_base


@inline_kernel
def _efforts(act, ad, base, e, d, dw, tau_s, saturated):
    """The step's torques and efforts into ``ad`` (:func:`joint_step`), and which servos
    held."""
    out, effort, s_joints = ad.torque, ad.effort, act.s_joints
    for a in range(dw.size):
        out[a] = e[a] - d[a] * dw[a]
        effort[a] = out[a]
    for s in range(s_joints.size):
        ad.held[s] = 1.0 if saturated[s] == 0.0 else 0.0
        if ad.held[s] != 0.0:
            out[s_joints[s]] = effort[s_joints[s]] = tau_s[s]
    e_base, d_base = base
    for m in range(act.joints.size):
        j = act.joints[m]
        effort[j] = e_base[j] - d_base[j] * dw[j]


@kernel
def actuator_speeds(act, vel, speed):
    """:meth:`JointActuation.actuator_speeds` as machine code, added into ``speed``
    (zeroed, one per actuator)."""
    for m in range(act.joints.size):
        speed[act.digit[m]] += act.r[m] * vel[act.joints[m]] / act.r_actuator[m]


@kernel
def drive_power(act, tau_a, vel):
    """:meth:`JointActuation.drive_power` as machine code."""
    speed = np.zeros(tau_a.size)
    actuator_speeds(act, vel, speed)
    total = 0.0
    for a in range(tau_a.size):
        total += max(0.0, tau_a[a] * speed[a])
    return total


@kernel
def _solve(s_joints, h, mass_matrix, parent, e, d, external, saturated, dw_servo, system,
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
def _elements(joints, servos, h, base, acting, theta, omega, stops, saturated, e, d):
    """Every joint's effort E and damping D into ``e`` and ``d``: the bond graphs'
    (``base``), the stops that act added to their joints (flexion row m's joint
    ``joints[m]``), a saturated servo's limit in place of its damper (``servos``: each
    servo's joint and torque limit)."""
    (e_base, d_base), (bound, k_stop, b_stop), (s_joints, s_limit) = base, stops, servos
    e[:] = e_base
    d[:] = d_base
    for m in range(joints.size):
        if acting[m]:
            j = joints[m]
            e[j] -= k_stop[m] * (theta[m] + h * omega[m] - bound[m]) + b_stop[m] * omega[m]
            d[j] += b_stop[m] + h * k_stop[m]
    for s in range(s_joints.size):
        if saturated[s] != 0.0:
            j = s_joints[s]
            e[j], d[j] = saturated[s] * s_limit[s], 0.0


@kernel
def _engage(ranges, theta, m, stops):
    """Whether flexion row ``m``'s joint at ``theta`` is beyond its range; if so its stop's
    bound, stiffness and damping into row ``m`` of ``stops``. ``ranges``: the rows'
    lower and upper bounds and the stops' constants (the actuation model's ``lower``,
    ``upper`` and ``stop``, arrays rather than the record for a kernel run for every row
    at every pass of the active set: :mod:`~emg_hand_sim.simulator.step`)."""
    lower, upper, stop = ranges
    pen, ks, bs = stop_element(theta, lower[m], upper[m], *stop)
    if pen == 0.0:
        return False
    bound, k_stop, b_stop = stops
    bound[m], k_stop[m], b_stop[m] = theta - pen, ks, bs
    return True


@kernel
def _update_acting(ranges, h, theta, omega, dw, stops, acting):
    """After a solve: a stop that pulls is released, a joint that ends the step beyond its
    range gets its stop (``ranges`` as :func:`_engage`); whether anything changed."""
    (bound, k_stop, b_stop), (lower, upper, _), changed = stops, ranges, False
    for m in range(theta.size):
        w_end = omega[m] + dw[m]
        if acting[m]:
            push = -k_stop[m] * (theta[m] + h * w_end - bound[m]) - b_stop[m] * w_end
            middle = 0.5 * (lower[m] + upper[m])
            if push * (bound[m] - middle) > 0.0:          # towards the bound
                acting[m] = False
                changed = True
        elif _engage(ranges, theta[m] + h * w_end, m, stops):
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


jit.refresh_module(globals(), jit, bond_graph, tree_ldl)
