"""Grip capacity as physics allows it (pure Python): a payload sweep of one grasp, the
object's mass raised trial by trial until the hand no longer carries it from the table,
and the static limit that friction sets on the grip each trial measured.

The object hangs in the hand by friction alone: the digits press it with a total normal
force N, the palm (or the digits opposite) presses back as hard, and Coulomb friction on
the two sides carries at most ``2 mu N``. The static limit of a trial is the mass that
grip carries, ``2 mu N / g`` (the inverse of
:func:`~emg_hand_sim.system.grip.grip_force_needed`), N the digits' normal force the
trial measured over its carry (:func:`~emg_hand_sim.system.grip.digits_force`). A trial
carries its object when neither the lift nor the carry lost it (its failure, if any, came
later). :func:`actuated_grip` is the grip the actuators' torques hold statically through
the tendons' moment arms at the hand's posture and contacts, the calculation the measured
grip is held to.
"""
from __future__ import annotations

from dataclasses import replace
from typing import NamedTuple

import numpy as np
from scipy.optimize import nnls

from emg_hand_sim.evaluation.pick_and_place import run_task
from emg_hand_sim.evaluation.task_metrics import FAILURES, task_metrics
from emg_hand_sim.evaluation.trial import TrialSpec
from emg_hand_sim.hand.model import HandModel
from emg_hand_sim.simulator.rigid_body_dynamics import add_generalised_force
from emg_hand_sim.simulator.sim_config import GRAVITY
from emg_hand_sim.system.grip import OBJECT, digits_force

#: The failures that mean the object was not carried: met at the reach, the lift or the
#: carry.
NOT_CARRIED = FAILURES[:3]


class PayloadTrial(NamedTuple):
    """One trial of a sweep."""

    mass: float             # [kg] the object's
    carried: bool           # lifted and carried without a drop
    failure: str            # the trial's first failure mode ("" when completed)
    grip: float             # [N] the digits' mean normal force over the carry (0: none)
    static_limit: float     # [kg] the mass friction carries at that grip, 2 mu N / g


def static_limit(grip: float, friction: float, gravity: float = GRAVITY) -> float:
    """The mass [kg] Coulomb friction on two sides carries at a grip of ``grip`` [N]."""
    return 2.0 * friction * grip / gravity


def actuated_grip(sim) -> float:
    """The digits' total normal force [N] on the object that the actuators' commanded
    torques hold statically at the hand's posture and contacts now (a
    :class:`~emg_hand_sim.simulator.simulation.HandSimulation`): for each digit touching
    the object, the normal forces F >= 0 at its contacts whose torques on its flexion
    joints best balance its bond graph's efforts at rest, r_i tau_a / r_a - k_i (theta_i
    - theta0_i) (non-negative least squares; friction, the joints' damping and the links'
    weight left out)."""
    sim.link_states()
    q = sim.joint_states()[0]
    position = {name: k for k, name in enumerate(sim.joint_names)}
    touching: dict = {}
    for c in sim.contacts:
        digit = sim.model.digit_moving(c.body_a)
        if c.body_b == OBJECT and c.normal_force > 0.0 and digit is not None:
            touching.setdefault(digit, []).append(c)
    total = 0.0
    for digit, contacts in touching.items():
        bg = sim.digits[digit]
        joints = [position[j] for j in bg.joints]
        effort = bg.joint_torques(sim.actuator_torque[digit], q[joints], np.zeros(len(joints)))
        levers = np.empty((len(joints), len(contacts)))
        for k, c in enumerate(contacts):
            torque = np.zeros(q.size)       # of a unit normal force on the segment
            add_generalised_force(sim.chain, sim.data, sim.link_index[c.body_a],
                                  np.asarray(c.point_a, float), -np.asarray(c.normal, float),
                                  torque)
            levers[:, k] = torque[joints]
        forces, _ = nnls(-levers, effort)
        total += float(forces.sum())
    return total


def carry_grip(rec, model: HandModel) -> float:
    """The digits' mean normal force [N] on the object over a record's carry (0 if the
    user never reached it)."""
    t = np.asarray(rec.t)
    stages = dict((name, start) for start, name in rec.stages)
    if "carry" not in stages or "put_down" not in stages:
        return 0.0
    window = (t >= stages["carry"]) & (t < stages["put_down"])
    forces = [digits_force(c, model) for c, inside in zip(rec.contacts, window) if inside]
    return float(np.mean(forces)) if forces else 0.0


def payload_sweep(spec: TrialSpec, masses) -> list[PayloadTrial]:
    """The pick-and-place trial ``spec`` at each of ``masses`` [kg], lightest first."""
    model = HandModel(spec.sim.hand_length, spec.sim.hand_breadth)
    out = []
    for mass in sorted(masses):
        trial = replace(spec, obj=replace(spec.obj, mass=float(mass)))
        rec = run_task(trial, trial.pick_and_place)
        m = task_metrics(rec)
        grip = carry_grip(rec, model)
        out.append(PayloadTrial(float(mass), m.failure not in NOT_CARRIED, m.failure, grip,
                                static_limit(grip, spec.sim.contact.friction,
                                             spec.sim.gravity)))
    return out


def capacity(trials: list[PayloadTrial]) -> float:
    """The largest mass [kg] a sweep carried below its first mass not carried (0 if the
    lightest was not)."""
    carried = 0.0
    for trial in trials:
        if not trial.carried:
            break
        carried = trial.mass
    return carried
