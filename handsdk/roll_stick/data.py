"""Data collection (seed 003 Sec. 4.1): random actions of the filtered set, transition by transition.

From a grasp, actions are drawn uniformly from the filtered postures and applied one after
another while the grasp holds; when it fails (the object fell, or the strength dropped below the
grasp threshold) the hand goes to a random posture and the object is put back between the
fingertips at a random place and angle, as the seed's operator did by hand. Each transition
records the tactile state ``(s, x, y, theta)`` and the hand state (joint angles and torques of the
index and thumb) before and after, the action, and whether the grasp held (:func:`held`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.roll_stick.scene import Reading, RollScene

FloatArray = npt.NDArray[np.float64]

# The simulated gel's strength scale is not a real Digit's: with nothing touching s is ~0.46,
# a held stick gives 1.2-2.0 (the seed's real Digit: a grasp from 1.8 on). The grasp threshold
# in simulation sits at the same place between the two: no contact and a firm hold.
SIM_GRASP_STRENGTH = 1.0
PUT_BACK_Y = 0.006  # m, the put-back grasp point within +-this along the gel
PUT_BACK_ANGLE = 0.3  # rad, and its axis within +-this
PUT_BACK_TRIES = 50


def held(reading: Reading, threshold: float = SIM_GRASP_STRENGTH) -> bool:
    """The grasp holds: the object between the tips, strong enough, a contact region found."""
    return not reading.fallen and reading.contact.in_contact and reading.contact.strength >= threshold


@dataclass(frozen=True)
class Transitions:
    """N transitions as arrays (tactile: s, x mm, y mm, theta rad; hand: rad and N*m)."""

    tactile: FloatArray  # (N, 4) before
    angles: FloatArray  # (N, 8)
    torques: FloatArray  # (N, 8)
    action: FloatArray  # (N, 7)
    next_tactile: FloatArray  # (N, 4)
    next_angles: FloatArray  # (N, 8)
    next_torques: FloatArray  # (N, 8)
    success: npt.NDArray[np.bool_]  # (N,) the grasp held after the action

    def __len__(self) -> int:
        return len(self.action)

    @property
    def failure_rate(self) -> float:
        return float(1.0 - self.success.mean()) if len(self) else 0.0

    def save(self, path: str | Path) -> None:
        np.savez_compressed(path, **{f.name: getattr(self, f.name) for f in fields(self)})

    @classmethod
    def load(cls, path: str | Path) -> Transitions:
        try:
            with np.load(path, allow_pickle=False) as f:
                return cls(**{field.name: np.asarray(f[field.name]) for field in fields(cls)})
        except (OSError, KeyError, ValueError) as error:
            raise ConfigurationError(f"{path}: not a roll-stick transitions file ({error})") from error

    def split(self, test_fraction: float, seed: int = 0) -> tuple[Transitions, Transitions]:
        """A random train/test split (the seed: 1800 / 450)."""
        order = np.random.default_rng(seed).permutation(len(self))
        n_test = round(len(self) * test_fraction)
        return self.take(order[n_test:]), self.take(order[:n_test])

    def take(self, rows: npt.NDArray[np.intp]) -> Transitions:
        return Transitions(**{f.name: getattr(self, f.name)[rows] for f in fields(self)})


def put_back(scene: RollScene, actions: FloatArray, rng: np.random.Generator) -> Reading:
    """A random posture and the object placed back at a random grasp point and angle; a
    ConfigurationError if no grasp holds in :data:`PUT_BACK_TRIES` tries (an object the fingers
    cannot hold, or whose contact the Digit does not see)."""
    for _ in range(PUT_BACK_TRIES):
        reading = scene.place(actions[rng.integers(len(actions))], y=rng.uniform(-PUT_BACK_Y, PUT_BACK_Y),
                              angle=rng.uniform(-PUT_BACK_ANGLE, PUT_BACK_ANGLE))
        if held(reading):
            return reading
    raise ConfigurationError(f"the {scene.object_name} was put back {PUT_BACK_TRIES} times and never held "
                             f"(last strength {reading.contact.strength:.2f}, contact region: {reading.contact.in_contact})")


def collect(scene: RollScene, actions: FloatArray, n: int, seed: int = 0) -> Transitions:
    """``n`` transitions of random actions from ``actions`` (K, 7)."""
    rng = np.random.default_rng(seed)
    rows: list[tuple[Reading, FloatArray, Reading]] = []
    before = put_back(scene, actions, rng)
    while len(rows) < n:
        action = actions[rng.integers(len(actions))]
        after = scene.apply(action)
        rows.append((before, action, after))
        before = after if held(after) else put_back(scene, actions, rng)
    return Transitions(
        tactile=np.array([b.tactile() for b, _, _ in rows]),
        angles=np.array([b.hand.angles for b, _, _ in rows]),
        torques=np.array([b.hand.torques for b, _, _ in rows]),
        action=np.array([a for _, a, _ in rows]),
        next_tactile=np.array([c.tactile() for _, _, c in rows]),
        next_angles=np.array([c.hand.angles for _, _, c in rows]),
        next_torques=np.array([c.hand.torques for _, _, c in rows]),
        success=np.array([held(c) for _, _, c in rows]),
    )

