"""Allegro Hand V4: joint order, limits, PD gains and torque limits, as published.

Every number cites ``shared/reference/allegro.md`` (which names the public repository and file).
The driver, the MuJoCo model and the emulator all take their numbers from here, so the simulated
hand runs the same control law with the same gains and limits as the real one.

Torque units: the hand takes a normalised PWM duty (1.0 = 1200 counts, full scale at 12 V, §1.5);
it has no torque sensing. To drive a physics model we need N*m, so ``DUTY_TO_NEWTON_METRE`` converts
full duty to about 0.7 N*m, the maximum joint torque quoted in ROS4 ``allegro_node_velsat.cpp``
(§2.2 Limits). It is a parameter of the sim, not a fact of the protocol.
"""

from __future__ import annotations

import numpy as np

from handsdk.interfaces.specs import HandSpec, frozen_array

FINGERS = ("index", "middle", "ring", "thumb")  # CAN order, §1.3 "Finger order"
JOINT_NAMES = tuple(f"{finger}_{j}" for finger in FINGERS for j in range(4))

# §2.3 joint limits, rad (ROS4 / ROS2 URDF and MuJoCo Menagerie agree).
_FINGER_LOWER = [-0.47, -0.196, -0.174, -0.227]
_FINGER_UPPER = [0.47, 1.61, 1.709, 1.618]
_THUMB_LOWER = [0.263, -0.105, -0.189, -0.162]
_THUMB_UPPER = [1.396, 1.163, 1.644, 1.719]
LOWER = np.array(_FINGER_LOWER * 3 + _THUMB_LOWER)
UPPER = np.array(_FINGER_UPPER * 3 + _THUMB_UPPER)

PWM_FULL_SCALE = 1200.0  # §1.5: pwm = duty * 1200 on V4 (12 V)
# §1.5 per-joint PWM clamp (ROS4 AllegroHandDrv.cpp PWM_LIMIT_*; ROS2 v4_spec.hpp).
PWM_LIMIT = np.array([375, 675, 450, 285] * 3 + [525, 405, 270, 270], dtype=float)
DUTY_LIMIT = PWM_LIMIT / PWM_FULL_SCALE

# §2.2 PD gains, ROS4 gains_pd.yaml (the file the launch file loads), PWM counts per rad and
# PWM counts * s per rad: Kp 4000 everywhere; Kd 150, 200, 150, 150 fingers, 300, 200, 200, 150 thumb.
KP_PWM = np.full(16, 4000.0)
KD_PWM = np.array([150, 200, 150, 150] * 3 + [300, 200, 200, 150], dtype=float)

DUTY_TO_NEWTON_METRE = 0.7  # see module docstring

CONTROL_PERIOD = 0.003  # §2.1: the hand streams positions every 3 ms (333 Hz)
ENCODER_RAD_PER_COUNT = (333.3 / 65536.0) * np.pi / 180.0  # §1.5

# Home posture, ROS4 initial_position.yaml (§2.2), degrees -> rad.
HOME = np.deg2rad([0, -10, 45, 45, 0, -10, 45, 45, 5, -5, 50, 45, 60, 25, 15, 45])

INDEX = tuple(range(0, 4))
THUMB = tuple(range(12, 16))
# Index j1 and thumb j2: the joints that close the index-thumb pinch (a pre-grasp opens them, a
# firmer start or a grip reflex flexes them further).
CLOSING_JOINTS = (INDEX[1], THUMB[2])


def allegro_spec(max_step: float = 0.05, active_joints: tuple[int, ...] = INDEX + THUMB) -> HandSpec:
    """The :class:`HandSpec` of a right Allegro V4.

    Args:
        max_step: rad, largest target change per control cycle the safety layer allows
            (0.05 rad per 10 ms = 5 rad/s, below the 7 rad/s URDF velocity limit, §2.2).
        active_joints: the joints tasks move; the seeds use index and thumb (seed 001 §III-A).
    """
    return HandSpec(
        name="allegro_v4_right",
        joint_names=JOINT_NAMES,
        lower=frozen_array(LOWER),
        upper=frozen_array(UPPER),
        torque_limits=frozen_array(DUTY_LIMIT * DUTY_TO_NEWTON_METRE),
        max_step=max_step,
        active_joints=active_joints,
    )
