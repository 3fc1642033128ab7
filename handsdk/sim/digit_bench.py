"""A Digit on a bench: the gel facing up and one object pressed into it with a known force.

What the pictures in ``docs/hardware/digit.md``, the perception's ground-truth test, the
emulator's rendered stream and the render benchmark use: the Digit module of the hand
(:func:`~handsdk.sim.entities.digit.add_digit`) fixed to the world with its gel frame on the
world's axes, and a presser that holds the object above it at an in-plane position and angle
(a mocap body) while a motor on a vertical slide pushes it into the gel with ``force`` N.
Gravity is off: the gel carries exactly that force.

Objects: ``"stick"`` (seed 003's: 2.5 mm radius, 125 mm long, along x at angle 0),
``"sphere"`` (5 mm radius), ``"edge"`` (a 40 mm cube's edge, along x at angle 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.digit_render import DigitOptics, DigitRenderer, Image
from handsdk.sim.entities.digit import add_digit

Shape = Literal["stick", "sphere", "edge"]
STICK_RADIUS = 0.0025  # m, seed 003 Sec. 4.1
STICK_LENGTH = 0.125  # m
SPHERE_RADIUS = 0.005  # m
CUBE_HALF = 0.020  # m
LIFT = 0.004  # m above the gel when not pressing
TIMESTEP = 0.001  # s


def _object(body: mujoco.MjsBody, shape: Shape) -> None:
    common = {"name": "object", "mass": 0.0015, "condim": 4, "rgba": [0.8, 0.6, 0.3, 1.0]}
    if shape == "stick":
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[STICK_RADIUS, STICK_LENGTH / 2, 0],
                      pos=[0, 0, STICK_RADIUS], quat=[math.cos(math.pi / 4), 0, math.sin(math.pi / 4), 0],
                      **common)
    elif shape == "sphere":
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[SPHERE_RADIUS, 0, 0],
                      pos=[0, 0, SPHERE_RADIUS], **common)
    elif shape == "edge":
        half = CUBE_HALF
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[half, half, half],
                      pos=[0, 0, half * math.sqrt(2)],
                      quat=[math.cos(math.pi / 8), math.sin(math.pi / 8), 0, 0], **common)
    else:
        raise ConfigurationError(f"bench object must be stick, sphere or edge, not {shape!r}")


def build_bench(shape: Shape, optics: DigitOptics) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = TIMESTEP
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.visual.global_.offwidth, spec.visual.global_.offheight = 640, 640
    spec.stat.extent = 0.1  # near plane 1 mm in front of cameras
    digit = spec.worldbody.add_body(name="digit")
    add_digit(digit, optics, np.zeros(3), np.eye(3))
    holder = spec.worldbody.add_body(name="holder", mocap=True, pos=[0, 0, LIFT])
    presser = holder.add_body(name="presser")
    presser.add_joint(name="press", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1], damping=2.0,
                      range=[-0.01, 0.02], limited=mujoco.mjtLimited.mjLIMITED_FALSE)
    _object(presser, shape)
    act = spec.add_actuator(name="press", target="press", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.gainprm[0] = 1.0
    act.ctrlrange = [-100.0, 100.0]
    spec.worldbody.add_camera(name="overview", pos=[0.0, -0.06, 0.05], xyaxes=[1, 0, 0, 0, 0.6, 0.8])
    return spec


@dataclass(frozen=True)
class Press:
    """Where the object stands on the gel after :meth:`DigitBench.press` (ground truth).

    Attributes:
        x, y: m, the object's axis over the gel frame (the stick's axis, the sphere's centre,
            the edge's line).
        angle: rad, of the stick's or edge's axis from the gel's x towards y.
        force: N the gel carries.
        penetration: m, the physics' deepest penetration into the gel.
    """

    x: float
    y: float
    angle: float
    force: float
    penetration: float


class DigitBench:
    """The bench scene, its renderer and its presser. A clock (``now()``) and timebase (``tick``)."""

    def __init__(self, shape: Shape = "stick", optics: DigitOptics | None = None, seed: int = 0,
                 background: Image | None = None) -> None:
        self.shape = shape
        self.optics = optics or DigitOptics()
        self.model = build_bench(shape, self.optics).compile()
        self.data = mujoco.MjData(self.model)
        self.renderer = DigitRenderer(self.model, "digit_camera", self.optics, background, seed)
        self._gel = self.model.geom("gel").id
        self._object = self.model.geom("object").id
        self._press = self.model.joint("press").qposadr[0]
        mujoco.mj_forward(self.model, self.data)

    # -- clock and timebase -----------------------------------------------------------------
    def now(self) -> float:
        return float(self.data.time)

    def tick(self, period: float) -> None:
        mujoco.mj_step(self.model, self.data, nstep=max(1, round(period / TIMESTEP)))

    # -- pressing ---------------------------------------------------------------------------
    def place(self, x: float = 0.0, y: float = 0.0, angle: float = 0.0, force: float = 0.0) -> None:
        """Hold the object over (x, y) at ``angle`` and push it with ``force`` N (0: lifted)."""
        self.data.mocap_pos[0] = [x, y, LIFT]
        self.data.mocap_quat[0] = [math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)]
        self.data.ctrl[0] = -force

    def press(self, x: float = 0.0, y: float = 0.0, angle: float = 0.0, force: float = 1.0,
              settle: float = 0.3) -> Press:
        """Press from just above the gel and let it settle ``settle`` s; the ground truth."""
        self.place(x, y, angle, force)
        self.data.qpos[self._press] = -LIFT + 1e-4 if force > 0 else 0.0
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)
        self.tick(settle)
        return self.ground_truth()

    def touching(self) -> bool:
        c = self.data.contact
        n = self.data.ncon
        return bool(np.any((c.geom1[:n] == self._gel) | (c.geom2[:n] == self._gel)))

    def penetration(self) -> float:
        """m, the deepest penetration of the object into the gel (0 if none)."""
        deepest = 0.0
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            if {c.geom1, c.geom2} == {self._gel, self._object}:
                deepest = max(deepest, -float(c.dist))
        return deepest

    def gel_force(self) -> float:
        """N, the normal force the object puts on the gel."""
        total = 0.0
        wrench = np.zeros(6)
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            if {c.geom1, c.geom2} == {self._gel, self._object}:
                mujoco.mj_contactForce(self.model, self.data, i, wrench)
                total += float(wrench[0])
        return total

    def ground_truth(self) -> Press:
        pos = self.data.mocap_pos[0]
        q = self.data.mocap_quat[0]
        angle = 2.0 * math.atan2(q[3], q[0])
        angle = (angle + math.pi / 2) % math.pi - math.pi / 2
        return Press(float(pos[0]), float(pos[1]), angle, self.gel_force(), self.penetration())

    # -- images -----------------------------------------------------------------------------
    def render(self) -> Image:
        return self.renderer.render(self.data, self.touching())

    def indentation(self) -> npt.NDArray[np.float32]:
        return self.renderer.depth.indentation(self.data)

    def close(self) -> None:
        self.renderer.close()
