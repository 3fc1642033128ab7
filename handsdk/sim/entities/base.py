"""What a part of the MuJoCo world declares: the hand, a fingertip module, the scenery.

:mod:`handsdk.sim.world` composes a scene from parts and then reads it through the names the
parts declare here, never through names of its own:

* a fingertip module builds its own ``mujoco.MjSpec``, which the world attaches at its finger's
  tip-mount site with ``MjSpec.attach`` and the prefix ``"<finger>_"``; attachment carries the
  module's geoms, sites, sensors and ``touch_grid`` plugin with it, so one module serves every
  finger under the same local names;
* the hand, the table, the object and the stage add themselves to the world's spec under its
  worldbody (:class:`ScenePart`). Their names are the world's own vocabulary (joint
  ``"index_0"``, body ``"object"``, addressed by postures, tests and readouts), and an
  attachment with an empty prefix makes MuJoCo warn at every compile and write MUJOCO_LOG.TXT,
  so they are built in place rather than attached.

Adding a hand
    Write one file in ``handsdk/sim/entities/`` with a :class:`HandEntity` subclass, decorated
    ``@HANDS.register("myhand")``, whose ``__init__`` takes the :class:`~handsdk.sim.config.SimConfig`;
    fill in the attributes below and :meth:`ScenePart.build` (root body :attr:`HandEntity.root`
    under the worldbody, with a ``<finger>_tip_mount``-like site per finger). Select it with
    ``SimConfig(hand="myhand", fingertips={...})`` (or ``sim: {hand: myhand}`` in a rig file).
    The registry imports every module of this package on first use, so nothing else is edited.

Adding a fingertip module
    Likewise: a :class:`FingertipModule` subclass decorated ``@FINGERTIPS.register("mytip")``,
    whose spec holds one body named :attr:`FingertipModule.body` (its frame is the tip mount's:
    z along the finger, +x palmar) with the geoms, sites and sensors it declares. Select it per
    finger: ``SimConfig(fingertips={"index": "mytip", "thumb": "uskin"})``; a finger the config
    leaves out gets the hand's :attr:`HandEntity.bare_fingertip`. A module defined outside the
    package (a plug-in, a test) registers the same way, once imported.

Hands whose motors and joints differ
    A hand may report motors (:attr:`HandEntity.joints`: the joints its actuators turn) while
    its joints follow through a :class:`~handsdk.interfaces.specs.Transmission`
    (:attr:`HandEntity.transmission`): passive joints coupled to a motor's joint by an equality
    (:attr:`HandEntity.followers`, set with their leader on a reset), and passive spring hinges
    in series (:attr:`HandEntity.spring_joints`, whose angle the world reads out as a
    displacement). It may build its own fingertips (:attr:`HandEntity.built_in_tips`, declared
    as modules are, under the finger's prefix, but never attached) and a skin of distributed
    touch sensors (:attr:`HandEntity.skins`, a tactile source of the world by its name).

Names a part declares are its own (unprefixed for a fingertip: ``"pad"``, not
``"index_pad"``); :func:`prefixed` gives the name in the composed model.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import mujoco
import numpy as np

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.layout import TactileLayout
from handsdk.interfaces.samples import FloatArray
from handsdk.interfaces.specs import HandSpec, Transmission


def new_spec() -> mujoco.MjSpec:
    """An empty part: radians (the published limits are radians), MuJoCo's plugins enabled."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.activate_plugin("mujoco.sensor.touch_grid")
    return spec


def prefixed(finger: str, name: str) -> str:
    """The composed model's name of a fingertip module's element on ``finger``."""
    return f"{finger}_{name}"


class ScenePart(ABC):
    """A part built in place into the world's spec."""

    @abstractmethod
    def build(self, spec: mujoco.MjSpec) -> None:
        """Add this part to ``spec`` (the world's, not compiled), under its worldbody; called
        once per world. Options (timestep, solver) are the world's: a part leaves them alone."""


class HandEntity(ScenePart):
    """A hand: its kinematic tree, actuators and what the world needs to know to read it.

    Attributes:
        model_name: the hand's name in :class:`~handsdk.interfaces.specs.HandSpec`.
        root: the name of the hand's root body (every body of the hand is below it).
        joints: joint names, in the order of every positions array the hand reports.
        actuators: actuator names, in the order of every command array.
        actuated_joints: for each actuator, the index in :attr:`joints` of the joint whose
            position its target is (the encoder error of that joint offsets it).
        fingers: every finger, in the hand's order.
        tip_mounts: finger -> the site its fingertip module is attached at.
        pinch: the two fingers whose pads frame the stage: (upper, opposing); z of the stage
            frame runs from the second's pad to the first's.
        home: rad (n_joints,), the posture a reset goes to by default.
        bare_fingertip: the fingertip module of a finger the configuration leaves out.
        encoder_resolution: rad per count of the joint encoders (None: not quantised).
        transmission: how the hand's joints follow from :attr:`joints` (None: they are the joints).
        spring_joints: passive hinges in series with a motor, in the order of
            ``Transmission.springs``; a spring's displacement is its hinge's angle, negated.
        followers: passive joint -> (the joint of :attr:`joints` it is coupled to, ratio).
        built_in_tips: finger -> the fingertip the hand builds itself (no module is attached there).
        skins: name -> a skin of touch sensors on the hand's links.
        parameter_names: the names ``SimConfig.hand_parameters`` may override.
        object_start: m, world: where the object and the stage's holder are built.
        drop_height: m: an object whose centre falls below this was dropped.

    :meth:`build` honours ``SimConfig.hand_drive``: ``"pd"``, actuators whose control is a
    position target (rad, the hand's own servo law in the model); ``"torque"``, actuators that
    pass a torque through (N*m).
    """

    model_name: str
    root: str
    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    fingers: tuple[str, ...]
    tip_mounts: Mapping[str, str]
    pinch: tuple[str, str]
    home: FloatArray
    bare_fingertip: str = "round"
    encoder_resolution: float | None = None
    transmission: Transmission | None = None
    spring_joints: tuple[str, ...] = ()
    followers: Mapping[str, tuple[str, float]] = MappingProxyType({})
    built_in_tips: Mapping[str, FingertipModule] = MappingProxyType({})
    skins: Mapping[str, TouchSkin] = MappingProxyType({})
    parameter_names: frozenset[str] = frozenset()
    object_start: tuple[float, float, float] = (0.1, 0.0, 0.2)
    drop_height: float = 0.12

    @property
    def actuated_joints(self) -> tuple[int, ...]:
        """Default: one actuator per joint, in joint order."""
        if len(self.actuators) != len(self.joints):
            raise ConfigurationError(f"{type(self).__name__} has {len(self.actuators)} actuators on "
                                     f"{len(self.joints)} joints: it must say which joint each drives")
        return tuple(range(len(self.joints)))

    @abstractmethod
    def device_spec(self, max_step: float) -> HandSpec:
        """The Hand interface's spec of this hand (names, limits), as its driver reports it."""


class FingertipModule(ABC):
    """A fingertip, attached at a finger's tip mount: its contact geoms and its sensors.

    Attributes:
        body: the name of the module's one root body in its spec.
        contact_geoms: geoms an object can touch; a :class:`~handsdk.sim.world.Contact` names
            which. The first is the pad (:meth:`pad_coordinates` describes it).
        taxels: the name of a ``touch_grid`` sensor whose grid is :attr:`layout` (None: none).
        layout: the taxel layout (with :attr:`taxels`).
        force_torque: names of a force and a torque sensor on the mount (None: none).
        pad_centre: a site at the pad's palmar centre (None: none).
    """

    body: str = "fingertip"
    contact_geoms: tuple[str, ...] = ()
    taxels: str | None = None
    layout: TactileLayout | None = None
    force_torque: tuple[str, str] | None = None
    pad_centre: str | None = None

    @abstractmethod
    def build(self) -> mujoco.MjSpec:
        """A fresh spec (see :func:`new_spec`) whose worldbody holds the one body :attr:`body`."""

    def pad_coordinates(self, point: np.ndarray) -> tuple[float, float]:
        """Where a point (m, fingertip frame) lies on the pad: (height m from the pad centre,
        positive towards the tip; angle rad around it, 0 = palmar)."""
        raise ConfigurationError(f"fingertip module {type(self).__name__} has no pad coordinates")



class BuiltInFingertip(FingertipModule):
    """A fingertip its hand builds (:attr:`HandEntity.built_in_tips`): the same declarations as
    an attached module's, its names under the finger's prefix, but nothing of its own to build."""

    def build(self) -> mujoco.MjSpec:
        raise ConfigurationError(f"{type(self).__name__} is built by its hand, not attached")


@dataclass(frozen=True)
class TouchSkin:
    """Distributed touch sensors a hand declares: one MuJoCo ``touch`` sensor per taxel (the
    normal force, N, of the contacts in its site), in :attr:`layout`'s order, read out as counts
    in the z channel of an ``(n, 3)`` frame, ``bits`` deep.

    Attributes:
        sensors: the touch sensors' names, one per taxel of :attr:`layout`.
        counts_per_newton, noise_counts: gain, and the std of white noise in counts.
    """

    sensors: tuple[str, ...]
    layout: TactileLayout
    counts_per_newton: float
    noise_counts: float
    bits: int

    def counts(self, normal: np.ndarray, noise: np.ndarray | None, quantise: bool) -> np.ndarray:
        """(n, 3) counts of these normal forces (n,) N: with ``noise`` (n,) standard draws, rounded
        if ``quantise``, within the sensor's range."""
        counts = normal * self.counts_per_newton
        if noise is not None:
            counts += noise * self.noise_counts
        if quantise:
            counts = np.rint(counts)
        out = np.zeros((len(self.sensors), 3))
        out[:, 2] = np.minimum(np.maximum(counts, 0.0), float(2**self.bits - 1))  # np.clip's overhead
        return out
