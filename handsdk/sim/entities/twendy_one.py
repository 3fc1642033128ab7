"""The TWENDY-ONE hand as an MJCF fragment: primitive geoms sized from the published figures.

Every size, limit, stiffness and gain comes from :mod:`handsdk.hands.twendy_one` (published where
a source gives it, an estimate marked so where none does), so a configured override changes the
model. The model:

* chain per finger (index, middle, little): palm -> MP2 (abduction) -> MP1 motor -> MP1 spring
  -> proximal -> PIP -> middle -> DIP drive -> DIP spring -> distal -> fingertip (welded, behind
  a 6-axis F/T sensor). The DIP drive follows the PIP through a joint equality (the coupling);
  each spring is a passive hinge in series with its motor, on the same axis (stiffness and
  range as parameters). Joint angle = motor + spring hinge, i.e. motor - displacement.
* thumb: CM1 (opposition, about the palm's long axis), CM2, MP, IP flexion, no springs.
* skin: every hand geom is soft (``skin_timeconst``) and grippy; a thin hard, slippery nail on
  the dorsal side of each distal link. Hand geoms collide only with the object and the floor.
* tactile sensing: one MuJoCo ``touch`` sensor per skin sensor, a box site straddling the skin
  over its cell (positions from the layout's patches), summing the normal forces of contacts in
  it, inside ``mj_step``.

:class:`TwendyOneHand` is the hand entity ``"twendy_one"`` of the composed world
(:mod:`handsdk.sim.entities.base`): ``SimConfig(hand="twendy_one", fingertips={})`` puts it, its
own fingertips (pad, nail, F/T) and its skin (the tactile source ``"skin"``) in the scene with the
table, the object and the stage; ``SimConfig.hand_parameters`` overrides its numbers by name.

Frame (hand): palm upright, palmar side +x, fingers along +z, the index towards +y; the thumb
sits on the index side. Finger bodies: z along the finger, +x palmar, flexion about +y.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from handsdk.hands import twendy_one as t1
from handsdk.hands.twendy_one import COUPLED_FINGERS, MOTOR_NAMES, SPRING_JOINTS, TwendyParameters
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.specs import HandSpec, frozen_array
from handsdk.layouts import load_layout
from handsdk.sim.entities.base import BuiltInFingertip, HandEntity, TouchSkin
from handsdk.sim.entities.registry import HANDS

if TYPE_CHECKING:
    from handsdk.sim.config import SimConfig

SKIN_LAYOUT = "twendy_one_skin_241"
PALM_POS = (0.0, 0.0, 0.15)  # m: the palm's base 15 cm above the floor
OBJECT_START = (0.07, 0.03, 0.27)  # m, world: in front of the palm, between index and thumb
DROP_HEIGHT = 0.05  # m above the floor: an object whose centre falls below this was dropped
HAND_CONTYPE, HAND_CONAFFINITY = 2, 1  # hand geoms meet the object (contype 1) but not each other
_SMALL_INERTIA = {"mass": 1e-4, "inertia": [1e-9, 1e-9, 1e-9]}
_THUMB_QUAT = (0.5, -0.5, -0.5, -0.5)  # thumb frame: z along hand +y, x (curl) along hand +z
_SKIN_RGBA = [0.92, 0.86, 0.80, 1.0]
_NAIL_RGBA = [0.97, 0.97, 0.95, 1.0]
SENSOR_DEPTH = 0.004  # m, half-depth of a touch site across the skin surface
# Numerics, not hand facts: a small armature keeps the light passive hinges (springs, the DIP's
# drive) stable at 2 ms steps, and a stiff equality holds the coupling within a few mrad.
_PASSIVE_ARMATURE = 1e-4  # kg*m^2
_COUPLING_SOLREF = (0.004, 1.0)


@dataclass(frozen=True)
class TwendyNames:
    """Names in the compiled model."""

    motor_joints: tuple[str, ...]  # 13, motor order
    actuators: tuple[str, ...]
    spring_joints: tuple[str, ...]  # 6, spring order (``SPRING_JOINTS``)
    skin_sensors: tuple[str, ...]  # 241, layout order
    fingertips: dict[str, str]  # finger -> fingertip body


def _capsule(body: mujoco.MjsBody, name: str, length: float, radius: float, density: float,
             skin: Mapping[str, Any]) -> None:
    body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0, 0, length],
                  size=[radius, 0, 0], density=density, rgba=_SKIN_RGBA, **skin)


def _hinge(body: mujoco.MjsBody, name: str, axis: tuple[float, float, float], lower: float, upper: float,
           armature: float, damping: float, stiffness: float = 0.0) -> None:
    body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis), range=[lower, upper],
                   armature=armature, stiffness=stiffness, damping=damping, springref=0.0)


def build_twendy_hand(spec: mujoco.MjSpec, parent: mujoco.MjsBody, pos: tuple[float, float, float],
                      quat: tuple[float, float, float, float], p: TwendyParameters,
                      patches: Sequence[Mapping[str, Any]]) -> TwendyNames:
    """Add the hand under ``parent``; ``patches`` are the skin layout's patches, in atlas order
    of the layout's cells (see :func:`skin_cells`)."""
    skin = {"solref": [p["skin_timeconst"], 1.0], "solimp": [0.85, 0.95, p["skin_thickness"], 0.5, 2.0],
            "friction": [p["skin_friction"], 0.005, 0.0001], "condim": 4,
            "contype": HAND_CONTYPE, "conaffinity": HAND_CONAFFINITY}
    rho, arm, jd = p["link_density"], p["motor_armature"], p["joint_damping"]
    palm = parent.add_body(name="palm", pos=list(pos), quat=list(quat))
    half = (p["palm_thickness"] / 2, p["palm_width"] / 2, p["palm_length"] / 2)
    palm.add_geom(name="palm", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), pos=[0, 0, half[2]],
                  density=p["palm_density"], rgba=_SKIN_RGBA, **skin)
    tips: dict[str, str] = {}
    spacing = p["finger_spacing"]
    for k, finger in enumerate(COUPLED_FINGERS):
        base = palm.add_body(name=f"{finger}_base", pos=[0, half[1] - p["index_base_inset"] - k * spacing,
                                                        p["palm_length"]],
                             explicitinertial=True, **_SMALL_INERTIA)
        _hinge(base, f"{finger}_mp2", (1, 0, 0), *p.limits(f"{finger}_mp2"), arm, jd)
        mp1 = base.add_body(name=f"{finger}_mp1_motor_body", explicitinertial=True, **_SMALL_INERTIA)
        _hinge(mp1, f"{finger}_mp1", (0, 1, 0), *p.limits(f"{finger}_mp1"), arm, jd)
        proximal = mp1.add_body(name=f"{finger}_proximal")
        reach = p["mp1_spring_range"]
        _hinge(proximal, f"{finger}_mp1_spring", (0, 1, 0), -reach, reach, _PASSIVE_ARMATURE,
               damping=p["spring_damping"], stiffness=p["mp1_stiffness"])
        lp, lm = p.link_length(finger, "proximal"), p.link_length(finger, "middle")
        _capsule(proximal, f"{finger}_proximal", lp, p.link_radius(finger, "proximal"), rho, skin)
        middle = proximal.add_body(name=f"{finger}_middle", pos=[0, 0, lp])
        _hinge(middle, f"{finger}_pip", (0, 1, 0), *p.limits(f"{finger}_pip"), arm, jd)
        _capsule(middle, f"{finger}_middle", lm, p.link_radius(finger, "middle"), rho, skin)
        drive = middle.add_body(name=f"{finger}_dip_drive_body", pos=[0, 0, lm], explicitinertial=True,
                                **_SMALL_INERTIA)
        _hinge(drive, f"{finger}_dip_drive", (0, 1, 0), *p.limits(f"{finger}_dip"), _PASSIVE_ARMATURE,
               damping=0.0)
        distal = drive.add_body(name=f"{finger}_distal")
        reach = p["dip_spring_range"]
        _hinge(distal, f"{finger}_dip_spring", (0, 1, 0), -reach, reach, _PASSIVE_ARMATURE,
               damping=p["spring_damping"], stiffness=p["dip_stiffness"])
        eq = spec.add_equality(name=f"{finger}_dip_pip", type=mujoco.mjtEq.mjEQ_JOINT,
                               name1=f"{finger}_dip_drive", name2=f"{finger}_pip")
        eq.data[:5] = [0.0, p["dip_pip_ratio"], 0.0, 0.0, 0.0]
        eq.solref = list(_COUPLING_SOLREF)
        tips[finger] = _fingertip(spec, distal, finger, p, skin)
    thumb = palm.add_body(name="thumb_base", pos=[p["thumb_base_depth"], half[1] - p["thumb_base_inset"],
                                                   p["thumb_base_height"]],
                          quat=list(_THUMB_QUAT), explicitinertial=True, **_SMALL_INERTIA)
    _hinge(thumb, "thumb_cm1", (-1, 0, 0), *p.limits("thumb_cm1"), arm, jd)
    metacarpal = thumb.add_body(name="thumb_metacarpal")
    _hinge(metacarpal, "thumb_cm2", (0, 1, 0), *p.limits("thumb_cm2"), arm, jd)
    lt = p.link_length("thumb", "metacarpal")
    _capsule(metacarpal, "thumb_metacarpal", lt, p.link_radius("thumb", "metacarpal"), rho, skin)
    proximal = metacarpal.add_body(name="thumb_proximal", pos=[0, 0, lt])
    _hinge(proximal, "thumb_mp", (0, 1, 0), *p.limits("thumb_mp"), arm, jd)
    _capsule(proximal, "thumb_proximal", p.link_length("thumb", "proximal"), p.link_radius("thumb", "proximal"),
             rho, skin)
    distal = proximal.add_body(name="thumb_distal", pos=[0, 0, p.link_length("thumb", "proximal")])
    _hinge(distal, "thumb_ip", (0, 1, 0), *p.limits("thumb_ip"), arm, jd)
    tips["thumb"] = _fingertip(spec, distal, "thumb", p, skin)
    _add_actuators(spec, p)
    sensors = _add_skin_sensors(spec, patches, p)
    return TwendyNames(motor_joints=MOTOR_NAMES, actuators=tuple(f"{m}_act" for m in MOTOR_NAMES),
                       spring_joints=tuple(f"{j}_spring" for j in SPRING_JOINTS), skin_sensors=sensors,
                       fingertips=tips)


def _fingertip(spec: mujoco.MjSpec, distal: mujoco.MjsBody, finger: str, p: TwendyParameters,
               skin: Mapping[str, Any]) -> str:
    """Distal link stub, then the fingertip body (pad and nail) behind an F/T sensor site."""
    radius, tip_length = p.link_radius(finger, "distal"), p.fingertip_length(finger)
    stub = p.link_length(finger, "distal") - tip_length
    _capsule(distal, f"{finger}_distal", stub, radius, p["link_density"], skin)
    distal.add_site(name=f"{finger}_ft", pos=[0, 0, stub])
    tip = distal.add_body(name=f"{finger}_fingertip", pos=[0, 0, stub])
    pad = pad_geometry(tip_length, radius)
    tip.add_geom(name=f"{finger}_pad", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=list(pad[1]),
                 pos=list(pad[0]), density=p["link_density"], rgba=_SKIN_RGBA, **skin)
    nail_skin = {**skin, "solref": [0.002, 1.0], "friction": [p["nail_friction"], 0.001, 0.0001]}
    t = p["nail_thickness"]
    tip.add_geom(name=f"{finger}_nail", type=mujoco.mjtGeom.mjGEOM_BOX,
                 size=[t / 2, radius * p["nail_width_fraction"], tip_length * p["nail_length_fraction"] / 2],
                 pos=[-pad[1][0] - t / 2 + 0.0005, 0, tip_length * (1 - p["nail_length_fraction"] / 2)],
                 density=p["link_density"], rgba=_NAIL_RGBA, **nail_skin)
    tip.add_site(name=f"{finger}_pad_centre", pos=[pad[1][0], 0, pad[0][2]], size=[0.001], rgba=[0, 0, 0, 0])
    spec.add_sensor(name=f"{finger}_ft_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"{finger}_ft")
    spec.add_sensor(name=f"{finger}_ft_torque", type=mujoco.mjtSensor.mjSENS_TORQUE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"{finger}_ft")
    return f"{finger}_fingertip"


def pad_geometry(length: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(centre, semi-axes) of a fingertip's pad ellipsoid in the fingertip frame."""
    semi = np.array([radius, radius, length / 2])
    return np.array([0.0, 0.0, length / 2]), semi


def _add_actuators(spec: mujoco.MjSpec, p: TwendyParameters) -> None:
    """One PD position servo per motor, ``Kp (q_des - q) - Kd qdot`` clamped to the torque limit."""
    kp, kd, limit = p["motor_kp"], p["motor_kd"], p["motor_torque_limit"]
    for name in MOTOR_NAMES:
        act = spec.add_actuator(name=f"{name}_act", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-limit, limit]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = list(p.limits(name))
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.gainprm[0] = kp
        act.biasprm[:3] = [0.0, -kp, -kd]


# -- skin ----------------------------------------------------------------------------------------
def skin_cells(layout_cells: np.ndarray, patches: Sequence[Mapping[str, Any]]) -> list[tuple[int, int, int]]:
    """(patch index, row, col within the patch) of every layout cell, in the layout's order."""
    out = []
    for r, c in layout_cells:
        for k, patch in enumerate(patches):
            r0, c0 = patch["atlas_origin"]
            if r0 <= r < r0 + patch["rows"] and c0 <= c < c0 + patch["cols"]:
                out.append((k, int(r - r0), int(c - c0)))
                break
        else:
            raise ConfigurationError(f"skin layout cell {(r, c)} lies in no patch of the layout file")
    return out


def _frame_quat(normal: np.ndarray, along: np.ndarray) -> list[float]:
    """Quaternion of a frame with z = normal and y = along (made square)."""
    z = normal / np.linalg.norm(normal)
    y = along - z * (along @ z)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.stack([x, y, z], axis=1).ravel())
    return quat.tolist()


def cell_pose(patch: Mapping[str, Any], row: int, col: int, p: TwendyParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(position, outward normal, cell half-size (across, along)) of a skin cell in its body frame."""
    a0, a1 = patch["along"]
    t0, t1 = patch["around"]
    u = a1 - (row + 0.5) * (a1 - a0) / patch["rows"]  # row 0 at the distal end
    v = t0 + (col + 0.5) * (t1 - t0) / patch["cols"]
    link = patch["link"]
    finger = link.split("_")[0]
    kind = patch["surface"]
    if kind == "palm":
        hx, hy, hz = p["palm_thickness"] / 2, p["palm_width"] / 2, p["palm_length"]
        pos = np.array([hx, -v / 0.5 * hy, u * hz])  # columns across the palm, from the index side
        return pos, np.array([1.0, 0, 0]), np.array([hy / patch["cols"], hz * (a1 - a0) / patch["rows"] / 2])
    if kind == "pad":
        radius = p.link_radius(finger, "distal")
        centre, semi = pad_geometry(p.fingertip_length(finger), radius)
        w = np.clip(2 * u - 1, -0.95, 0.95)  # along the ellipsoid's axis, -1 base .. 1 tip
        ring = np.sqrt(1 - w * w)
        pos = centre + semi * np.array([ring * np.cos(v), ring * np.sin(v), w])
        normal = (pos - centre) / semi**2
        size = np.array([radius * (t1 - t0) / patch["cols"] / 2, semi[2] * (a1 - a0) / patch["rows"]])
        return pos, normal / np.linalg.norm(normal), size
    part = link.split("_", 1)[1]
    radius, length = p.link_radius(finger, part), p.link_length(finger, part)
    pos = np.array([radius * np.cos(v), radius * np.sin(v), u * length])
    size = np.array([radius * (t1 - t0) / patch["cols"] / 2, length * (a1 - a0) / patch["rows"] / 2])
    return pos, np.array([np.cos(v), np.sin(v), 0.0]), size


def _add_skin_sensors(spec: mujoco.MjSpec, patches: Sequence[Mapping[str, Any]], p: TwendyParameters) -> tuple[str, ...]:
    cells = skin_cells(np.array(_atlas_cells(patches)), patches)
    names = []
    for n, (k, row, col) in enumerate(cells):
        patch = patches[k]
        pos, normal, size = cell_pose(patch, row, col, p)
        body = spec.body(patch["link"])
        name = f"skin{n:03d}"
        body.add_site(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=pos.tolist(),
                      quat=_frame_quat(normal, np.array([0.0, 0.0, 1.0])),
                      size=[float(size[0]), float(size[1]), SENSOR_DEPTH], group=4, rgba=[0.2, 0.5, 1.0, 0.3])
        spec.add_sensor(name=name, type=mujoco.mjtSensor.mjSENS_TOUCH, objtype=mujoco.mjtObj.mjOBJ_SITE,
                        objname=name)
        names.append(name)
    return tuple(names)


def _atlas_cells(patches: Sequence[Mapping[str, Any]]) -> list[tuple[int, int]]:
    """Every patch cell in the atlas, row by row (the layout's taxel order)."""
    cells = set()
    for patch in patches:
        r0, c0 = patch["atlas_origin"]
        missing = {tuple(m) for m in patch.get("missing", ())}
        cells |= {(r0 + i, c0 + j) for i in range(patch["rows"]) for j in range(patch["cols"])
                  if (i, j) not in missing}
    return sorted(cells)



def skin_patches() -> list[dict[str, Any]]:
    """The skin layout's patches (which link each block of cells covers, and where)."""
    text = resources.files("handsdk.layouts").joinpath(f"{SKIN_LAYOUT}.json").read_text()
    patches: list[dict[str, Any]] = json.loads(text)["patches"]
    return patches


class TwendyFingertip(BuiltInFingertip):
    """A TWENDY-ONE fingertip as :func:`build_twendy_hand` builds it: an ellipsoid pad and a nail
    on the fingertip body, behind a 6-axis F/T sensor (names under the finger's prefix)."""

    contact_geoms = ("pad", "nail")
    force_torque = ("ft_force", "ft_torque")
    pad_centre = "pad_centre"

    def __init__(self, centre: np.ndarray, semi_axes: np.ndarray) -> None:
        self.centre, self.semi_axes = centre, semi_axes

    def pad_coordinates(self, point: np.ndarray) -> tuple[float, float]:
        return (float(point[2] - self.centre[2]),
                float(np.arctan2(point[1] / self.semi_axes[1], point[0] / self.semi_axes[0])))


@HANDS.register("twendy_one")
class TwendyOneHand(HandEntity):
    """The TWENDY-ONE (left hand, seeds 000 and 004) upright at :data:`PALM_POS`: 13 motors
    reported and commanded, 16 joints through the coupling and six series springs, its own
    fingertips and the 241-sensor skin ``"skin"``."""

    root = "palm"
    joints = MOTOR_NAMES
    actuators = tuple(f"{m}_act" for m in MOTOR_NAMES)
    fingers = t1.FINGERS
    tip_mounts = MappingProxyType({})  # the fingertips are the hand's own
    pinch = ("index", "thumb")
    home = frozen_array(t1.HOME)
    spring_joints = tuple(f"{j}_spring" for j in SPRING_JOINTS)
    parameter_names = frozenset(t1.FACTS)
    object_start = OBJECT_START
    drop_height = DROP_HEIGHT

    def __init__(self, config: SimConfig) -> None:
        if config.hand_drive != "pd":
            raise ConfigurationError("the TWENDY-ONE model has position servos only: sim.hand_drive must be 'pd'")
        self.params = t1.twendy_parameters(config.hand_parameters)
        self.model_name = t1.twendy_one_spec(self.params).name
        self.transmission = t1.twendy_transmission(self.params)
        self.followers = MappingProxyType({f"{f}_dip_drive": (f"{f}_pip", self.params["dip_pip_ratio"])
                                           for f in COUPLED_FINGERS})
        self.built_in_tips = MappingProxyType({
            f: TwendyFingertip(*pad_geometry(self.params.fingertip_length(f), self.params.link_radius(f, "distal")))
            for f in self.fingers})
        skin = TouchSkin(tuple(f"skin{n:03d}" for n in range(t1.N_SKIN_SENSORS)), load_layout(SKIN_LAYOUT),
                         self.params["skin_counts_per_newton"], self.params["skin_noise_counts"], t1.SKIN_BITS)
        self.skins = MappingProxyType({"skin": skin})

    def build(self, spec: mujoco.MjSpec) -> None:
        build_twendy_hand(spec, spec.worldbody, PALM_POS, (1.0, 0.0, 0.0, 0.0), self.params, skin_patches())

    def device_spec(self, max_step: float) -> HandSpec:
        return dataclasses.replace(t1.twendy_one_spec(self.params), max_step=max_step)
