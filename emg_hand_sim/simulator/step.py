"""The hand's step under the paper's contact model, top to bottom: named stages on the
step's records, and the one compiled call that runs them.

The records, each allocated once and changed in place (MuJoCo's ``mjModel``/``mjData``,
Pinocchio's ``Model``/``Data``):

========================  ==================================================================
``chain``, ``data``       the multibody: :class:`~emg_hand_sim.simulator.chain.ChainModel`
                          and its state and quantities, :class:`~emg_hand_sim.simulator.
                          chain.ChainData`
``contacts``, ``cd``      the contacts: :class:`~emg_hand_sim.simulator.contact_kernel.
                          ContactModel` and :class:`~emg_hand_sim.simulator.contact_kernel.
                          ContactData` (the object's packed state, the tracked normals,
                          the contact rows, their torques and wrench)
``act``, ``ad``           the actuation: :class:`~emg_hand_sim.simulator.actuation.
                          ActuationModel` and :class:`~emg_hand_sim.simulator.actuation.
                          ActuationData` (commands, torques, efforts, the factored system)
``object_dynamics``       the object's mass, inertia and outside load
                          (:attr:`~emg_hand_sim.simulator.object_body.ObjectBody.dynamics`)
``settings``              :class:`StepSettings`
========================  ==================================================================

The stages of :func:`hand_step`, in order:

1. joint-space dynamics: the links' frames and states, M, G and C from the joints' state
   (:func:`~emg_hand_sim.simulator.rigid_body_dynamics.joint_space_dynamics`);
2. every fifth step, the joints' apparent inertia J (for the contacts' effective masses);
3. the contacts and their forces (:func:`~emg_hand_sim.simulator.contact_kernel.
   find_contacts_in_frames`);
4. with ``contact_normal: solved``, their normal forces solved together with the joints'
   implicit step (:func:`solve_normals`);
5. the contacts' torques on the joints and wrench on the object (:func:`contact_forces`);
6. the joints' implicit step under the bond graphs, stops and servos (:func:`actuate`);
7. the joints' new state, semi-implicit Euler as Bullet integrates a multibody
   (:func:`integrate_joints`);
8. while the object is clear of the table, its free flight
   (:func:`~emg_hand_sim.simulator.object_body.free_flight`);

and the check of the new state (:func:`runaway_joint`). The contact model's numpy
reference (:mod:`~emg_hand_sim.simulator.reference_step`) runs the same stages from
Python; the tests hold the two to each other.

A record crosses no call inside the compiled step: every kernel that takes one is
inlined into :func:`hand_step` (``inline_kernel``), and the kernels they call, those run
for every link, contact or pass of an active set, take the arrays they read, alone or in
small tuples. numba passes a named tuple of arrays to a kernel it calls array by array,
each copied and reference-counted: the chain's two records cost about 1 us a call, and
records passed at every call make the step about a third slower.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from emg_hand_sim.common import jit
from emg_hand_sim.common.jit import inline_kernel, kernel
from emg_hand_sim.hand import bond_graph
from emg_hand_sim.simulator import (actuation, closest_points, contact_kernel, contact_model,
                                    contact_solve, kinematics, maths, object_body,
                                    rigid_body_dynamics, tree_ldl)
from emg_hand_sim.simulator.actuation import joint_step
from emg_hand_sim.simulator.contact_kernel import OBJ_POS, find_contacts_in_frames
from emg_hand_sim.simulator.contact_solve import resolve_normal_forces
from emg_hand_sim.simulator.object_body import free_flight
from emg_hand_sim.simulator.rigid_body_dynamics import (apparent_inertia, joint_space_dynamics,
                                                        lever_tree, tree_wrenches)


class StepSettings(NamedTuple):
    """The step's constants."""

    h: float                    # [s] the step
    max_speed: float            # [rad/s] a joint this fast has "exploded"
    max_object_speed: float     # [m/s] the object this fast has "exploded"
    max_object_spin: float      # [rad/s]
    solve_normals: bool         # the contacts' normal forces solved together


class StepRecords(NamedTuple):
    """Every record :func:`hand_step` takes, in its order (module docstring)."""

    chain: object
    data: object
    contacts: object
    cd: object
    act: object
    ad: object
    object_dynamics: np.ndarray
    settings: StepSettings


@kernel
def hand_step(inertia_due, object_free, chain, data, contacts, cd, act, ad, object_dynamics,
              settings):
    """One step of the hand and, if ``object_free``, of the object it holds (module
    docstring), in place in the records. Returns (the number of contacts,
    :func:`runaway_joint` of the new joint state, whether the object's new state is within
    bounds)."""
    joint_space_dynamics(chain, data, False)
    if inertia_due:
        apparent_inertia(chain, data)
    n = find_contacts_in_frames(contacts, cd.obj, cd.tracked, data.J, cd.rows, data.rows,
                                data.R)
    if n > 0 and settings.solve_normals:
        n = solve_normals(chain, data, contacts, cd, act, ad, object_dynamics, n)
    contact_forces(chain, data, contacts, cd, n)
    dw = actuate(chain, data, cd, act, ad)
    integrate_joints(data, dw, settings.h)
    object_ok = True
    if object_free:
        object_ok = free_flight(cd.obj, cd.wrench, object_dynamics, chain.gravity, settings.h,
                                settings.max_object_speed, settings.max_object_spin)
    return n, runaway_joint(data.q, data.qd, settings.max_speed), object_ok


@inline_kernel
def solve_normals(chain, data, contacts, cd, act, ad, object_dynamics, n):
    """The first ``n`` contacts' normal forces solved together with the joints' implicit
    step without them (:mod:`~emg_hand_sim.simulator.contact_solve`), their rows in place;
    returns the number that push."""
    dw_free = joint_step(act, ad, chain, data, data.G - data.C)
    return resolve_normal_forces(chain, data, contacts, cd.obj, object_dynamics,
                                 act.s_joints, ad, dw_free, n, cd.rows)


@inline_kernel
def contact_forces(chain, data, contacts, cd, n):
    """The first ``n`` contact rows' forces as the joints' torques ``cd.torque`` (J^T F)
    and as the object's force and moment about its centre ``cd.wrench``."""
    cd.torque[:] = 0.0
    ij, vec, _ = cd.rows
    tree_wrenches(lever_tree(chain, data), contacts.seg_links, ij[:n], vec[:n],
                  cd.obj[OBJ_POS:OBJ_POS + 3], cd.torque, cd.wrench)


@inline_kernel
def actuate(chain, data, cd, act, ad):
    """The joints' implicit step (:func:`~emg_hand_sim.simulator.actuation.joint_step`)
    under gravity, the contacts' torques and the velocities' torques: the velocity change
    over the step; the joints' torques and efforts into ``ad``."""
    external = data.G + cd.torque - data.C
    return joint_step(act, ad, chain, data, external)


@inline_kernel
def integrate_joints(data, dw, h):
    """The joints' new velocities w + Δw and then positions q + h w (semi-implicit
    Euler)."""
    q, qd = data.q, data.qd
    for a in range(q.size):
        qd[a] += dw[a]
        q[a] += h * qd[a]


@kernel
def runaway_joint(pos, vel, max_speed) -> int:
    """The first joint whose state cannot go on: -2 for a non-finite position or
    velocity, else the position of the first joint at ``max_speed`` [rad/s] or faster,
    -1 for none."""
    for k in range(pos.size):
        if not (np.isfinite(pos[k]) and np.isfinite(vel[k])):
            return -2
    for k in range(vel.size):
        if not abs(vel[k]) < max_speed:
            return k
    return -1


class CompiledStep:
    """The default step path: :func:`hand_step` as one call on the simulation's records,
    its machine code bound once to their types (the records are the simulation's own for
    its life, so their types never change)."""

    def __init__(self, records: StepRecords):
        self.records = records
        self._call = jit.bound(hand_step, (False, False, *records))

    def __call__(self, inertia_due: bool, object_free: bool) -> tuple[int, int, bool]:
        """One step: (the number of contacts, :func:`runaway_joint`'s verdict, whether the
        object's new state is within bounds)."""
        return self._call(bool(inertia_due), bool(object_free), *self.records)

    def warm_up(self) -> None:
        """Compile (or load from the cache) the call now: one step, which the simulation
        undoes."""
        self(True, False)

    def rows(self, n: int) -> tuple:
        """Copies of the step's first ``n`` contact rows."""
        return tuple(x[:n].copy() for x in self.records.cd.rows)


jit.refresh_module(globals(), jit, actuation, bond_graph, closest_points, contact_kernel,
                   contact_model, contact_solve, kinematics, maths, object_body,
                   rigid_body_dynamics, tree_ldl)
