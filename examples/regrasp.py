"""Seed 000's learned regrasp on the simulated TWENDY-ONE: the stage places an object off the
fingertips' centre, the hand grasps it, the Regrasp skill reads its size from the grasp and moves
it from the bottom of the index fingertip to its side, with the package's pretrained network.

    python examples/regrasp.py [SHAPE] [SIZE_MM]      # e.g. sphere 30 (an untrained size)
"""

from __future__ import annotations

import sys

from handsdk.regrasp.evaluation import Trial, run_trials
from handsdk.sim.tasks.twendy_regrasp import RegraspPostures
from handsdk.skills.base import Skill
from handsdk.skills.regrasp import Regrasp


def main(shape: str, size_mm: float) -> None:
    skill = Regrasp(shape=shape)  # loads handsdk/models/weights/regrasp/size.{safetensors,json}

    def make(trial: Trial, postures: RegraspPostures) -> Skill:
        return skill

    trial = Trial(shape, size_mm / 1e3, (0.003, -0.003, 0.0))
    (result,) = run_trials([trial], make)
    print(f"{shape} {size_mm:.0f} mm placed at x +3, y -3 mm: size read from the grasp "
          f"{result.estimated_size * 1e3:.1f} mm; fingertips turned {result.turn_end_deg:.0f} deg from vertical, "
          f"{'held' if result.held else 'dropped'}, largest fingertip force {result.max_force_n:.1f} N: "
          f"{'success' if result.success else 'failure'} ({skill.info.reason.value} after {result.duration_s:.1f} s)")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "sphere", float(sys.argv[2]) if len(sys.argv) > 2 else 30.0)
