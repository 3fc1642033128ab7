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
* the taxels: points on the pad surface laid out by the tactile layout (rows along the finger,
  row 0 at the tip end; columns around it), each with a frame (x along the finger towards the
  tip, y around it, z the outward normal). They are data, not geoms: the tactile model
  (:mod:`handsdk.sim.tactile_model`) spreads contact forces onto them.

Frame: the fingertip body's origin is the F/T sensor's mount on the distal link; z runs along
the finger, +x is palmar.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from handsdk.interfaces.layout import TactileLayout

# Pad ellipsoid semi-axes (m): palmar depth, width (the Allegro tip's 12 mm radius, ref §3), length.
PAD_SEMI_AXES = np.array([0.011, 0.012, 0.017])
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


@dataclass(frozen=True)
class TaxelGeometry:
    """Taxel positions and frames in the fingertip frame.

    Attributes:
        positions: (n, 3) m.
        frames: (n, 3, 3); row 0 = taxel x (along the finger, towards the tip), row 1 = y
            (around), row 2 = z (outward normal).
    """

    positions: np.ndarray
    frames: np.ndarray


def pad_point(z: float, phi: float) -> tuple[np.ndarray, np.ndarray]:
    """The pad surface point at height ``z`` (m, fingertip frame) and angle ``phi`` (rad, 0 =
    palmar, positive towards +y), and its outward unit normal."""
    a, b, c = PAD_SEMI_AXES
    u = np.clip((z - PAD_CENTRE[2]) / c, -0.999, 0.999)
    scale = np.sqrt(1.0 - u * u)
    p = np.array([a * scale * np.cos(phi), b * scale * np.sin(phi), z])
    n = (p - PAD_CENTRE) / PAD_SEMI_AXES**2
    return p, n / np.linalg.norm(n)


def taxel_geometry(layout: TactileLayout) -> TaxelGeometry:
    """Place a layout's taxels on the pad: rows every ``pitch[0]`` along the finger (row 0 at the
    tip end), columns every ``pitch[1]`` of arc around it, both centred on the pad."""
    rows, cols = layout.grid_shape
    positions, frames = [], []
    for row, col in layout.cells:
        z = PAD_CENTRE[2] + ((rows - 1) / 2 - row) * layout.pitch[0]
        phi = (col - (cols - 1) / 2) * layout.pitch[1] / PAD_SEMI_AXES[1]
        p, n = pad_point(z, phi)
        along = np.array([0.0, 0.0, 1.0]) - n * n[2]
        along /= np.linalg.norm(along)
        around = np.cross(n, along)
        positions.append(p)
        frames.append(np.stack([along, around, n]))
    return TaxelGeometry(np.array(positions), np.array(frames))


def build_fingertip(body: mujoco.MjsBody, prefix: str) -> None:
    """Add the pad, nail and F/T site to an (already placed, jointless) fingertip body."""
    body.add_geom(
        name=f"{prefix}pad", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=list(PAD_SEMI_AXES),
        pos=list(PAD_CENTRE), mass=FINGERTIP_MASS * 0.8, condim=4, friction=list(SKIN_FRICTION),
        solref=list(SKIN_SOLREF), solimp=list(SKIN_SOLIMP), rgba=[0.85, 0.8, 0.7, 1.0], priority=1,
    )
    body.add_geom(
        name=f"{prefix}nail", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(NAIL_HALF),
        pos=list(NAIL_POS), mass=FINGERTIP_MASS * 0.2, condim=3, friction=list(NAIL_FRICTION),
        rgba=[0.95, 0.95, 0.95, 1.0], priority=1,
    )
    body.add_site(name=f"{prefix}ft", pos=[0.0, 0.0, 0.0], size=[0.003], rgba=[0.2, 0.6, 1.0, 0.5])
    body.add_site(name=f"{prefix}pad_centre", pos=list(pad_point(PAD_CENTRE[2], 0.0)[0]),
                  size=[0.001], rgba=[1, 0, 0, 0])
