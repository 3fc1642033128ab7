"""The Allegro right hand's own MuJoCo model, written from the published kinematics: the hand's
facts as an MJCF tree that the simulated world attaches (:mod:`handsdk.sim.entities.allegro_hand`)
and that gravity compensation on the real hand evaluates (:mod:`handsdk.drivers.allegro_can.gravity`).

Link offsets, joint axes and limits are those of ``shared/reference/allegro.md`` §3 (MuJoCo
Menagerie ``wonik_allegro/right_hand.xml``, derived from the SimLab URDF) and §2.3; link masses are
the URDF's (§3 "Mass"). Collision geometry is the published boxes; the fingertips are attached at
each finger's ``<finger>_tip_mount`` site (the simulated ones: :mod:`handsdk.sim.entities.fingertip`).

Joints are driven by torque: in ``pd`` mode one general actuator per joint computes
``Kp*(q_des - q) - Kd*qdot`` with the published gains and clamps it to the published per-joint
torque limit (:mod:`handsdk.hands.allegro`); in ``torque`` mode the actuator passes a torque
through (the CAN emulator then runs the driver's own PD on the bus side).

Imports mujoco and the hand's published numbers only: it runs on a robot PC without the
simulation or torch.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

from handsdk.hands import allegro

# (name, body pos, body quat) of each finger's base in the palm frame, §3 "Finger bases".
FINGER_BASES = {
    "index": ((0.0, 0.0435, -0.001542), (0.999048, -0.0436194, 0.0, 0.0)),
    "middle": ((0.0, 0.0, 0.0007), (1.0, 0.0, 0.0, 0.0)),
    "ring": ((0.0, -0.0435, -0.001542), (0.999048, 0.0436194, 0.0, 0.0)),
}
THUMB_BASE = ((-0.0182, 0.019333, -0.045987), (0.477714, -0.521334, -0.521334, -0.477714))
PALM_QUAT = (1.0, 0.0, 0.0, 0.0)  # upright: fingers up (+z), palm facing +x (the seeds set-up)

LINK_HALF = (0.0098, 0.01375)  # §3 collision boxes: half-sizes across the link, m
# Finger chain, §3: (child offset along z, joint axis, box half-length, link mass from the URDF).
FINGER_CHAIN = (
    ((0.0, 0.0, 0.0), (0, 0, 1), 0.0082, 0.0119),      # j0 base (abduction)
    ((0.0, 0.0, 0.0164), (0, 1, 0), 0.027, 0.065),     # j1 proximal
    ((0.0, 0.0, 0.054), (0, 1, 0), 0.0192, 0.0355),    # j2 medial
    ((0.0, 0.0, 0.0384), (0, 1, 0), 0.008, 0.0096),    # j3 distal
)
FINGER_TIP = 0.0267  # §3: tip at z 0.0267 from the distal joint
THUMB_CHAIN = (
    ((0.0, 0.0, 0.0), (-1, 0, 0), 0.02275, 0.0176),
    ((-0.027, 0.005, 0.0399), (0, 0, 1), 0.00885, 0.0119),
    ((0.0, 0.0, 0.0177), (0, 1, 0), 0.0257, 0.038),
    ((0.0, 0.0, 0.0514), (0, 1, 0), 0.0157, 0.0388),
)
THUMB_TIP = 0.0423
PALM_MASS = 0.4154

# Reflected motor inertia, kg*m^2. Not published; chosen so the published PD gains give a
# damping ratio near 0.6 on the joints (a real geared motor has one of this order).
ARMATURE = 0.002
JOINT_DAMPING = 0.01  # N*m*s/rad, gearbox friction; small next to the PD's Kd


@dataclass(frozen=True)
class HandNames:
    """Names in the compiled model, in CAN joint order."""

    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    tip_mounts: dict[str, str]


Triple = tuple[float, float, float]


def _link(body: mujoco.MjsBody, name: str, half_z: float, mass: float,
          box_pos: Triple | None = None, box_half: Triple | None = None) -> None:
    half = box_half if box_half is not None else (*LINK_HALF, half_z)
    body.add_geom(
        name=f"{name}_geom",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(half),
        pos=list(box_pos if box_pos is not None else (0.0, 0.0, half_z)),
        mass=mass,
        rgba=[0.3, 0.3, 0.33, 1.0],
    )


def build_hand(spec: mujoco.MjSpec, parent: mujoco.MjsBody, pos: Triple,
               quat: tuple[float, float, float, float], drive: str,
               fingers: tuple[str, ...] = allegro.FINGERS) -> HandNames:
    """Add the hand under ``parent``; returns the names of its joints, actuators and tip mounts."""
    palm = parent.add_body(name="palm", pos=list(pos), quat=list(quat))
    palm.add_geom(name="palm_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.0204, 0.0565, 0.0475],
                  pos=[-0.0093, 0.0, -0.0475], mass=PALM_MASS, rgba=[0.3, 0.3, 0.33, 1.0])
    joints: list[str] = []
    mounts: dict[str, str] = {}
    for finger in allegro.FINGERS:
        base_pos, base_quat = THUMB_BASE if finger == "thumb" else FINGER_BASES[finger]
        chain = THUMB_CHAIN if finger == "thumb" else FINGER_CHAIN
        body = palm.add_body(name=f"{finger}_base", pos=list(base_pos), quat=list(base_quat))
        for j, (offset, axis, half_z, mass) in enumerate(chain):
            if j > 0:
                body = body.add_body(name=f"{finger}_link{j}", pos=list(offset))
            index = allegro.JOINT_NAMES.index(f"{finger}_{j}")
            jname = allegro.JOINT_NAMES[index]
            body.add_joint(name=jname, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis),
                           range=[allegro.LOWER[index], allegro.UPPER[index]],
                           armature=ARMATURE, damping=JOINT_DAMPING)
            joints.append(jname)
            if finger == "thumb" and j == 0:
                _link(body, f"{finger}_link{j}", half_z, mass, box_pos=(-0.0179, 0.009, 0.0145),
                      box_half=(0.0179, 0.017, 0.02275))
            else:
                _link(body, f"{finger}_link{j}", half_z, mass)
        # The F/T sensor and fingertip sit where the published distal box ends.
        mount = f"{finger}_tip_mount"
        body.add_site(name=mount, pos=[0.0, 0.0, 2 * chain[-1][2]])
        body.add_site(name=f"{finger}_tip", pos=[0.0, 0.0, THUMB_TIP if finger == "thumb" else FINGER_TIP],
                      size=[0.002], rgba=[1, 0, 0, 0.0])
        mounts[finger] = mount
    _add_actuators(spec, drive)
    # §3: contacts between the palm and the finger bases / thumb proximal are excluded.
    for other in ("index_base", "middle_base", "ring_base", "thumb_base", "thumb_link1"):
        spec.add_exclude(bodyname1="palm", bodyname2=other)
    return HandNames(joints=tuple(joints), actuators=tuple(f"{j}_act" for j in joints), tip_mounts=mounts)


def _add_actuators(spec: mujoco.MjSpec, drive: str) -> None:
    kp = allegro.KP_PWM / allegro.PWM_FULL_SCALE * allegro.DUTY_TO_NEWTON_METRE  # N*m/rad
    kd = allegro.KD_PWM / allegro.PWM_FULL_SCALE * allegro.DUTY_TO_NEWTON_METRE  # N*m*s/rad
    limit = allegro.DUTY_LIMIT * allegro.DUTY_TO_NEWTON_METRE  # N*m
    for i, name in enumerate(allegro.JOINT_NAMES):
        act = spec.add_actuator(name=f"{name}_act", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-limit[i], limit[i]]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        if drive == "pd":
            # force = kp*ctrl - kp*q - kd*qdot: the PD law, ctrl = desired position (rad).
            act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
            act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
            act.gainprm[0] = kp[i]
            act.biasprm[:3] = [0.0, -kp[i], -kd[i]]
            act.ctrlrange = [allegro.LOWER[i], allegro.UPPER[i]]
        else:
            act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
            act.gainprm[0] = 1.0
            act.ctrlrange = [-limit[i], limit[i]]
