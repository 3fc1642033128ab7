"""A 6-axis F/T sensor inside each fingertip (seed 001 Fig. 2: mounted inside the fingertip).

MuJoCo's ``force``/``torque`` sensors on a site report the interaction between the site's body
(the fingertip) and its parent (the distal link), in the site frame: exactly what a load cell
between the two measures, the fingertip's own weight included.
"""

from __future__ import annotations

import mujoco


def add_ft_sensor(spec: mujoco.MjSpec, site: str, name: str) -> tuple[str, str]:
    """Add force and torque sensors on ``site``; returns their names."""
    force, torque = f"{name}_force", f"{name}_torque"
    spec.add_sensor(name=force, type=mujoco.mjtSensor.mjSENS_FORCE, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname=site)
    spec.add_sensor(name=torque, type=mujoco.mjtSensor.mjSENS_TORQUE, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname=site)
    return force, torque
