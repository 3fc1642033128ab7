"""A rig's observations as a Gymnasium ``Dict`` space, built from its devices' specs.

Every entry is a device's sample, in SI units and float64 as the interfaces give it::

    joint_positions   (n_joints,)      rad, the hand's encoders (HandState.positions)
    joint_velocities  (n_joints,)      rad/s
    taxel_forces      {array: (n_taxels, 3)}  N per taxel (x, y shear, z normal), per tactile array
    force_torque      {sensor: (6,)}   force N and torque N*m in the sensor frame, per F/T sensor

The bounds are infinite: a reading is whatever the sensor reports (saturation is the sensor's
business, not the space's).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from handsdk.interfaces import Observation
from handsdk.rig import Rig


def _unbounded(shape: tuple[int, ...]) -> spaces.Box:
    return spaces.Box(-np.inf, np.inf, shape, dtype=np.float64)


def observation_space(rig: Rig) -> spaces.Dict:
    """The space of :func:`observation_of` for ``rig``'s hand, tactile arrays and F/T sensors."""
    n = rig.hand.spec.n_joints
    return spaces.Dict({
        "joint_positions": _unbounded((n,)),
        "joint_velocities": _unbounded((n,)),
        "taxel_forces": spaces.Dict({name: _unbounded((array.layout.n_taxels, 3))
                                     for name, array in rig.tactile.items()}),
        "force_torque": spaces.Dict({name: _unbounded((6,)) for name in rig.force_torque}),
    })


def observation_of(obs: Observation) -> dict[str, Any]:
    """One rig observation as an element of :func:`observation_space` (the samples' read-only
    arrays, shared, not copied)."""
    return {
        "joint_positions": obs.hand.positions,
        "joint_velocities": obs.hand.velocities,
        "taxel_forces": {name: frame.forces for name, frame in obs.tactile.items()},
        "force_torque": {name: wrench.vector for name, wrench in obs.wrenches.items()},
    }
