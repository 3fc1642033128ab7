"""The TWENDY-ONE scene: the hand entity, an object, the XYZ stage and the floor, stepped and read.

Composed with ``mujoco.MjSpec`` from the parts in :mod:`handsdk.sim.entities`
(:mod:`~handsdk.sim.entities.twendy_one`, :mod:`~handsdk.sim.entities.objects`,
:mod:`~handsdk.sim.entities.stage`). The hand is upright as in the Allegro scene (palm facing +x,
fingers up), so the seeds' start has the index on top of the object and the thumb below it
(seed 000 Fig. 3: the fingertips on a vertical line), and the motion ends with them side by side.

Readouts are computed once per physics step and cached (a sample read twice is the same
sample, noise included): motor angles, spring displacements, joint angles, skin counts, wrenches.
Every random effect draws from one generator seeded by ``TwendySimConfig.seed``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.layouts import load_layout
from handsdk.sim.config import ObjectConfig
from handsdk.sim.entities.objects import GraspedObject
from handsdk.sim.entities.stage import STAGE_HOLDER, STAGE_WELD, Stage
from handsdk.sim.entities.twendy_one import build_twendy_hand

SKIN_LAYOUT = "twendy_one_skin_241"
PALM_POS = (0.0, 0.0, 0.15)  # m: the palm's base 15 cm above the floor
OBJECT_START = (0.07, 0.03, 0.27)  # m, world: in front of the palm, between index and thumb
DROP_HEIGHT = 0.05  # m above the floor: an object whose centre falls below this was dropped
FT_FINGERS = t1.FINGERS


class TwendySimConfig(BaseModel):
    """The TWENDY-ONE world: model overrides, object, physics and sensor effects."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    seed: int = Field(0, description="seeds every random effect")
    timestep: float = Field(0.002, gt=0, le=0.005, description="s, physics step: 2 ms keeps the "
                            "skin's and the coupling's 4 ms contact time constants at two steps, as "
                            "MuJoCo needs, at half the cost of 1 ms")
    control_period: float = Field(t1.SAMPLE_PERIOD, gt=0, description="s; seed 004 samples every 10 ms")
    model: dict[str, float] = Field(default_factory=dict, description="overrides of the hand's "
                                    "numbers by name (handsdk.hands.twendy_one.FACTS)")
    object: ObjectConfig = Field(default_factory=ObjectConfig)
    noise: bool = Field(True, description="skin and F/T noise (the parameters skin_noise_counts, ft_noise_*)")
    quantise: bool = Field(True, description="skin counts in whole 8-bit steps")
    gravity_compensation: bool = True
    noslip_iterations: int = Field(3, ge=0, le=50)

    @property
    def substeps(self) -> int:
        n = round(self.control_period / self.timestep)
        if n < 1 or abs(n * self.timestep - self.control_period) > 1e-9:
            raise ConfigurationError(f"control_period {self.control_period} s is not a whole number "
                                     f"of {self.timestep} s steps")
        return n

    @classmethod
    def ideal(cls, **kwargs: Any) -> TwendySimConfig:
        return cls(noise=False, quantise=False, **kwargs)


def skin_patches() -> list[dict[str, Any]]:
    """The skin layout's patches (which link each block of cells covers, and where)."""
    text = resources.files("handsdk.layouts").joinpath(f"{SKIN_LAYOUT}.json").read_text()
    patches: list[dict[str, Any]] = json.loads(text)["patches"]
    return patches


def build_twendy_spec(config: TwendySimConfig) -> mujoco.MjSpec:
    params = t1.twendy_parameters(config.model)
    spec = mujoco.MjSpec()
    spec.modelname = "handsdk_twendy_one"
    spec.compiler.degree = False
    spec.option.timestep = config.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 5.0
    spec.option.noslip_iterations = config.noslip_iterations
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480
    spec.worldbody.add_light(name="key", pos=[0.3, -0.3, 0.8], dir=[-0.3, 0.3, -1.0])
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.5, 0.5, 0.01],
                            rgba=[0.85, 0.87, 0.9, 1.0])
    build_twendy_hand(spec, spec.worldbody, PALM_POS, (1.0, 0.0, 0.0, 0.0), params, skin_patches())
    if config.gravity_compensation:
        for body in spec.bodies:
            if body.name not in ("world", "object", "stage_holder"):
                body.gravcomp = 1.0
    GraspedObject(config.object, OBJECT_START).build(spec)
    Stage(OBJECT_START).build(spec)
    spec.worldbody.add_camera(name="side", pos=[0.45, -0.25, 0.35], xyaxes=[0.5, 0.87, 0, -0.2, 0.1, 1])
    return spec


@dataclass
class _Cache:
    step: int = -1
    values: dict[str, np.ndarray] = field(default_factory=dict)


class TwendyWorld:
    """The compiled TWENDY-ONE scene, its state and its readouts.

    >>> world = TwendyWorld(TwendySimConfig.ideal())
    >>> world.motor_positions().shape, world.joint_angles().shape, world.skin_counts().shape
    ((13,), (16,), (241, 3))
    """

    def __init__(self, config: TwendySimConfig | None = None) -> None:
        self.config = config or TwendySimConfig()
        self.params = t1.twendy_parameters(self.config.model)
        self.hand_spec = t1.twendy_one_spec(self.params)
        self.transmission = t1.twendy_transmission(self.params)
        self.layout = load_layout(SKIN_LAYOUT)
        self.spec = build_twendy_spec(self.config)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._motor_q = np.array([m.jnt_qposadr[m.joint(n).id] for n in t1.MOTOR_NAMES])
        self._motor_v = np.array([m.jnt_dofadr[m.joint(n).id] for n in t1.MOTOR_NAMES])
        self._spring_q = np.array([m.jnt_qposadr[m.joint(f"{j}_spring").id] for j in t1.SPRING_JOINTS])
        self._act = np.array([m.actuator(f"{n}_act").id for n in t1.MOTOR_NAMES])
        self._skin = np.array([m.sensor_adr[m.sensor(f"skin{n:03d}").id] for n in range(t1.N_SKIN_SENSORS)])
        self._ft = np.concatenate([
            np.r_[m.sensor_adr[m.sensor(f"{f}_ft_force").id] + np.arange(3),
                  m.sensor_adr[m.sensor(f"{f}_ft_torque").id] + np.arange(3)] for f in FT_FINGERS])
        self._object_body = m.body("object").id
        self._holder = int(m.body_mocapid[m.body(STAGE_HOLDER).id])
        self._weld = m.equality(STAGE_WELD).id
        self._tip = {f: m.body(f"{f}_fingertip").id for f in FT_FINGERS}
        self.rng = np.random.default_rng(self.config.seed)
        self._ft_noise_scale = np.array([self.params["ft_noise_force"]] * 3 + [self.params["ft_noise_torque"]] * 3)
        self._cache = _Cache()
        self._steps = 0
        self.stage_origin = np.array(m.body_pos[self._object_body])
        self.stage_rotation = np.eye(3)
        self.stage_speed = 0.02
        self._stage_target: np.ndarray | None = None
        self.reset()

    # -- time -------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    def now(self) -> float:
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def step(self, n: int = 1) -> None:
        if self._stage_target is not None:
            self._move_holder(n * self.timestep)
        mujoco.mj_step(self.model, self.data, nstep=n)
        self._steps += n

    def step_control(self) -> None:
        self.step(self.config.substeps)

    def tick(self, period: float) -> None:
        """Timebase protocol: advance ``period`` s (a whole number of physics steps)."""
        n = round(period / self.timestep)
        if n < 1 or abs(n * self.timestep - period) > 1e-9:
            raise ConfigurationError(f"period {period} s is not a whole number of {self.timestep} s steps")
        self.step(n)

    def reset(self, motors: npt.ArrayLike | None = None, object_position: npt.ArrayLike | None = None,
              holding: bool = True) -> None:
        """Motors at ``motors`` (rad, default home) with relaxed springs, the object held by the
        stage at ``object_position`` (m, world)."""
        mujoco.mj_resetData(self.model, self.data)
        q = np.asarray(t1.HOME if motors is None else motors, dtype=float)
        self.set_kinematics(q)
        self.data.ctrl[self._act] = q
        pos = np.asarray(object_position if object_position is not None else
                         self.model.body_pos[self._object_body], dtype=float)
        adr = self.model.jnt_qposadr[self.model.joint("object_free").id]
        self.data.qpos[adr:adr + 7] = [*pos, 1, 0, 0, 0]
        self.data.mocap_pos[self._holder] = pos
        self.data.mocap_quat[self._holder] = [1, 0, 0, 0]
        self.data.eq_active[self._weld] = holding
        self._stage_target = None
        mujoco.mj_forward(self.model, self.data)
        self._steps = 0
        self._cache = _Cache()

    def set_kinematics(self, motors: npt.ArrayLike) -> None:
        """Put the motors at ``motors`` with the springs relaxed and the coupling exact."""
        q = np.asarray(motors, dtype=float)
        self.data.qpos[self._motor_q] = q
        self.data.qpos[self._spring_q] = 0.0
        for finger in t1.COUPLED_FINGERS:
            pip = q[t1.MOTOR_NAMES.index(f"{finger}_pip")]
            self.data.qpos[self.model.jnt_qposadr[self.model.joint(f"{finger}_dip_drive").id]] = \
                self.params["dip_pip_ratio"] * pip

    # -- hand -------------------------------------------------------------------------------
    def motor_positions(self) -> np.ndarray:
        return np.asarray(self.data.qpos[self._motor_q], dtype=np.float64)

    def motor_velocities(self) -> np.ndarray:
        return np.asarray(self.data.qvel[self._motor_v], dtype=np.float64)

    def motor_torques(self) -> np.ndarray:
        return np.asarray(self.data.actuator_force[self._act], dtype=np.float64)

    def spring_displacements(self) -> np.ndarray:
        """rad (6,): driven angle minus joint angle (the spring hinge's angle, negated)."""
        return np.asarray(-self.data.qpos[self._spring_q], dtype=np.float64)

    def joint_angles(self) -> np.ndarray:
        """rad (16,), through the published relation: motor angle minus spring displacement."""
        return self.transmission.joint_angles(self.motor_positions(), self.spring_displacements())

    def set_motor_targets(self, positions: npt.ArrayLike) -> None:
        self.data.ctrl[self._act] = positions

    # -- sensors ----------------------------------------------------------------------------
    def _readouts(self) -> dict[str, np.ndarray]:
        if self._cache.step != self._steps:
            normal = np.array(self.data.sensordata[self._skin])
            wrench = np.array(self.data.sensordata[self._ft]).reshape(len(FT_FINGERS), 6)
            counts = normal * self.params["skin_counts_per_newton"]
            if self.config.noise:  # one draw for every sensor: the skin's, then the F/T's
                noise = self.rng.standard_normal(counts.size + wrench.size)
                counts += noise[:counts.size] * self.params["skin_noise_counts"]
                wrench += noise[counts.size:].reshape(wrench.shape) * self._ft_noise_scale
            if self.config.quantise:
                counts = np.rint(counts)
            top = float(2**t1.SKIN_BITS - 1)
            skin = np.zeros((t1.N_SKIN_SENSORS, 3))
            skin[:, 2] = np.minimum(np.maximum(counts, 0.0), top)  # np.clip's overhead, 241 values a step
            self._cache = _Cache(self._steps, {"skin_forces": normal, "skin_counts": skin, "wrench": wrench})
        return self._cache.values

    def skin_forces(self) -> np.ndarray:
        """Ideal normal force on each skin sensor, N (241,), before sensor effects."""
        return np.array(self._readouts()["skin_forces"])

    def skin_counts(self) -> np.ndarray:
        """(241, 3) counts as the skin reports them: pressure in the z channel, 8-bit."""
        return np.array(self._readouts()["skin_counts"])

    def wrench(self, finger: str) -> tuple[np.ndarray, np.ndarray]:
        """(force N, torque N*m) of a fingertip's F/T sensor, in its frame (fingertip weight included)."""
        reading = self._readouts()["wrench"][FT_FINGERS.index(finger)]
        return reading[:3].copy(), reading[3:].copy()

    # -- fingertips, object, stage ----------------------------------------------------------
    def pad_centre(self, finger: str) -> np.ndarray:
        return np.array(self.data.site(f"{finger}_pad_centre").xpos, dtype=np.float64)

    def fingertip_pose(self, finger: str) -> tuple[np.ndarray, np.ndarray]:
        b = self._tip[finger]
        return self.data.xpos[b].copy(), self.data.xmat[b].reshape(3, 3).copy()

    def object_position(self) -> np.ndarray:
        return np.array(self.data.xpos[self._object_body], dtype=np.float64)

    def is_dropped(self) -> bool:
        return bool(self.object_position()[2] < DROP_HEIGHT)

    def touches(self, finger: str) -> bool:
        """Whether the object touches this finger's fingertip (pad or nail)."""
        body = self._tip[finger]
        geoms = self.data.contact.geom[:self.data.ncon]
        obj = self.model.geom("object").id
        for g1, g2 in geoms:
            other = g2 if g1 == obj else g1 if g2 == obj else -1
            if other >= 0 and self.model.geom_bodyid[other] == body:
                return True
        return False

    @property
    def stage_holding(self) -> bool:
        return bool(self.data.eq_active[self._weld])

    def stage_holder_position(self) -> np.ndarray:
        return np.array(self.data.mocap_pos[self._holder], dtype=np.float64)

    def stage_to_world(self, offset: npt.ArrayLike) -> np.ndarray:
        return np.asarray(self.stage_origin + self.stage_rotation @ np.asarray(offset, dtype=float))

    def world_to_stage(self, position: npt.ArrayLike) -> np.ndarray:
        return np.asarray(self.stage_rotation.T @ (np.asarray(position, dtype=float) - self.stage_origin))

    def define_stage_frame(self, origin: npt.ArrayLike) -> None:
        """The stage's (0, 0, 0) at a world point (the pinch centre of the start posture)."""
        self.stage_origin = np.asarray(origin, dtype=float).copy()

    def move_stage(self, offset: npt.ArrayLike) -> None:
        self._stage_target = self.stage_to_world(offset)

    @property
    def stage_moving(self) -> bool:
        return self._stage_target is not None

    def _move_holder(self, dt: float) -> None:
        if self._stage_target is None:
            return
        pos = self.data.mocap_pos[self._holder]
        delta = self._stage_target - pos
        dist = float(np.linalg.norm(delta))
        reach = self.stage_speed * dt
        if dist <= reach:
            pos[:] = self._stage_target
            self._stage_target = None
        else:
            pos[:] = pos + delta * (reach / dist)

    def release_object(self, retract: float = 0.06) -> None:
        self.set_stage_holding(False)
        self._stage_target = self.stage_holder_position() - np.array([0.0, 0.0, retract])

    def set_stage_holding(self, holding: bool) -> None:
        if holding and not self.stage_holding:
            self.data.mocap_pos[self._holder] = self.object_position()
            self.data.mocap_quat[self._holder] = self.data.xquat[self._object_body]
        self.data.eq_active[self._weld] = holding


