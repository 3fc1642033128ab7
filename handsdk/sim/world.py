"""The MuJoCo world: parts composed with ``mujoco.MjSpec``, compiled once, stepped, read out.

Roles (after dm_control's composer): the parts in :mod:`handsdk.sim.entities` build themselves;
:func:`compose` puts them together: the table, the hand named by ``SimConfig.hand``, a fingertip
module on each of its fingers (``SimConfig.fingertips``; the others get the hand's bare tip),
attached at the finger's tip mount under the prefix ``"<finger>_"``, the object and the XYZ
stage. A hand may instead build its own fingertips and a skin of touch sensors, and report
motors whose joints follow through coupling and series springs (:mod:`handsdk.sim.entities.base`).
The world steps the physics and offers named readouts, finding every name through what
the parts declare (:mod:`handsdk.sim.entities.base`), so a new hand or fingertip is a new entity
file and a configuration line. Sim backends read only through these readouts; skills never see
MuJoCo.

Determinism: every random effect draws from one ``np.random.Generator`` seeded by
``SimConfig.seed``; MuJoCo itself is deterministic for the same inputs.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.layout import TactileLayout
from handsdk.sim.config import SimConfig
from handsdk.sim.entities import registry
from handsdk.sim.entities.allegro_hand import PALM_POS as PALM_POS  # the default hand's place
from handsdk.sim.entities.base import FingertipModule, HandEntity, TouchSkin, prefixed
from handsdk.sim.entities.objects import GraspedObject
from handsdk.sim.entities.stage import STAGE_HOLDER, STAGE_WELD, Stage
from handsdk.sim.entities.table import Table
from handsdk.sim.tactile_model import TaxelModel

logger = logging.getLogger(__name__)

DROP_HEIGHT = HandEntity.drop_height  # m, the default hand's: an object below this was dropped
OBJECT_START = HandEntity.object_start  # m, the default hand's: where the object and holder are built


@dataclass(frozen=True)
class Scene:
    """A composed scene before compiling, and the parts it was composed from."""

    spec: mujoco.MjSpec
    hand: HandEntity
    fingertips: dict[str, FingertipModule]  # every finger of the hand, in its order


def compose(config: SimConfig) -> Scene:
    """Compose the configured scene (not compiled); ConfigurationError for unknown names."""
    hand = registry.HANDS.create(config.hand, config)
    unknown = sorted(set(config.fingertips) - set(hand.fingers))
    if unknown:
        raise ConfigurationError(f"sim.fingertips names fingers {unknown} that the {config.hand!r} hand "
                                 f"does not have; its fingers: {', '.join(hand.fingers)}")
    unknown = sorted(set(config.hand_parameters) - hand.parameter_names)
    if unknown:
        raise ConfigurationError(f"sim.hand_parameters names {unknown}, which the {config.hand!r} hand does not "
                                 f"have; its parameters: {', '.join(sorted(hand.parameter_names)) or 'none'}")
    fingertips = {finger: _fingertip_of(hand, finger, config) for finger in hand.fingers}
    spec = mujoco.MjSpec()
    spec.activate_plugin("mujoco.sensor.touch_grid")
    spec.modelname = "handsdk_scene"
    spec.compiler.degree = False  # radians everywhere: the published limits are radians
    spec.option.timestep = config.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC  # the contact readout assumes it
    spec.option.impratio = 5.0  # stiffer friction cones: less creep in a light pinch
    spec.option.noslip_iterations = config.noslip_iterations
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480
    Table().build(spec)
    hand.build(spec)
    for finger, module in fingertips.items():
        if module is hand.built_in_tips.get(finger):
            continue
        if finger not in hand.tip_mounts:
            raise ConfigurationError(f"the {config.hand!r} hand has no tip mount on {finger!r} for a fingertip "
                                     f"module to attach at: leave {finger!r} out of sim.fingertips")
        mount = spec.site(hand.tip_mounts[finger])
        if mount is None:
            raise ConfigurationError(f"the {config.hand!r} hand declares tip mount {hand.tip_mounts[finger]!r} "
                                     f"for {finger!r} but builds no such site")
        spec.attach(module.build(), site=mount, prefix=prefixed(finger, ""))
    root = spec.body(hand.root)
    if root is None:
        raise ConfigurationError(f"the {config.hand!r} hand declares root body {hand.root!r} but builds none")
    if config.gravity_compensation:
        for body in [root, *root.find_all(mujoco.mjtObj.mjOBJ_BODY)]:
            body.gravcomp = 1.0
    GraspedObject(config.object, hand.object_start).build(spec)
    Stage(hand.object_start).build(spec)
    return Scene(spec, hand, fingertips)


def _fingertip_of(hand: HandEntity, finger: str, config: SimConfig) -> FingertipModule:
    """The module ``config`` names for ``finger``, else the hand's own fingertip, else its bare one."""
    name = config.fingertips.get(finger)
    if name is None and finger in hand.built_in_tips:
        return hand.built_in_tips[finger]
    return registry.FINGERTIPS.create(name or hand.bare_fingertip, config)


def build_spec(config: SimConfig) -> mujoco.MjSpec:
    """The configured scene as an MjSpec (not compiled)."""
    return compose(config).spec


def _slices(sizes: list[int]) -> list[slice]:
    """Consecutive slices of these sizes."""
    ends = np.cumsum(sizes, dtype=int).tolist()
    return [slice(end - size, end) for size, end in zip(sizes, ends)]


@dataclass(frozen=True)
class WorldSnapshot:
    state: np.ndarray
    stage_target: np.ndarray | None
    drift: tuple[np.ndarray, ...]  # per taxel group
    steps: int
    encoder_offsets: np.ndarray


@dataclass(frozen=True)
class Contact:
    """One contact between the object and a fingertip, in the fingertip frame."""

    geom: str  # which of the module's contact geoms, e.g. "pad" or "nail"
    position: np.ndarray  # (3,) m
    force: np.ndarray  # (3,) N, the object's push on the fingertip


@dataclass(frozen=True)
class _Readout:
    """One physics step's sensor readings, per taxel group, per F/T fingertip and per skin."""

    taxel_forces: list[np.ndarray]  # (n_fingers, n_taxels, 3) N per group
    counts: list[np.ndarray]  # the same in counts, with the sensor effects
    wrench: np.ndarray  # (n_ft_fingers, 6) force N, torque N*m
    skin_forces: list[np.ndarray]  # (n_sensors,) normal N per skin
    skin_counts: list[np.ndarray]  # (n_sensors, 3) counts per skin


@dataclass(frozen=True)
class _TaxelGroup:
    """The tactile fingertips that share one layout, read out by one :class:`TaxelModel`."""

    layout: TactileLayout
    model: TaxelModel
    fingers: tuple[str, ...]
    sensordata: np.ndarray  # indices of their touch-grid outputs, finger after finger


class World:
    """The compiled scene, its state and its readouts.

    >>> world = World(SimConfig.ideal())
    >>> world.hand_positions().shape
    (16,)
    """

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config or SimConfig()
        scene = compose(self.config)
        self.spec = scene.spec
        self.hand = scene.hand
        self.fingertips = scene.fingertips
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        hand = self.hand
        self._qadr = np.array([m.jnt_qposadr[self._id(mujoco.mjtObj.mjOBJ_JOINT, j)] for j in hand.joints])
        self._dadr = np.array([m.jnt_dofadr[self._id(mujoco.mjtObj.mjOBJ_JOINT, j)] for j in hand.joints])
        self._act = np.array([self._id(mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in hand.actuators])
        self._act_joint = np.array(hand.actuated_joints)
        self._spring_qadr = np.array([m.jnt_qposadr[self._id(mujoco.mjtObj.mjOBJ_JOINT, j)] for j in hand.spring_joints],
                                     dtype=int)
        self._follower_qadr = np.array([m.jnt_qposadr[self._id(mujoco.mjtObj.mjOBJ_JOINT, j)] for j in hand.followers],
                                       dtype=int)
        self._leader_qadr = self._qadr[[hand.joints.index(leader) for leader, _ in hand.followers.values()]]
        self._follower_ratio = np.array([ratio for _, ratio in hand.followers.values()])
        self._object_body = m.body("object").id
        self._object_geom = m.geom("object").id
        self._object_qadr = m.jnt_qposadr[m.joint("object_free").id]
        self._object_dadr = m.jnt_dofadr[m.joint("object_free").id]
        self._holder_mocap = m.body_mocapid[m.body(STAGE_HOLDER).id]
        self._weld = m.equality(STAGE_WELD).id
        self._tip_body = {f: self._id(mujoco.mjtObj.mjOBJ_BODY, prefixed(f, tip.body)) for f, tip in self.fingertips.items()}
        self._contact_fingers = tuple(f for f, tip in self.fingertips.items() if tip.contact_geoms)
        # geom id -> which fingertip (index into _contact_fingers, -1 none) and which of its
        # contact geoms (index into the module's contact_geoms).
        self._geom_finger = np.full(m.ngeom, -1)
        self._geom_kind = np.full(m.ngeom, -1)
        for i, f in enumerate(self._contact_fingers):
            for kind, part in enumerate(self.fingertips[f].contact_geoms):
                geom = self._id(mujoco.mjtObj.mjOBJ_GEOM, prefixed(f, part))
                self._geom_finger[geom], self._geom_kind[geom] = i, kind
        self._tip_ids = np.array([self._tip_body[f] for f in self._contact_fingers], dtype=int)
        self.ft_fingers = tuple(f for f, tip in self.fingertips.items() if tip.force_torque)
        self._ft_row = {f: i for i, f in enumerate(self.ft_fingers)}
        self._ft_index = np.array([m.sensor_adr[self._id(mujoco.mjtObj.mjOBJ_SENSOR, name)] + axis for f in self.ft_fingers
                                   for name in self.force_torque_sensors(f) for axis in range(3)], dtype=int)
        s = self.config.sensors
        self._ft_noise = (np.array([s.ft_noise_force] * 3 + [s.ft_noise_torque] * 3)
                          if s.ft_noise and self.ft_fingers else None)
        self.rng = np.random.default_rng(self.config.seed)
        self._taxel_groups = self._group_taxels()
        self.tactile_fingers = tuple(f for f in self.fingertips if self.fingertips[f].taxels)
        self._skins: tuple[TouchSkin, ...] = tuple(hand.skins.values())
        self._skin_row = {name: k for k, name in enumerate(hand.skins)}
        skin_index = [np.array([m.sensor_adr[self._id(mujoco.mjtObj.mjOBJ_SENSOR, n)] for n in skin.sensors], dtype=int)
                      for skin in self._skins]
        # One gather of every sensor's outputs per step (the F/T rows, each taxel group's, each
        # skin's), and one draw of every sensor's noise: each skin's, the F/T's, then each group's
        # (the seeds' order for the Allegro's, which has no skin).
        self._sensor_index = np.concatenate([self._ft_index, *(g.sensordata for g in self._taxel_groups), *skin_index])
        self._sensor_parts = _slices([self._ft_index.size] + [g.sensordata.size for g in self._taxel_groups]
                                     + [index.size for index in skin_index])
        self._draw_parts = _slices([index.size if self.config.tactile.noise else 0 for index in skin_index]
                                   + [0 if self._ft_noise is None else self._ft_index.size]
                                   + [g.model.n_draws for g in self._taxel_groups])
        self._n_draws = self._draw_parts[-1].stop
        self._taxel_row = {f: (g, group.fingers.index(f))
                           for g, group in enumerate(self._taxel_groups) for f in group.fingers}
        self._cache_step = -1
        self._cache: _Readout | None = None
        self._steps_per_period: dict[float, int] = {}
        self._steps = 0
        self.stage_origin = np.array(self.model.body_pos[self._object_body])
        self.stage_rotation = np.eye(3)
        self.stage_speed = 0.02  # m/s, holder travel speed
        self._stage_target: np.ndarray | None = None
        self._encoder_offsets = np.zeros(len(hand.joints))  # rad, link minus reading
        self._act_offsets = self._encoder_offsets[self._act_joint]  # the same, per actuator
        self._encoders_exact = False  # within exact_encoders()
        self.reset()

    def _id(self, kind: mujoco.mjtObj, name: str) -> int:
        """The id of a name an entity declared; ConfigurationError if its spec built none."""
        i = int(mujoco.mj_name2id(self.model, kind, name))
        if i < 0:
            raise ConfigurationError(f"an entity of this world declares {kind.name.removeprefix('mjOBJ_').lower()} "
                                     f"{name!r}, but its spec builds none")
        return i

    def force_torque_sensors(self, finger: str) -> tuple[str, str]:
        """The model's names of ``finger``'s force and torque sensors; ConfigurationError if none."""
        tip = self.fingertips.get(finger)
        if tip is None or tip.force_torque is None:
            raise self._no_force_torque(finger)
        return prefixed(finger, tip.force_torque[0]), prefixed(finger, tip.force_torque[1])

    def _no_force_torque(self, finger: str) -> ConfigurationError:
        return ConfigurationError(f"the {finger!r} fingertip has no F/T sensor; these have: "
                                  f"{', '.join(self.ft_fingers)}")

    def _group_taxels(self) -> list[_TaxelGroup]:
        """One :class:`TaxelModel` per distinct layout, over the fingertips that use it."""
        m = self.model
        by_layout: dict[str, list[str]] = {}
        layouts: dict[str, TactileLayout] = {}
        for f, tip in self.fingertips.items():
            if tip.taxels is None:
                continue
            if tip.layout is None:
                raise ConfigurationError(f"fingertip module {type(tip).__name__} declares taxels but no layout")
            by_layout.setdefault(tip.layout.name, []).append(f)
            layouts[tip.layout.name] = tip.layout
        groups = []
        for name, fingers in by_layout.items():
            layout = layouts[name]
            grid = 3 * layout.grid_shape[0] * layout.grid_shape[1]
            index = np.concatenate([np.arange(adr, adr + grid) for adr in (
                m.sensor_adr[self._id(mujoco.mjtObj.mjOBJ_SENSOR, prefixed(f, str(self.fingertips[f].taxels)))] for f in fingers)])
            model = TaxelModel(layout, self.config.tactile, self.rng, n_arrays=len(fingers))
            groups.append(_TaxelGroup(layout, model, tuple(fingers), index))
        return groups

    def tactile_layout(self, finger: str) -> TactileLayout:
        """The layout of ``finger``'s taxels, or of the hand's skin of that name."""
        if finger in self._skin_row:
            return self._skins[self._skin_row[finger]].layout
        return self._taxel_groups[self._taxel(finger)[0]].layout

    def _taxel(self, finger: str) -> tuple[int, int]:
        """(group, row) of a tactile fingertip."""
        where = self._taxel_row.get(finger)
        if where is None:
            raise ConfigurationError(f"the {finger} fingertip has no taxels; these have: "
                                     f"{', '.join(self.tactile_fingers + tuple(self._skin_row))}")
        return where

    @property
    def layout(self) -> TactileLayout:
        """The layout of the first tactile fingertip (the seeds' scene has one for both)."""
        return self._first_group().layout

    @property
    def taxels(self) -> TaxelModel:
        """The taxel model of the first tactile fingertip's layout."""
        return self._first_group().model

    def _first_group(self) -> _TaxelGroup:
        if not self._taxel_groups:
            raise ConfigurationError("no fingertip of this world has taxels")
        return self._taxel_groups[0]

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
                raise ConfigurationError(f"period {period} s is not a whole number of {self.timestep} s steps")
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
        self._set_encoder_offsets(self._draw_encoder_offsets(pos))
        q = np.asarray(self.hand.home if hand_posture is None else hand_posture, dtype=float)
        self.data.qpos[self._qadr] = q + self._encoder_offsets  # the encoders read ``q``
        if self.config.hand_drive == "pd":
            self.data.ctrl[self._act] = (q + self._encoder_offsets)[self._act_joint]
        self.data.qpos[self._object_qadr:self._object_qadr + 3] = pos
        self.data.qpos[self._object_qadr + 3:self._object_qadr + 7] = [1, 0, 0, 0]
        self.data.mocap_pos[self._holder_mocap] = pos
        self.data.mocap_quat[self._holder_mocap] = [1, 0, 0, 0]
        self.data.eq_active[self._weld] = holding
        self._couple_followers()
        self._stage_target = None
        for group in self._taxel_groups:
            group.model.reset()
        mujoco.mj_forward(self.model, self.data)
        self._steps = 0
        self._cache_step = -1

    def reseed(self, seed: int) -> None:
        """Restart every random effect's draws (the one generator they share) from ``seed``, as a
        world built with ``SimConfig(seed=seed)`` would draw them: an environment's ``reset(seed=...)``."""
        self.rng.bit_generator.state = np.random.default_rng(seed).bit_generator.state
        self._cache_step = -1

    def _draw_encoder_offsets(self, object_position: np.ndarray) -> np.ndarray:
        """``SensorEffects.encoder_error``'s draw for one placement. Its generator is seeded by
        the world's seed and the object's start (to the micrometre), not the world's: every try
        at one placement (the adaptive demonstrator's retries, its replay) meets the same hand,
        and the other effects draw as they would without it."""
        bound = self.config.sensors.encoder_error
        n = len(self.hand.joints)
        if bound == 0 or self._encoders_exact:
            return np.zeros(n)
        place = np.rint(np.asarray(object_position) * 1e6).astype(np.int64) & 0xFFFFFFFF
        rng = np.random.default_rng([self.config.seed & 0xFFFFFFFF, *place.tolist()])
        return rng.uniform(-bound, bound, n)

    def _set_encoder_offsets(self, offsets: np.ndarray) -> None:
        self._encoder_offsets = offsets
        self._act_offsets = offsets[self._act_joint]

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
        """This placement's draw of ``SensorEffects.encoder_error``: link minus reading, rad (n_joints,)."""
        return self._encoder_offsets.copy()

    def snapshot(self) -> WorldSnapshot:
        """Everything needed to come back to this instant (physics, stage, sensor drift)."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        drift = tuple(group.model._drift.copy() for group in self._taxel_groups)
        return WorldSnapshot(state, self._stage_target, drift, self._steps, self._encoder_offsets.copy())

    def restore(self, snap: WorldSnapshot) -> None:
        """Return to a :meth:`snapshot` (the random generator is not rewound).

        Devices keep their own state: a Hand's safety layer steps each target from the last one
        it sent, so deactivate and re-activate the hand after restoring, or the first targets
        of the replayed motion are limited from wherever the previous run ended.
        """
        mujoco.mj_setState(self.model, self.data, snap.state, mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(self.model, self.data)
        self._stage_target = None if snap.stage_target is None else snap.stage_target.copy()
        for group, drift in zip(self._taxel_groups, snap.drift, strict=True):
            group.model._drift[:] = drift
        self._steps = snap.steps
        self._set_encoder_offsets(snap.encoder_offsets.copy())
        self._cache_step = -1

    # -- hand -------------------------------------------------------------------------------
    def hand_positions(self) -> np.ndarray:
        """What the encoders read, rad (n_joints,): quantised, and off the links by :attr:`encoder_offsets`."""
        q: np.ndarray = self.data.qpos[self._qadr]  # fancy indexing: a copy, worked on in place
        q -= self._encoder_offsets
        resolution = self.hand.encoder_resolution
        if self.config.sensors.encoder_quantise and resolution is not None:
            q *= 1.0 / resolution
            np.rint(q, out=q)
            q *= resolution
        return q

    def spring_displacements(self) -> np.ndarray:
        """rad (n_springs,): each series spring's give, its hinge's angle negated (the hand's
        ``spring_joints``; none on a hand without springs)."""
        return np.asarray(-self.data.qpos[self._spring_qadr], dtype=np.float64)

    def joint_angles(self) -> np.ndarray:
        """rad: the hand's joints through its transmission (motor angles as :meth:`hand_positions`
        reads them, minus the spring displacements); the positions where motors are joints."""
        transmission = self.hand.transmission
        if transmission is None:
            return self.hand_positions()
        return np.asarray(transmission.joint_angles(self.hand_positions(), self.spring_displacements()),
                          dtype=np.float64)

    def _couple_followers(self) -> None:
        """Put every coupled passive joint where its leader's angle puts it."""
        self.data.qpos[self._follower_qadr] = self._follower_ratio * self.data.qpos[self._leader_qadr]

    def link_positions(self) -> np.ndarray:
        """Where the links are, rad (n_joints,): ground truth, as :meth:`object_position` is."""
        return np.asarray(self.data.qpos[self._qadr], dtype=np.float64)  # fancy indexing: a copy

    def hand_velocities(self) -> np.ndarray:
        return np.asarray(self.data.qvel[self._dadr], dtype=np.float64)  # fancy indexing: a copy

    def hand_torques(self) -> np.ndarray:
        """N*m the actuators applied in the last step."""
        return np.asarray(self.data.actuator_force[self._act], dtype=np.float64)

    def set_hand_targets(self, positions: npt.ArrayLike) -> None:
        """Position targets, rad, one per actuator (``hand_drive="pd"``)."""
        self._require_drive("pd")
        self.data.ctrl[self._act] = np.asarray(positions, dtype=float) + self._act_offsets

    def set_hand_torques(self, torques: npt.ArrayLike) -> None:
        """Joint torques, N*m, clamped by the model to the published limits (``hand_drive="torque"``)."""
        self._require_drive("torque")
        self.data.ctrl[self._act] = torques

    def _require_drive(self, drive: str) -> None:
        if self.config.hand_drive != drive:
            raise ConfigurationError(f"the world's hand is driven by {self.config.hand_drive!r}, not {drive!r}")

    # -- fingertips -------------------------------------------------------------------------
    def fingertip_pose(self, finger: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation (3, 3) of a fingertip frame."""
        self._fingertip(finger)
        b = self._tip_body[finger]
        return self.data.xpos[b].copy(), self.data.xmat[b].reshape(3, 3).copy()

    def _fingertip(self, finger: str) -> FingertipModule:
        tip = self.fingertips.get(finger)
        if tip is None:
            raise ConfigurationError(f"the {self.config.hand!r} hand has no finger {finger!r}; "
                                     f"its fingers: {', '.join(self.fingertips)}")
        return tip

    def pad_centre(self, finger: str) -> np.ndarray:
        """World position of the pad's palmar centre (the stage's (0, 0) for that finger)."""
        site = self._fingertip(finger).pad_centre
        if site is None:
            raise ConfigurationError(f"the {finger} fingertip ({type(self.fingertips[finger]).__name__}) "
                                     "declares no pad centre")
        return np.array(self.data.site(prefixed(finger, site)).xpos, dtype=np.float64)

    def _object_contacts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every object-fingertip contact, vectorised over MuJoCo's contact arrays: positions
        (k, 3) m and the forces the object exerts on the fingertip (k, 3) N, each in its
        fingertip's frame, which fingertip (k,) (index into ``_contact_fingers``) and which of
        its contact geoms (k,) (index into the module's ``contact_geoms``)."""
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

    def _contact_finger(self, finger: str) -> int:
        if finger not in self._contact_fingers:
            raise ConfigurationError(f"no fingertip {finger!r} with contact geoms; these have: "
                                     f"{', '.join(self._contact_fingers)}")
        return self._contact_fingers.index(finger)

    def contacts(self, finger: str) -> list[Contact]:
        """Object-fingertip contacts, in the fingertip frame."""
        i = self._contact_finger(finger)
        names = self.fingertips[finger].contact_geoms
        positions, forces, fingers, kinds = self._object_contacts()
        mine = fingers == i
        return [Contact(names[k], p, f) for p, f, k in zip(positions[mine], forces[mine], kinds[mine])]

    def contact_location(self, finger: str) -> tuple[float, float] | None:
        """Where the object touches a pad: (height m from the pad centre, positive towards the tip;
        angle rad around it, 0 = palmar), force-weighted over the pad contacts; None if none."""
        i = self._contact_finger(finger)
        positions, forces, fingers, kinds = self._object_contacts()
        pad = (kinds == 0) & (fingers == i)
        if not pad.any():
            return None
        weights = np.maximum(np.linalg.norm(forces[pad], axis=1), 1e-9)
        return self.fingertips[finger].pad_coordinates(np.average(positions[pad], axis=0, weights=weights))

    def _readouts(self) -> _Readout:
        """Taxel forces, counts and wrenches of every sensing fingertip, computed once per
        physics step however often read (a sample read twice is the same sample, noise included),
        all fingertips at once. The arrays are read-only: readers may hand out views of them."""
        if self._cache is None or self._cache_step != self._steps:
            outputs = self.data.sensordata[self._sensor_index]
            noise = self.rng.standard_normal(self._n_draws)
            parts, draws = self._sensor_parts, self._draw_parts
            n_skins, n_groups = len(self._skins), len(self._taxel_groups)
            wrench = outputs[parts[0]].reshape(len(self.ft_fingers), 6)
            if self._ft_noise is not None:
                wrench += noise[draws[n_skins]].reshape(wrench.shape) * self._ft_noise
            wrench.setflags(write=False)
            forces, counts = [], []
            for g, group in enumerate(self._taxel_groups, start=1):
                forces.append(group.model.forces(outputs[parts[g]]))
                counts.append(group.model.counts(forces[-1], self.config.control_period, noise[draws[n_skins + g]]))
                forces[-1].setflags(write=False)
                counts[-1].setflags(write=False)
            normals, skin_counts = [], []
            for k, skin in enumerate(self._skins):
                normals.append(outputs[parts[1 + n_groups + k]])
                draw = noise[draws[k]]
                skin_counts.append(skin.counts(normals[-1], draw if draw.size else None, self.config.tactile.quantise))
                normals[-1].setflags(write=False)
                skin_counts[-1].setflags(write=False)
            self._cache = _Readout(forces, counts, wrench, normals, skin_counts)
            self._cache_step = self._steps
        return self._cache

    def counts_reader(self, finger: str) -> Callable[[], np.ndarray]:
        """A function that returns ``finger``'s raw counts (n, 3) of the current step, read-only and
        not copied (:meth:`taxel_counts` copies): for a backend that copies them into its sample."""
        if finger in self._skin_row:
            k = self._skin_row[finger]
            return lambda: self._readouts().skin_counts[k]
        g, row = self._taxel(finger)
        return lambda: self._readouts().counts[g][row]

    def wrench_reader(self, finger: str) -> Callable[[], np.ndarray]:
        """A function that returns ``finger``'s F/T reading (6,) (force N, torque N*m) of the
        current step, read-only and not copied (:meth:`wrench` copies)."""
        row = self._ft_row.get(finger)
        if row is None:
            raise self._no_force_torque(finger)
        return lambda: self._readouts().wrench[row]

    def taxel_forces(self, finger: str) -> np.ndarray:
        """Ideal per-taxel forces (n, 3) N in taxel frames, before sensor effects (a skin's:
        the normal force in z)."""
        if finger in self._skin_row:
            forces = np.zeros((len(self._skins[self._skin_row[finger]].sensors), 3))
            forces[:, 2] = self._readouts().skin_forces[self._skin_row[finger]]
            return forces
        g, row = self._taxel(finger)
        return np.array(self._readouts().taxel_forces[g][row], dtype=np.float64)

    def taxel_counts(self, finger: str) -> np.ndarray:
        """Raw counts (n, 3) as the skin's electronics would report them."""
        if finger in self._skin_row:
            return np.array(self._readouts().skin_counts[self._skin_row[finger]], dtype=np.float64)
        g, row = self._taxel(finger)
        return np.array(self._readouts().counts[g][row], dtype=np.float64)

    def wrench(self, finger: str) -> tuple[np.ndarray, np.ndarray]:
        """(force (3,) N, torque (3,) N*m) from the fingertip's F/T sensor, in its frame.

        The sensor reports the force the distal link exerts on the fingertip, so it carries the
        fingertip's weight and inertia as a real one does (tare it in a fixed orientation)."""
        row = self._ft_row.get(finger)
        if row is None:
            raise self._no_force_torque(finger)
        reading = self._readouts().wrench[row]
        return reading[:3].copy(), reading[3:].copy()

    # -- object and stage -------------------------------------------------------------------
    def object_position(self) -> np.ndarray:
        return np.array(self.data.xpos[self._object_body], dtype=np.float64)

    def object_velocity(self) -> np.ndarray:
        return np.array(self.data.qvel[self._object_dadr:self._object_dadr + 3])

    def is_dropped(self) -> bool:
        return bool(self.object_position()[2] < self.hand.drop_height)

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
        midpoint of the pad centres of the hand's :attr:`~HandEntity.pinch` fingers (index and
        thumb on the Allegro). Axes: z from the opposing pad to the upper one (the grip axis), x
        along the upper fingertip towards its tip (made square to z), y = z x x.
        Seed 002 Fig. 5: "(X, Y) = (0, 0) is the center of the fingertip"."""
        upper, opposing = self.hand.pinch
        saved = self.data.qpos.copy()
        self.data.qpos[self._qadr] = grasp_posture
        self._couple_followers()
        mujoco.mj_kinematics(self.model, self.data)
        top, bottom = self.pad_centre(upper), self.pad_centre(opposing)
        along = self.fingertip_pose(upper)[1][:, 2]
        self.data.qpos[:] = saved
        mujoco.mj_kinematics(self.model, self.data)
        z = (top - bottom) / np.linalg.norm(top - bottom)
        x = along - z * (along @ z)
        x /= np.linalg.norm(x)
        self.stage_origin = (top + bottom) / 2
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
