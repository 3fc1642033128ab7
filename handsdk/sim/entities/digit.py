"""The Digit fingertip module (``"digit"``): a soft gel on a hard housing, a camera inside.

Seed 003 puts a Digit on the Allegro thumb. The module is the tip of the finger: the gel's
outer surface faces palmar (+x of the tip-mount frame), its 30 mm along the finger, and the
camera sits :attr:`DigitOptics.camera_to_gel` behind it, looking out through it. Gel, housing
and camera follow TACTO's published Digit (:class:`~handsdk.sim.digit_render.DigitOptics`); the
housing's outer size and the mass are ours (not in the sources of ``reference/tactile.md``).

The gel and the housing are in :data:`~handsdk.sim.digit_render.HIDDEN_GROUP`, so the camera
sees through them: what it sees nearer than the gel's surface is what the physics lets
penetrate the gel, and the rendered image (:mod:`handsdk.sim.digit_render`) shows exactly
the contact the physics has. MuJoCo's default rendering does not draw that group either; it
draws a non-colliding copy of gel and housing in :data:`~handsdk.sim.digit_render.VISUAL_GROUP`,
which the tactile camera does not draw.

Frames: the site :attr:`DigitFingertip.gel_frame` sits at the centre of the gel's outer
surface with x along the image columns, y along the image rows (towards the finger's base)
and z out of the gel, the frame in which perception reports (x, y, theta).

Select it with ``SimConfig(fingertips={"thumb": "digit", "index": "uskin"})``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from handsdk.sim.digit_render import HIDDEN_GROUP, VISUAL_GROUP, DigitOptics
from handsdk.sim.entities.base import FingertipModule, new_spec
from handsdk.sim.entities.registry import FINGERTIPS

if TYPE_CHECKING:
    from handsdk.sim.config import SimConfig

GEL_SURFACE_X = 0.012  # m, tip-mount frame: the gel's outer surface, palmar
GEL_CENTRE_Z = 0.018  # m along the finger
HOUSING_HALF = (0.0125, 0.0180)  # m, across and along the finger (ours)
HOUSING_BACK_X = -0.012  # m, the housing's dorsal face (ours)
DIGIT_MASS = 0.020  # kg (ours)

# Gel frame in the tip-mount frame (columns of the rotation): x = -y_tip, y = -z_tip, z = +x_tip.
GEL_AXES = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
# The camera looks along its own -z, image up its +y: x_cam = x_gel, y_cam = -y_gel, z_cam = -z_gel.
CAMERA_IN_GEL = np.diag([1.0, -1.0, -1.0])

# The gel: stiffer than the uSkin's skin (a Digit's elastomer gives a fraction of a mm under a
# firm grasp); MuJoCo's contact is mass-normalised, 2 ms is the shortest the 1 ms step allows.
GEL_SOLREF = (0.002, 1.0)
GEL_SOLIMP = (0.6, 0.7, 0.002, 0.5, 2.0)
GEL_FRICTION = (1.0, 0.005, 0.0001)


def _quat(rotation: np.ndarray) -> list[float]:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation.ravel())
    return quat.tolist()


def add_digit(body: mujoco.MjsBody, optics: DigitOptics, surface: np.ndarray, axes: np.ndarray,
              mass: float = DIGIT_MASS) -> None:
    """Add the gel, housing, camera and gel-frame site to ``body``: the gel's outer surface
    centred at ``surface`` (m, body frame) with the gel frame's axes the columns of ``axes``."""
    width, height = optics.gel_size
    t = optics.gel_thickness
    z = axes[:, 2]
    gel_quat = _quat(axes)
    body.add_geom(name="gel", type=mujoco.mjtGeom.mjGEOM_BOX, size=[width / 2, height / 2, t / 2],
                  pos=list(surface - z * t / 2), quat=gel_quat, group=HIDDEN_GROUP, mass=0.1 * mass,
                  condim=4, friction=list(GEL_FRICTION), solref=list(GEL_SOLREF),
                  solimp=list(GEL_SOLIMP), priority=1, rgba=[0.75, 0.75, 0.8, 1.0])
    back = optics.camera_to_gel + 0.002
    depth = back - t
    housing = [HOUSING_HALF[0], HOUSING_HALF[1], depth / 2]
    centre = surface - z * (t + depth / 2)
    body.add_geom(name="housing", type=mujoco.mjtGeom.mjGEOM_BOX, size=housing, pos=list(centre),
                  quat=gel_quat, group=HIDDEN_GROUP, mass=0.9 * mass, priority=1,
                  friction=[0.3, 0.005, 0.0001], rgba=[0.15, 0.15, 0.15, 1.0])
    # What default renders show: the housing and the gel, drawn but never colliding.
    for name, size, pos, rgba in (("housing_visual", housing, centre, [0.15, 0.15, 0.15, 1.0]),
                                  ("gel_visual", [width / 2, height / 2, t / 2], surface - z * t / 2,
                                   [0.75, 0.75, 0.8, 1.0])):
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=size, pos=list(pos), quat=gel_quat,
                      contype=0, conaffinity=0, mass=0.0, density=0.0, group=VISUAL_GROUP, rgba=rgba)
    body.add_camera(name="digit_camera", pos=list(surface - z * optics.camera_to_gel),
                    quat=_quat(axes @ CAMERA_IN_GEL), fovy=optics.fovy)
    body.add_site(name="gel_frame", pos=list(surface), quat=gel_quat, size=[0.001], rgba=[0, 0, 0, 0])


@FINGERTIPS.register("digit")
class DigitFingertip(FingertipModule):
    """A Digit as the fingertip (seed 003's thumb)."""

    contact_geoms = ("gel", "housing")
    pad_centre = "gel_frame"
    camera = "digit_camera"
    gel_frame = "gel_frame"

    def __init__(self, config: SimConfig | None = None, optics: DigitOptics | None = None) -> None:
        self.optics = optics or DigitOptics()

    def build(self) -> mujoco.MjSpec:
        spec = new_spec()
        tip = spec.worldbody.add_body(name=self.body)
        add_digit(tip, self.optics, np.array([GEL_SURFACE_X, 0.0, GEL_CENTRE_Z]), GEL_AXES)
        return spec

    def pad_coordinates(self, point: np.ndarray) -> tuple[float, float]:
        """(along the finger from the gel centre, m; 0: the gel has no angle around the finger)."""
        return float(point[2] - GEL_CENTRE_Z), 0.0
