"""Seed 003's scene (Fig. 1): the Allegro's index and thumb, a Digit on the thumb, one object.

Composed from the registered entities: the ``"allegro"`` hand, the ``"digit"`` module on the
thumb and the bare ``"round"`` tip elsewhere, and an object of
:data:`~handsdk.sim.entities.registry.OBJECTS` (``"stick"``, ``"long_stick"``, ``"cable"``,
``"hex_key"``). No table and no stage: the fingers hold the object alone. The middle and ring
fingers are parked and do not collide with the object (the seed moves two fingers only).

:class:`RollScene` places the object between the fingertips, applies a posture of the seven
moving joints as position targets (a ramp, then a settle) and reads what the data records:
the tactile state ``(s, x, y, theta)`` from the Digit perception of the rendered gel image and
the hand state (joint angles and actuator torques of the index and thumb).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.hands import allegro
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.config import SimConfig
from handsdk.sim.digit_render import DigitRenderer
from handsdk.sim.entities.base import new_spec, prefixed
from handsdk.sim.entities.digit import DigitFingertip
from handsdk.sim.entities.registry import FINGERTIPS, HANDS, OBJECTS
from handsdk.sim.entities.round_tip import TIP_RADIUS
from handsdk.sim.entities.stick import RollObject
from handsdk.tactile.digit_contact import DigitContact, DigitContactEstimator

FloatArray = npt.NDArray[np.float64]

HAND_JOINTS = allegro.INDEX + allegro.THUMB  # the two fingers' eight joints, CAN order
MOVING = HAND_JOINTS[1:]  # seed 003 Sec. 3.1: the index base joint is fixed
INDEX_BASE = 0.0  # rad, where the index base joint stays
PARKED = {"middle": (0.0, 1.2, 1.2, 1.0), "ring": (0.0, 1.2, 1.2, 1.0)}  # rad, curled away
RAMP = 0.15  # s over which a posture's targets move from the last ones (a smooth command)
SETTLE = 0.15  # s the posture is then held before reading
DROP_DISTANCE = 0.02  # m: the grasp point this far from the gel centre is a fall


@dataclass(frozen=True)
class HandState:
    """Joint angles (rad) and actuator torques (N*m) of the index and thumb, CAN order."""

    angles: FloatArray
    torques: FloatArray


@dataclass(frozen=True)
class Reading:
    """What one step records: the tactile state, the hand state, whether the object fell."""

    contact: DigitContact
    hand: HandState
    fallen: bool

    @property
    def grasped(self) -> bool:
        return self.contact.grasped and not self.fallen

    def tactile(self) -> FloatArray:
        """``(s, x mm, y mm, theta rad)``."""
        return self.contact.as_array()


def full_posture(moving: FloatArray) -> FloatArray:
    """The 16 joint targets for a posture of the seven moving joints (the rest fixed or parked)."""
    q = allegro.HOME.copy()
    for finger, joints in PARKED.items():
        start = allegro.FINGERS.index(finger) * 4
        q[start:start + 4] = joints
    q[allegro.INDEX[0]] = INDEX_BASE
    q[list(MOVING)] = moving
    return q


def build_scene(object_name: str, drive: Literal["pd", "torque"] = "pd") -> tuple[mujoco.MjSpec, DigitFingertip, RollObject]:
    """The scene's spec (not compiled), its Digit module and its object; ``drive`` as
    ``SimConfig.hand_drive`` (torque: the CAN emulator runs the driver's PD)."""
    config = SimConfig(fingertips={"thumb": "digit"}, hand_drive=drive)
    hand = HANDS.create("allegro", config)
    spec = new_spec()
    spec.modelname = "roll_stick"
    spec.option.timestep = config.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 5.0
    spec.option.noslip_iterations = config.noslip_iterations
    spec.visual.global_.offwidth, spec.visual.global_.offheight = 640, 480
    spec.stat.extent = 0.1  # the near plane 1 mm in front of the Digit's camera
    hand.build(spec)
    digit = FINGERTIPS.create("digit", config)
    if not isinstance(digit, DigitFingertip):
        raise ConfigurationError("the 'digit' fingertip module is not a DigitFingertip")
    for finger in hand.fingers:
        module = digit if finger == "thumb" else FINGERTIPS.create(hand.bare_fingertip, config)
        spec.attach(module.build(), site=spec.site(hand.tip_mounts[finger]), prefix=prefixed(finger, ""))
    root = spec.body(hand.root)
    for body in [root, *root.find_all(mujoco.mjtObj.mjOBJ_BODY)]:
        body.gravcomp = 1.0
    thing = OBJECTS.create(object_name, config)
    if not isinstance(thing, RollObject):
        raise ConfigurationError(f"object {object_name!r} is not a roll-stick object")
    thing.build(spec)
    for finger in PARKED:
        for body in spec.body(f"{finger}_base").find_all(mujoco.mjtObj.mjOBJ_BODY):
            for part in spec.body("object").find_all(mujoco.mjtObj.mjOBJ_BODY) + [spec.body("object")]:
                spec.add_exclude(bodyname1=body.name, bodyname2=part.name)
    return spec, digit, thing


class RollScene:
    """The compiled scene, its Digit renderer and perception, stepped posture by posture.

    Args:
        object_name: a name in ``OBJECTS``.
        seed: of the Digit's sensor noise.
    """

    def __init__(self, object_name: str = "stick", seed: int = 0, drive: Literal["pd", "torque"] = "pd") -> None:
        spec, self.digit, self.object = build_scene(object_name, drive)
        self.drive = drive
        self.object_name = object_name
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in allegro.JOINT_NAMES])
        self._dadr = np.array([m.jnt_dofadr[m.joint(j).id] for j in allegro.JOINT_NAMES])
        self._act = np.array([m.actuator(f"{j}_act").id for j in allegro.JOINT_NAMES])
        self._gel_site = m.site(prefixed("thumb", self.digit.gel_frame)).id
        self._gel_geom = m.geom(prefixed("thumb", "gel")).id
        self._index_tip = m.body(prefixed("index", "fingertip")).id
        self._object = m.body("object").id
        self._free_q = m.jnt_qposadr[m.joint("object_free").id]
        self._substeps = round(RAMP / m.opt.timestep), round(SETTLE / m.opt.timestep)
        self.renderer = DigitRenderer(m, prefixed("thumb", self.digit.camera), self.digit.optics, None, seed)
        mujoco.mj_forward(m, self.data)
        self.perception = DigitContactEstimator(self.renderer.render(self.data, False),
                                                self.digit.optics.geometry)
        self._target = full_posture(np.zeros(len(MOVING)))

    # -- geometry ---------------------------------------------------------------------------
    def gel_frame(self) -> tuple[FloatArray, FloatArray]:
        """The gel frame now: (origin m, rotation with the gel's x, y, z as columns)."""
        return self.data.site_xpos[self._gel_site].copy(), self.data.site_xmat[self._gel_site].reshape(3, 3).copy()

    def index_pad_centre(self) -> FloatArray:
        """The centre of the index tip's sphere (m, world)."""
        tip = self.data.xpos[self._index_tip]
        axis = self.data.xmat[self._index_tip].reshape(3, 3)[:, 2]
        return np.asarray(tip + axis * TIP_RADIUS)

    def index_tip_axes(self) -> FloatArray:
        """The index tip frame's axes (columns; x palmar, z along the finger)."""
        return np.array(self.data.xmat[self._index_tip].reshape(3, 3), dtype=float)

    def pose_hand(self, q: FloatArray, joints: tuple[int, ...] | None = None) -> None:
        """Set joint angles (no physics): all 16, or those of ``joints`` (CAN indices)."""
        cols = self._qadr if joints is None else self._qadr[list(joints)]
        self.data.qpos[cols] = q

    def park_object(self) -> None:
        """Put the object far from the hand (for collision checks of the hand alone)."""
        self.data.qpos[self._free_q:self._free_q + 3] = (0.0, 0.0, 1.0)

    # -- stepping ---------------------------------------------------------------------------
    def place(self, moving: FloatArray, y: float = 0.0, angle: float = 0.0) -> Reading:
        """Put the hand at ``moving`` (7,) rad and the object between the fingertips, its grasp
        point ``y`` m along the gel's y from its centre and its axis ``angle`` rad from the gel's
        x; then close and settle. The hand at rest, the object at rest (a manual put-back)."""
        q = full_posture(np.asarray(moving, dtype=float))
        if self.drive != "pd":
            raise ConfigurationError("place() and apply() drive PD targets; a torque-driven scene is placed "
                                     "with put_object() and driven by its hand's driver")
        self.put_object(q, y, angle)
        self.data.ctrl[self._act] = q
        self._target = q
        mujoco.mj_forward(self.model, self.data)
        return self.apply(q[list(MOVING)])

    def put_object(self, q: FloatArray, y: float = 0.0, angle: float = 0.0) -> None:
        """Reset the physics with the hand at ``q`` (16,) and the object between the fingertips
        (as :meth:`place`), at rest, without stepping; the clock runs on."""
        d = self.data
        now = d.time
        mujoco.mj_resetData(self.model, d)
        d.time = now
        d.qpos[self._qadr] = q
        mujoco.mj_kinematics(self.model, d)
        origin, axes = self.gel_frame()
        pad = self.index_pad_centre()
        depth = float(np.dot(pad - origin, axes[:, 2])) - TIP_RADIUS
        grasp = origin + axes[:, 1] * y + axes[:, 2] * max(depth / 2, self.object.radius)
        along = axes[:, 0] * math.cos(angle) + axes[:, 1] * math.sin(angle)
        frame = np.column_stack([along, np.cross(axes[:, 2], along), axes[:, 2]])
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, frame.ravel())
        d.qpos[self._free_q:self._free_q + 3] = grasp
        d.qpos[self._free_q + 3:self._free_q + 7] = quat
        mujoco.mj_forward(self.model, d)

    def apply(self, moving: FloatArray) -> Reading:
        """Ramp the targets to posture ``moving`` (7,) rad, hold it, and read."""
        goal = full_posture(np.asarray(moving, dtype=float))
        start = self._target
        ramp, settle = self._substeps
        chunk = 10
        for k in range(0, ramp, chunk):
            self.data.ctrl[self._act] = start + (goal - start) * min(1.0, (k + chunk) / ramp)
            mujoco.mj_step(self.model, self.data, nstep=chunk)
        self.data.ctrl[self._act] = goal
        mujoco.mj_step(self.model, self.data, nstep=settle)
        self._target = goal
        return self.read()

    def tick(self, target: FloatArray, period: float) -> None:
        """Hold the 16 joint targets ``target`` (rad) for ``period`` s: one control period."""
        self._target = np.asarray(target, dtype=float)
        self.data.ctrl[self._act] = self._target
        mujoco.mj_step(self.model, self.data, nstep=max(1, round(period / self.model.opt.timestep)))

    # -- the CAN emulator's plant (torque drive) and clock ------------------------------------
    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def now(self) -> float:
        return float(self.data.time)

    def set_hand_torques(self, torques: FloatArray) -> None:
        """N*m on the 16 joints (a torque-driven scene)."""
        self.data.ctrl[self._act] = torques

    def step(self, n_physics_steps: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=n_physics_steps)

    def hand_positions(self) -> FloatArray:
        """All 16 joint angles (rad), CAN order."""
        return np.asarray(self.data.qpos[self._qadr], dtype=float)

    def read(self) -> Reading:
        d = self.data
        n = d.ncon
        touching = bool(np.any((d.contact.geom1[:n] == self._gel_geom) | (d.contact.geom2[:n] == self._gel_geom)))
        contact = self.perception.estimate(self.renderer.render(d, touching))
        origin, _ = self.gel_frame()
        fallen = float(np.linalg.norm(d.xpos[self._object] - origin)) > DROP_DISTANCE
        hand = HandState(d.qpos[self._qadr[list(HAND_JOINTS)]].copy(),
                         d.actuator_force[self._act[list(HAND_JOINTS)]].copy())
        return Reading(contact, hand, fallen)

    def object_in_gel(self) -> tuple[float, float]:
        """Ground truth: the object's grasp point in the gel frame (x, y mm)."""
        origin, axes = self.gel_frame()
        p = axes.T @ (self.data.xpos[self._object] - origin)
        return float(p[0] * 1e3), float(p[1] * 1e3)

    def close(self) -> None:
        self.renderer.close()
