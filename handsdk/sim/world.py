"""The MuJoCo world: parts composed with ``mujoco.MjSpec``, compiled once, stepped, read out.

Roles (after dm_control's composer): entities in :mod:`handsdk.sim.entities` build their own
fragments; this module composes them (the seeds' scene: Allegro right hand, palm down, uSkin
fingertips with an F/T sensor each on index and thumb, the object, the XYZ stage), steps the
physics and offers named readouts. Sim backends read only through these readouts; skills never
see MuJoCo.

Determinism: every random effect draws from one ``np.random.Generator`` seeded by
``SimConfig.seed``; MuJoCo itself is deterministic for the same inputs.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.hands import allegro
from handsdk.layouts import load_layout
from handsdk.sim.config import SimConfig
from handsdk.sim.entities.allegro_hand import PALM_QUAT, build_hand
from handsdk.sim.entities.fingertip import PAD_CENTRE, PAD_SEMI_AXES, add_taxel_sensor, build_fingertip
from handsdk.sim.entities.ft_sensor import add_ft_sensor
from handsdk.sim.entities.objects import build_object
from handsdk.sim.entities.stage import STAGE_WELD, build_stage
from handsdk.sim.tactile_model import TaxelModel

logger = logging.getLogger(__name__)

FINGERTIPS = ("index", "thumb")  # the seeds' two fingers (seed 001 Sec. III-A)
PALM_POS = (0.0, 0.0, 0.20)  # m: palm upright, its base 20 cm above the floor
DROP_HEIGHT = 0.12  # m: an object whose centre falls below this was dropped


def build_spec(config: SimConfig) -> mujoco.MjSpec:
    """Compose the seeds' scene as an MjSpec (not compiled)."""
    layout = load_layout(config.tactile_layout)
    spec = mujoco.MjSpec()
    spec.activate_plugin("mujoco.sensor.touch_grid")
    spec.modelname = "handsdk_seed_scene"
    spec.compiler.degree = False  # radians everywhere: the published limits are radians
    spec.option.timestep = config.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 5.0  # stiffer friction cones: less creep in a light pinch
    spec.option.noslip_iterations = config.noslip_iterations
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480
    spec.worldbody.add_light(name="key", pos=[0.1, -0.3, 0.8], dir=[-0.1, 0.4, -1.0])
    spec.worldbody.add_light(name="fill", pos=[0.5, 0.4, 0.4], dir=[-1.0, -0.6, -0.5], diffuse=[0.4, 0.4, 0.4])
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.5, 0.5, 0.01],
                            rgba=[0.85, 0.87, 0.9, 1.0])
    names = build_hand(spec, spec.worldbody, PALM_POS, PALM_QUAT, config.hand_drive)
    for finger in allegro.FINGERS:
        mount = spec.site(names.tip_mounts[finger])
        tip = mount.parent.add_body(name=f"{finger}_fingertip", pos=list(mount.pos))
        if finger in FINGERTIPS:
            build_fingertip(tip, prefix=f"{finger}_")
            add_taxel_sensor(spec, tip, f"{finger}_", layout)
            add_ft_sensor(spec, f"{finger}_ft", f"{finger}_ft")
        else:  # parked fingers keep the published round tip
            tip.add_geom(name=f"{finger}_pad", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.012, 0, 0],
                         pos=[0, 0, 0.012], mass=0.0168, rgba=[0.3, 0.3, 0.3, 1.0])
    if config.gravity_compensation:
        for body in spec.bodies:
            if body.name not in ("world", "object", "stage_holder"):
                body.gravcomp = 1.0
    build_object(spec.worldbody, config.object, pos=(0.1, 0.0, 0.2))
    build_stage(spec, pos=(0.1, 0.0, 0.2))
    spec.worldbody.add_camera(name="side", pos=[0.10, -0.32, 0.27], xyaxes=[1, 0, 0, 0, 0.2, 1])
    return spec


@dataclass(frozen=True)
class WorldSnapshot:
    state: np.ndarray
    stage_target: np.ndarray | None
    drift: np.ndarray
    steps: int
    encoder_offsets: np.ndarray


@dataclass(frozen=True)
class Contact:
    """One contact between the object and a fingertip, in the fingertip frame."""

    geom: str  # "pad" or "nail"
    position: np.ndarray  # (3,) m
    force: np.ndarray  # (3,) N, the object's push on the fingertip


class World:
    """The compiled scene, its state and its readouts.

    >>> world = World(SimConfig.ideal())
    >>> world.hand_positions().shape
    (16,)
    """

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config or SimConfig()
        self.layout = load_layout(self.config.tactile_layout)
        self.spec = build_spec(self.config)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in allegro.JOINT_NAMES])
        self._dadr = np.array([m.jnt_dofadr[m.joint(j).id] for j in allegro.JOINT_NAMES])
        self._act = np.array([m.actuator(f"{j}_act").id for j in allegro.JOINT_NAMES])
        self._object_body = m.body("object").id
        self._object_geom = m.geom("object").id
        self._object_qadr = m.jnt_qposadr[m.joint("object_free").id]
        self._object_dadr = m.jnt_dofadr[m.joint("object_free").id]
        self._holder_mocap = m.body_mocapid[m.body("stage_holder").id]
        self._weld = m.equality(STAGE_WELD).id
        self._tip_body = {f: m.body(f"{f}_fingertip").id for f in FINGERTIPS}
        # geom id -> which fingertip (index into FINGERTIPS, -1 none) and kind (0 pad, 1 nail).
        self._geom_finger = np.full(m.ngeom, -1)
        self._geom_kind = np.full(m.ngeom, -1)
        for i, f in enumerate(FINGERTIPS):
            for kind, part in enumerate(("pad", "nail")):
                self._geom_finger[m.geom(f"{f}_{part}").id] = i
                self._geom_kind[m.geom(f"{f}_{part}").id] = kind
        if m.opt.cone != mujoco.mjtCone.mjCONE_ELLIPTIC:
            raise RuntimeError("the contact readout assumes elliptic friction cones")
        self._ft_adr = {f: (m.sensor_adr[m.sensor(f"{f}_ft_force").id],
                            m.sensor_adr[m.sensor(f"{f}_ft_torque").id]) for f in FINGERTIPS}
        self.rng = np.random.default_rng(self.config.seed)
        self.taxels = TaxelModel(self.layout, self.config.tactile, self.rng, n_arrays=len(FINGERTIPS))
        grid = 3 * self.layout.grid_shape[0] * self.layout.grid_shape[1]
        self._grid_index = np.concatenate([
            np.arange(m.sensor_adr[m.sensor(f"{f}_taxels").id], m.sensor_adr[m.sensor(f"{f}_taxels").id] + grid)
            for f in FINGERTIPS])
        self._tip_ids = np.array([self._tip_body[f] for f in FINGERTIPS])
        self._ft_index = np.concatenate([np.arange(fa, fa + 3).tolist() + np.arange(ta, ta + 3).tolist()
                                         for fa, ta in (self._ft_adr[f] for f in FINGERTIPS)])
        self._cache_step = -1
        self._cache: dict[str, np.ndarray] = {}
        self._steps_per_period: dict[float, int] = {}
        self._steps = 0
        self.stage_origin = np.array(self.model.body_pos[self._object_body])
        self.stage_rotation = np.eye(3)
        self.stage_speed = 0.02  # m/s, holder travel speed
        self._stage_target: np.ndarray | None = None
        self._encoder_offsets = np.zeros(len(allegro.JOINT_NAMES))  # rad, link minus reading
        self._encoders_exact = False  # within exact_encoders()
        self.reset()

    # -- time -------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def now(self) -> float:
        return float(self.data.time)

    def step(self, n_physics_steps: int = 1) -> None:
        if self._stage_target is not None:
            self._move_holder(n_physics_steps * self.timestep)
        mujoco.mj_step(self.model, self.data, nstep=n_physics_steps)
        self._steps += n_physics_steps

    def step_control(self) -> None:
        """Advance one control period (``SimConfig.control_period``)."""
        self.step(self.config.substeps)

    def tick(self, period: float) -> None:
        """Timebase protocol: advance ``period`` s (a whole number of physics steps)."""
        n = self._steps_per_period.get(period)
        if n is None:
            n = round(period / self.timestep)
            if abs(n * self.timestep - period) > 1e-9 or n < 1:
                raise ValueError(f"period {period} s is not a whole number of {self.timestep} s steps")
            self._steps_per_period[period] = n
        self.step(n)

    # -- reset ------------------------------------------------------------------------------
    def reset(self, hand_posture: npt.ArrayLike | None = None,
              object_position: npt.ArrayLike | None = None, holding: bool = True) -> None:
        """Put the hand at ``hand_posture`` (rad, default home) at rest and the object, held by
        the stage, at ``object_position`` (m, world; default: the stage's current holder)."""
        mujoco.mj_resetData(self.model, self.data)
        pos = np.asarray(object_position if object_position is not None else
                         self.model.body_pos[self._object_body], dtype=float)
        self._encoder_offsets = self._draw_encoder_offsets(pos)
        q = np.asarray(allegro.HOME if hand_posture is None else hand_posture, dtype=float)
        self.data.qpos[self._qadr] = q + self._encoder_offsets  # the encoders read ``q``
        if self.config.hand_drive == "pd":
            self.data.ctrl[self._act] = q + self._encoder_offsets
        self.data.qpos[self._object_qadr:self._object_qadr + 3] = pos
        self.data.qpos[self._object_qadr + 3:self._object_qadr + 7] = [1, 0, 0, 0]
        self.data.mocap_pos[self._holder_mocap] = pos
        self.data.mocap_quat[self._holder_mocap] = [1, 0, 0, 0]
        self.data.eq_active[self._weld] = holding
        self._stage_target = None
        self.taxels.reset()
        mujoco.mj_forward(self.model, self.data)
        self._steps = 0
        self._cache_step = -1

    def _draw_encoder_offsets(self, object_position: np.ndarray) -> np.ndarray:
        """``SensorEffects.encoder_error``'s draw for one placement. Its generator is seeded by
        the world's seed and the object's start (to the micrometre), not the world's: every try
        at one placement (the adaptive demonstrator's retries, its replay) meets the same hand,
        and the other effects draw as they would without it."""
        bound = self.config.sensors.encoder_error
        if bound == 0 or self._encoders_exact:
            return np.zeros(len(allegro.JOINT_NAMES))
        place = np.rint(np.asarray(object_position) * 1e6).astype(np.int64) & 0xFFFFFFFF
        rng = np.random.default_rng([self.config.seed & 0xFFFFFFFF, *place.tolist()])
        return rng.uniform(-bound, bound, len(allegro.JOINT_NAMES))

    @contextmanager
    def exact_encoders(self) -> Iterator[None]:
        """Within it, placements draw no encoder error: for a model of the nominal hand (the
        adaptive demonstrator's sensitivity, a teleoperator's knowledge of the hand)."""
        self._encoders_exact = True
        try:
            yield
        finally:
            self._encoders_exact = False

    @property
    def encoder_offsets(self) -> np.ndarray:
        """This placement's draw of ``SensorEffects.encoder_error``: link minus reading, rad (16,)."""
        return self._encoder_offsets.copy()

    def snapshot(self) -> WorldSnapshot:
        """Everything needed to come back to this instant (physics, stage, sensor drift)."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        return WorldSnapshot(state, self._stage_target, self.taxels._drift.copy(), self._steps,
                             self._encoder_offsets.copy())

    def restore(self, snap: WorldSnapshot) -> None:
        """Return to a :meth:`snapshot` (the random generator is not rewound).

        Devices keep their own state: a Hand's safety layer steps each target from the last one
        it sent, so deactivate and re-activate the hand after restoring, or the first targets
        of the replayed motion are limited from wherever the previous run ended.
        """
        mujoco.mj_setState(self.model, self.data, snap.state, mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(self.model, self.data)
        self._stage_target = None if snap.stage_target is None else snap.stage_target.copy()
        self.taxels._drift[:] = snap.drift
        self._steps = snap.steps
        self._encoder_offsets = snap.encoder_offsets.copy()
        self._cache_step = -1

    # -- hand -------------------------------------------------------------------------------
    def hand_positions(self) -> np.ndarray:
        """What the encoders read, rad (16,): quantised, and off the links by :attr:`encoder_offsets`."""
        q = self.link_positions() - self._encoder_offsets
        if self.config.sensors.encoder_quantise:
            q = np.rint(q * (1.0 / allegro.ENCODER_RAD_PER_COUNT)) * allegro.ENCODER_RAD_PER_COUNT
        return np.asarray(q, dtype=np.float64)

    def link_positions(self) -> np.ndarray:
        """Where the links are, rad (16,): ground truth, as :meth:`object_position` is."""
        return np.asarray(self.data.qpos[self._qadr], dtype=np.float64)  # fancy indexing: a copy

    def hand_velocities(self) -> np.ndarray:
        return np.asarray(self.data.qvel[self._dadr], dtype=np.float64)  # fancy indexing: a copy

    def hand_torques(self) -> np.ndarray:
        """N*m the actuators applied in the last step."""
        return np.asarray(self.data.actuator_force[self._act], dtype=np.float64)

    def set_hand_targets(self, positions: npt.ArrayLike) -> None:
        """PD targets, rad (``hand_drive="pd"``)."""
        self._require_drive("pd")
        self.data.ctrl[self._act] = np.asarray(positions, dtype=float) + self._encoder_offsets

    def set_hand_torques(self, torques: npt.ArrayLike) -> None:
        """Joint torques, N*m, clamped by the model to the published limits (``hand_drive="torque"``)."""
        self._require_drive("torque")
        self.data.ctrl[self._act] = torques

    def _require_drive(self, drive: str) -> None:
        if self.config.hand_drive != drive:
            raise RuntimeError(f"the world's hand is driven by {self.config.hand_drive!r}, not {drive!r}")

    # -- fingertips -------------------------------------------------------------------------
    def fingertip_pose(self, finger: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation (3, 3) of a fingertip frame."""
        b = self._tip_body[finger]
        return self.data.xpos[b].copy(), self.data.xmat[b].reshape(3, 3).copy()

    def pad_centre(self, finger: str) -> np.ndarray:
        """World position of the pad's palmar centre (the stage's (0, 0) for that finger)."""
        return np.array(self.data.site(f"{finger}_pad_centre").xpos, dtype=np.float64)

    def _object_contacts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every object-fingertip contact, vectorised over MuJoCo's contact arrays: positions
        (k, 3) m and the forces the object exerts on the fingertip (k, 3) N, each in its
        fingertip's frame, which fingertip (k,) (index into ``FINGERTIPS``) and the geom kind
        (k,) (0 pad, 1 nail)."""
        d = self.data
        n = d.ncon
        empty = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, int), np.zeros(0, int))
        if n == 0:
            return empty
        c = d.contact
        geom, adr = c.geom[:n], c.efc_address[:n]
        obj = self._object_geom
        other = np.where(geom[:, 0] == obj, geom[:, 1], geom[:, 0])
        finger, kind = self._geom_finger[other], self._geom_kind[other]
        keep = np.flatnonzero(((geom[:, 0] == obj) | (geom[:, 1] == obj)) & (adr >= 0) & (finger >= 0))
        if keep.size == 0:
            return empty
        # Elliptic cones: a contact's first three efc rows are its force in the contact frame
        # (normal, two tangents); the frame's rows are those axes in world coordinates.
        local = d.efc_force[adr[keep, None] + np.arange(3)]
        world_force = np.einsum("kij,ki->kj", c.frame[:n][keep].reshape(-1, 3, 3), local)
        sign = np.where(other[keep] == geom[keep, 1], 1.0, -1.0)[:, None]  # force on geom2 is +
        f = finger[keep]
        rot = d.xmat[self._tip_ids[f]].reshape(-1, 3, 3)
        rel = c.pos[:n][keep] - d.xpos[self._tip_ids[f]]
        return (np.einsum("kij,ki->kj", rot, rel), np.einsum("kij,ki->kj", rot, sign * world_force),
                f, kind[keep])

    def contacts(self, finger: str) -> list[Contact]:
        """Object-fingertip contacts, in the fingertip frame."""
        positions, forces, fingers, kinds = self._object_contacts()
        mine = fingers == FINGERTIPS.index(finger)
        return [Contact(("pad", "nail")[k], p, f)
                for p, f, k in zip(positions[mine], forces[mine], kinds[mine])]

    def contact_location(self, finger: str) -> tuple[float, float] | None:
        """Where the object touches a pad: (height m from the pad centre, positive towards the tip;
        angle rad around it, 0 = palmar), force-weighted over the pad contacts; None if none."""
        positions, forces, fingers, kinds = self._object_contacts()
        pad = (kinds == 0) & (fingers == FINGERTIPS.index(finger))
        if not pad.any():
            return None
        weights = np.maximum(np.linalg.norm(forces[pad], axis=1), 1e-9)
        p = np.average(positions[pad], axis=0, weights=weights)
        return (float(p[2] - PAD_CENTRE[2]),
                float(np.arctan2(p[1] / PAD_SEMI_AXES[1], p[0] / PAD_SEMI_AXES[0])))

    def _readouts(self) -> dict[str, np.ndarray]:
        """Taxel forces, counts and wrenches of both fingertips, computed once per physics step
        however often read (a sample read twice is the same sample, noise included)."""
        if self._cache_step != self._steps:
            rows, cols = self.layout.grid_shape
            binned = self.data.sensordata[self._grid_index].reshape(len(FINGERTIPS), 3, rows, cols)
            taxel_forces = self.taxels.forces(binned)
            wrench = np.array(self.data.sensordata[self._ft_index]).reshape(len(FINGERTIPS), 6)
            s = self.config.sensors
            if s.ft_noise:
                scale = np.array([s.ft_noise_force] * 3 + [s.ft_noise_torque] * 3)
                wrench += self.rng.normal(0.0, 1.0, wrench.shape) * scale
            self._cache = {"taxel_forces": taxel_forces,
                           "counts": self.taxels.counts(taxel_forces, self.config.control_period),
                           "wrench": wrench}
            self._cache_step = self._steps
        return self._cache

    def taxel_forces(self, finger: str) -> np.ndarray:
        """Ideal per-taxel forces (n, 3) N in taxel frames, before sensor effects."""
        return np.array(self._readouts()["taxel_forces"][FINGERTIPS.index(finger)], dtype=np.float64)

    def taxel_counts(self, finger: str) -> np.ndarray:
        """Raw counts (n, 3) as the uSkin board would report them."""
        return np.array(self._readouts()["counts"][FINGERTIPS.index(finger)], dtype=np.float64)

    def wrench(self, finger: str) -> tuple[np.ndarray, np.ndarray]:
        """(force (3,) N, torque (3,) N*m) from the fingertip's F/T sensor, in its frame.

        The sensor reports the force the distal link exerts on the fingertip, so it carries the
        fingertip's weight and inertia as a real one does (tare it in a fixed orientation)."""
        reading = self._readouts()["wrench"][FINGERTIPS.index(finger)]
        return reading[:3].copy(), reading[3:].copy()

    # -- object and stage -------------------------------------------------------------------
    def object_position(self) -> np.ndarray:
        return np.array(self.data.xpos[self._object_body], dtype=np.float64)

    def object_velocity(self) -> np.ndarray:
        return np.array(self.data.qvel[self._object_dadr:self._object_dadr + 3])

    def is_dropped(self) -> bool:
        return bool(self.object_position()[2] < DROP_HEIGHT)

    @property
    def stage_holding(self) -> bool:
        return bool(self.data.eq_active[self._weld])

    def stage_holder_position(self) -> np.ndarray:
        return np.array(self.data.mocap_pos[self._holder_mocap], dtype=np.float64)

    def set_stage_holder(self, position: npt.ArrayLike) -> None:
        """Move the holder (and a held object) to a world position, m."""
        self.data.mocap_pos[self._holder_mocap] = position

    def define_stage_frame(self, grasp_posture: npt.ArrayLike) -> None:
        """Set the stage's (0, 0, 0) to the object centre of a pinch at ``grasp_posture``: the
        midpoint of the index and thumb pad centres. Axes: z from the thumb pad to the index pad
        (the grip axis), x along the index fingertip towards its tip (made square to z), y = z x x.
        Seed 002 Fig. 5: "(X, Y) = (0, 0) is the center of the fingertip"."""
        saved = self.data.qpos.copy()
        self.data.qpos[self._qadr] = grasp_posture
        mujoco.mj_kinematics(self.model, self.data)
        index, thumb = self.pad_centre("index"), self.pad_centre("thumb")
        along = self.fingertip_pose("index")[1][:, 2]
        self.data.qpos[:] = saved
        mujoco.mj_kinematics(self.model, self.data)
        z = (index - thumb) / np.linalg.norm(index - thumb)
        x = along - z * (along @ z)
        x /= np.linalg.norm(x)
        self.stage_origin = (index + thumb) / 2
        self.stage_rotation = np.stack([x, np.cross(z, x), z], axis=1)

    def stage_to_world(self, offset: npt.ArrayLike) -> np.ndarray:
        return np.asarray(self.stage_origin + self.stage_rotation @ np.asarray(offset, dtype=float), dtype=np.float64)

    def world_to_stage(self, position: npt.ArrayLike) -> np.ndarray:
        return np.asarray(self.stage_rotation.T @ (np.asarray(position, dtype=float) - self.stage_origin),
                          dtype=np.float64)

    def move_stage(self, offset: npt.ArrayLike) -> None:
        """Start moving the holder towards a stage-frame offset (m) at ``stage_speed``."""
        self._stage_target = self.stage_to_world(offset)

    @property
    def stage_moving(self) -> bool:
        return self._stage_target is not None

    def _move_holder(self, dt: float) -> None:
        pos = self.data.mocap_pos[self._holder_mocap]
        delta = self._stage_target - pos
        dist = float(np.linalg.norm(delta))
        reach = self.stage_speed * dt
        if dist <= reach:
            pos[:] = self._stage_target
            self._stage_target = None
        else:
            pos[:] = pos + delta * (reach / dist)

    def release_object(self, retract: float = 0.06) -> None:
        """Let go of the object and lower the holder ``retract`` m away from it."""
        self.set_stage_holding(False)
        self._stage_target = self.stage_holder_position() - np.array([0.0, 0.0, retract])

    def set_stage_holding(self, holding: bool) -> None:
        if holding and not self.stage_holding:
            # Re-grip where the object is now, so the weld does not yank it.
            self.data.mocap_pos[self._holder_mocap] = self.object_position()
            self.data.mocap_quat[self._holder_mocap] = self.data.xquat[self._object_body]
        self.data.eq_active[self._weld] = holding
