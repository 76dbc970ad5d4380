"""The test object as a free rigid body: integrated by the model while it is clear of the
table, handed to Bullet near it (or near a fixture on it).

Under the paper's contact model the only forces on a held object are gravity, the hand's
contacts (whose wrench the model computes) and an outside load: nothing Bullet's world
adds. The model then integrates the object itself in the step's compiled call
(:func:`free_flight`, semi-implicit Euler as Bullet integrates a body: the velocities
first, the pose from the new velocities), and Bullet is not stepped. Bullet's contact
with the table takes over once the object's bounding sphere comes within
:data:`TABLE_MARGIN` of the table's top, or of a fixture's box (a wall or a partition
standing on the table, which only Bullet knows): its state goes to Bullet, which steps it
(with the contacts' wrench, two calls) until it is clear again by
:data:`TABLE_HYSTERESIS` more.
"""
from __future__ import annotations

import math

import numpy as np

from emg_hand_sim.common import jit
from emg_hand_sim.common.jit import kernel
from emg_hand_sim.simulator import contact_kernel as ck
from emg_hand_sim.simulator import maths, scene
from emg_hand_sim.simulator.maths import quat_to_matrix

MAX_OBJECT_SPEED = 50.0         # [m/s] beyond these the object's state "exploded"
MAX_OBJECT_SPIN = 500.0         # [rad/s]
#: [m] Bullet takes the object over when its bounding sphere is this close to the table.
TABLE_MARGIN = 0.01
#: [m] and gives it back when it is this much farther than that.
TABLE_HYSTERESIS = 0.005
# Layout of the object's mass, inertia and outside load (:attr:`ObjectBody.dynamics`).
BODY_MASS, BODY_INERTIA, BODY_LOAD = 0, 1, 4
BODY_SIZE = 7


@kernel
def free_flight(obj, wrench, body, gravity, h, max_speed, max_spin):
    """One step of the object (the packed state in ``obj``, contact_kernel's layout) as a
    free rigid body under gravity, the hand's ``wrench`` (force at its centre, moment
    about it) and the outside load in ``body``: v and ω first (Euler's equations in the
    body's principal frame, the gyroscopic term explicit), then the position and the
    orientation (the rotation h ω, world frame). A massless object does not move.
    Returns whether the new velocities are finite and within the bounds."""
    m = body[BODY_MASS]
    if m <= 0.0:
        return True
    R = np.empty((3, 3))
    quat_to_matrix(obj[ck.OBJ_QUAT:ck.OBJ_QUAT + 4], R)
    wb, tb = np.zeros(3), np.zeros(3)
    for a in range(3):                  # ω and the moment in the body's frame
        for b in range(3):
            wb[a] += R[b, a] * obj[ck.OBJ_ANG + b]
            tb[a] += R[b, a] * wrench[3 + b]
    inertia = body[BODY_INERTIA:BODY_INERTIA + 3]
    gyro = np.empty(3)
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        gyro[a] = (inertia[b] - inertia[c]) * wb[b] * wb[c]
    for a in range(3):
        wb[a] += h * (tb[a] + gyro[a]) / inertia[a]
    speed2, spin2 = 0.0, 0.0
    for a in range(3):
        v = obj[ck.OBJ_VEL + a] + h * ((wrench[a] + body[BODY_LOAD + a]) / m + gravity[a])
        w = R[a, 0] * wb[0] + R[a, 1] * wb[1] + R[a, 2] * wb[2]
        obj[ck.OBJ_VEL + a], obj[ck.OBJ_ANG + a] = v, w
        obj[ck.OBJ_POS + a] += h * v
        speed2 += v * v
        spin2 += w * w
    _rotate_quat(obj[ck.OBJ_QUAT:ck.OBJ_QUAT + 4], obj[ck.OBJ_ANG:ck.OBJ_ANG + 3], h)
    return speed2 < max_speed * max_speed and spin2 < max_spin * max_spin


@kernel
def _rotate_quat(q, w, h):
    """Turn the unit quaternion q (x, y, z, w) by the rotation vector h w (world frame), in
    place, and keep it unit."""
    angle = h * math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    if not angle > 0.0:
        return
    s = math.sin(0.5 * angle) / angle * h
    px, py, pz, pw = s * w[0], s * w[1], s * w[2], math.cos(0.5 * angle)
    x, y, z, qw = q[0], q[1], q[2], q[3]
    nx = pw * x + px * qw + py * z - pz * y
    ny = pw * y + py * qw + pz * x - px * z
    nz = pw * z + pz * qw + px * y - py * x
    nw = pw * qw - px * x - py * y - pz * z
    norm = math.sqrt(nx * nx + ny * ny + nz * nz + nw * nw)
    q[0], q[1], q[2], q[3] = nx / norm, ny / norm, nz / norm, nw / norm


class ObjectBody:
    """The object's state, packed as the contact kernel reads it (``obj``, in place), and
    who holds it: the model (clear of the table) or Bullet (near it, after a reset or a
    pose set from outside)."""

    def __init__(self, pb, client: int, object_id: int, obj: np.ndarray, table_top: float,
                 reach: float, fixtures=()):
        self.pb, self.client, self.id, self.obj = pb, client, object_id, obj
        # The fixtures' boxes: centres and half extents grown by the object's reach.
        self.fixture_centres = np.array([c for c, _ in fixtures], float).reshape(-1, 3)
        self.fixture_halves = np.array([h for _, h in fixtures], float).reshape(-1, 3) \
            + reach + TABLE_MARGIN
        mass, _, inertia = pb.getDynamicsInfo(object_id, -1, physicsClientId=client)[:3]
        self.dynamics = np.zeros(BODY_SIZE)
        self.dynamics[BODY_MASS] = mass
        self.dynamics[BODY_INERTIA:BODY_INERTIA + 3] = inertia
        # The height the object's centre (within ``reach`` of all of it) must keep above
        # for the model to integrate it.
        self.floor = table_top + reach + TABLE_MARGIN
        self.in_bullet = True

    def set_load(self, force) -> None:
        """The outside load [N] (world frame) on the centre; None: none."""
        self.dynamics[BODY_LOAD:BODY_LOAD + 3] = 0.0 if force is None else force

    def state(self) -> tuple:
        """(position, orientation (x, y, z, w), velocity, angular velocity) now."""
        o = self.obj
        return (tuple(o[ck.OBJ_POS:ck.OBJ_POS + 3]), tuple(o[ck.OBJ_QUAT:ck.OBJ_QUAT + 4]),
                tuple(o[ck.OBJ_VEL:ck.OBJ_VEL + 3]), tuple(o[ck.OBJ_ANG:ck.OBJ_ANG + 3]))

    def read_bullet(self) -> tuple:
        """The state from Bullet (after Bullet stepped it, or set it), into ``obj``."""
        st = scene.object_state(self.pb, self.client, self.id)
        self.obj[ck.OBJ_POS:ck.OBJ_ANG + 3] = st[0] + st[1] + st[2] + st[3]
        return st

    def begin_step(self) -> bool:
        """Who integrates the object in this step: True for the model. The state moves to
        Bullet when the object comes near the table."""
        if self.in_bullet:
            self.in_bullet = self._near(TABLE_HYSTERESIS)
        elif self._near(0.0):
            o, pb, c = self.obj, self.pb, self.client
            pb.resetBasePositionAndOrientation(self.id, o[ck.OBJ_POS:ck.OBJ_POS + 3].tolist(),
                                               o[ck.OBJ_QUAT:ck.OBJ_QUAT + 4].tolist(),
                                               physicsClientId=c)
            pb.resetBaseVelocity(self.id, o[ck.OBJ_VEL:ck.OBJ_VEL + 3].tolist(),
                                 o[ck.OBJ_ANG:ck.OBJ_ANG + 3].tolist(), physicsClientId=c)
            self.in_bullet = True
        return not self.in_bullet

    def _near(self, beyond: float) -> bool:
        """Whether the object is near the table or a fixture, within ``beyond`` [m] more
        than the margin."""
        p = self.obj[ck.OBJ_POS:ck.OBJ_POS + 3]
        if p[2] <= self.floor + beyond:
            return True
        if not len(self.fixture_centres):
            return False
        inside = np.abs(p - self.fixture_centres) <= self.fixture_halves + beyond
        return bool(inside.all(axis=1).any())


jit.refresh_module(globals(), jit, maths)
