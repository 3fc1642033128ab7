"""Our anthropomorphic uSkin fingertip: a soft curved pad that ends in a hard, slippery nail.

Why not the published capsule: a light sphere pinched between two high-friction capsules
re-centres itself from far off-centre and survives any finger motion, so interpolation control
would never fail and a learned controller would have nothing to learn (DESIGN.md, "Beware a world
that is too forgiving"). The real fingertip (seed 001 Fig. 2, seed 002 Fig. 2) is a curved pad on
the palmar side, covered by soft skin, ending in an edge and a nail. We model:

* the pad: an ellipsoid on the palmar (+x) side, soft (skin compliance through ``solref``/
  ``solimp``), high friction; its semi-axes follow the Allegro tip's 12 mm radius across and a
  longer pad along the finger;
* the nail: a thin hard box on the dorsal (-x) side with low friction: an object rolled past the
  pad's edge meets it and slides off;
* the taxels: MuJoCo's ``touch_grid`` sensor plugin, on a site inside the fingertip looking out
  through the pad, bins every contact force on the fingertip by direction into the layout's
  grid (rows along the finger, row 0 at the tip end; columns around it), three channels each:
  normal, and shear across and along the grid. It runs inside ``mj_step``, in C; the tactile
  model (:mod:`handsdk.sim.tactile_model`) adds the skin's crosstalk and the chip's effects.

Frame: the fingertip body's origin is the F/T sensor's mount on the distal link; z runs along
the finger, +x is palmar. :class:`USkinFingertip` is the fingertip module ``"uskin"``
(:mod:`handsdk.sim.entities.base`): pad, nail, taxels and the F/T sensor inside
(:mod:`handsdk.sim.entities.ft_sensor`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from handsdk.interfaces.layout import TactileLayout
from handsdk.layouts import load_layout
from handsdk.sim.entities.base import FingertipModule, new_spec
from handsdk.sim.entities.ft_sensor import add_ft_sensor
from handsdk.sim.entities.registry import FINGERTIPS

if TYPE_CHECKING:
    from handsdk.sim.config import SimConfig

# Pad ellipsoid semi-axes (m): palmar depth, width (the Allegro tip's 12 mm radius, ref §3), and
# length along the finger. The long axis makes the pad flatter along the finger than across it,
# as the uSkin-covered fingertip is (seed 001 Fig. 2): a grasp holds wherever the stage puts the
# object along the pad, and the sideways roll of the twist is what runs out of pad.
PAD_SEMI_AXES = np.array([0.011, 0.012, 0.022])
PAD_CENTRE = np.array([0.0, 0.0, 0.012])  # m, in the fingertip frame
NAIL_HALF = (0.0015, 0.010, 0.014)
NAIL_POS = (-0.0085, 0.0, 0.014)
FINGERTIP_MASS = 0.0168  # kg, URDF tip link (ref §3 "Mass")

# Skin: soft, damped, grippy. MuJoCo's contact spring is mass-normalised, so for a foam object of
# a few grams the time constant must be short to give skin-like stiffness: 2 ms (the shortest the
# 1 ms step allows) gives about 1 kN/m on a 4 g object, i.e. ~1 mm of give per newton.
# Nail: hard, slippery.
SKIN_SOLREF = (0.002, 1.0)
SKIN_SOLIMP = (0.85, 0.95, 0.003, 0.5, 2.0)
SKIN_FRICTION = (1.2, 0.005, 0.0001)
NAIL_FRICTION = (0.15, 0.001, 0.0001)


def pad_point(z: float, phi: float) -> tuple[np.ndarray, np.ndarray]:
    """The pad surface point at height ``z`` (m, fingertip frame) and angle ``phi`` (rad, 0 =
    palmar, positive towards +y), and its outward unit normal."""
    a, b, c = PAD_SEMI_AXES
    u = np.clip((z - PAD_CENTRE[2]) / c, -0.999, 0.999)
    scale = np.sqrt(1.0 - u * u)
    p = np.array([a * scale * np.cos(phi), b * scale * np.sin(phi), z])
    n = (p - PAD_CENTRE) / PAD_SEMI_AXES**2
    return p, n / np.linalg.norm(n)


# The taxel sensor's site: behind the pad centre, looking out through the pad (its -z palmar),
# its x around the finger (+y, the grid's columns) and its y towards the finger's base (the
# grid's rows, row 0 at the tip end). Rotation fingertip <- site, columns = site axes.
TAXEL_SITE_POS = (-0.006, 0.0, float(PAD_CENTRE[2]))
TAXEL_SITE_DEPTH = PAD_SEMI_AXES[0] - TAXEL_SITE_POS[0]  # m from the site to the pad surface
_SITE_AXES = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # rows: tip x, y, z


def _matrix_to_quat(r: np.ndarray) -> list[float]:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, r.ravel())
    return quat.tolist()


def taxel_fov(layout: TactileLayout) -> tuple[float, float]:
    """(horizontal, vertical) field of view in degrees that spans the layout's grid on the pad."""
    rows, cols = layout.grid_shape
    half_v = np.degrees(np.arctan(rows / 2 * layout.pitch[0] / TAXEL_SITE_DEPTH))
    half_h = np.degrees(np.arctan(cols / 2 * layout.pitch[1] / TAXEL_SITE_DEPTH))
    return 2 * half_h, 2 * half_v


def add_taxel_sensor(spec: mujoco.MjSpec, body: mujoco.MjsBody, layout: TactileLayout) -> str:
    """Add the fingertip's ``touch_grid`` sensor shaped like ``layout``; returns its name."""
    site = "taxels"
    body.add_site(name=site, pos=list(TAXEL_SITE_POS), quat=_matrix_to_quat(_SITE_AXES),
                  size=[0.001], rgba=[0, 0, 0, 0])
    rows, cols = layout.grid_shape
    h, v = taxel_fov(layout)
    plugin = spec.add_plugin(name="taxel_grid", plugin_name="mujoco.sensor.touch_grid", active=True)
    plugin.config = {"nchannel": "3", "size": f"{cols} {rows}", "fov": f"{h:.3f} {v:.3f}", "gamma": "0"}
    sensor = spec.add_sensor(name=site, type=mujoco.mjtSensor.mjSENS_PLUGIN,
                             objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
    sensor.plugin = plugin
    return site


def build_skin(body: mujoco.MjsBody) -> None:
    """Add the pad, nail, F/T site and pad-centre site to a (jointless) fingertip body."""
    body.add_geom(
        name="pad", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=list(PAD_SEMI_AXES),
        pos=list(PAD_CENTRE), mass=FINGERTIP_MASS * 0.8, condim=4, friction=list(SKIN_FRICTION),
        solref=list(SKIN_SOLREF), solimp=list(SKIN_SOLIMP), rgba=[0.85, 0.8, 0.7, 1.0], priority=1,
    )
    body.add_geom(
        name="nail", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(NAIL_HALF),
        pos=list(NAIL_POS), mass=FINGERTIP_MASS * 0.2, condim=3, friction=list(NAIL_FRICTION),
        rgba=[0.95, 0.95, 0.95, 1.0], priority=1,
    )
    body.add_site(name="ft", pos=[0.0, 0.0, 0.0], size=[0.003], rgba=[0.2, 0.6, 1.0, 0.5])
    body.add_site(name="pad_centre", pos=list(pad_point(PAD_CENTRE[2], 0.0)[0]),
                  size=[0.001], rgba=[1, 0, 0, 0])


@FINGERTIPS.register("uskin")
class USkinFingertip(FingertipModule):
    """The seeds' fingertip: the skin above, taxels shaped like ``SimConfig.tactile_layout``,
    a 6-axis F/T sensor between it and the distal link."""

    contact_geoms = ("pad", "nail")
    taxels = "taxels"
    force_torque = ("ft_force", "ft_torque")
    pad_centre = "pad_centre"

    def __init__(self, config: SimConfig) -> None:
        self.layout: TactileLayout = load_layout(config.tactile_layout)

    def build(self) -> mujoco.MjSpec:
        spec = new_spec()
        tip = spec.worldbody.add_body(name=self.body)
        build_skin(tip)
        add_taxel_sensor(spec, tip, self.layout)
        add_ft_sensor(spec, "ft", "ft")
        return spec

    def pad_coordinates(self, point: np.ndarray) -> tuple[float, float]:
        return (float(point[2] - PAD_CENTRE[2]),
                float(np.arctan2(point[1] / PAD_SEMI_AXES[1], point[0] / PAD_SEMI_AXES[0])))
