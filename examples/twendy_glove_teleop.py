"""Gather regrasp demonstrations on the simulated TWENDY-ONE by glove teleoperation, as seed 000.

A simulated operator wears a 22-sensor CyberGlove and performs seed 000's motion (the object from
the bottom of the index fingertip to its side); seed 000's mapping drives the index and thumb
motors; every trial differs a little, as a human's do. Successful trials are kept as episodes in
the standard format (motors, springs, joints, skin, F/T).

    python examples/twendy_glove_teleop.py [N_TRIALS] [OUT_DIR]
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from handsdk.data.recorder import Recorder
from handsdk.interfaces.glove import cyberglove_22
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.glove_operator import SimulatedOperator
from handsdk.sim.tasks.twendy_regrasp import RegraspPostures, regrasp_postures, regrasp_rig, run_regrasp_trial
from handsdk.teleop.skill import GloveTeleoperation
from handsdk.teleop.twendy_glove import SEED000_MAPPING


def main(n_trials: int, out: Path) -> None:
    postures = regrasp_postures("sphere", 0.04)
    with regrasp_rig(ObjectConfig(shape="sphere", size=0.04, mass=0.02)) as rig, \
            Recorder(rig, out, progress=False) as recorder:
        world = rig.hand.world  # type: ignore[attr-defined]
        operator = SimulatedOperator("glove", cyberglove_22(), rig.hand.spec, SEED000_MAPPING,
                                     postures.start, postures.goal, 3.0, clock=world, seed=1)
        operator.connect()

        def teleoperation(p: RegraspPostures) -> GloveTeleoperation:
            operator.new_trial()
            return GloveTeleoperation(operator, SEED000_MAPPING, rig.hand.spec, p.start,
                                      duration=operator.delay + operator.trial_duration + 0.5)

        kept = 0
        for trial in range(n_trials):
            with recorder.episode(task="regrasp", controller="glove_teleoperation") as episode:

                def record(r: Rig, k: int) -> None:
                    episode.record(r.observe(), r.hand.last_sent)

                outcome = run_regrasp_trial(rig, postures, (0.0, 0.0, 0.0), teleoperation, on_step=record)
                episode.outcome = outcome
            kept += outcome.success
            print(f"trial {trial}: {'success' if outcome.success else 'failure'}, fingertips turned "
                  f"{outcome.turn_end_deg:.0f} deg, spring up to {outcome.max_spring_rad:.3f} rad")
        operator.close()
    print(f"{kept} of {n_trials} demonstrations succeeded; episodes in {out}")


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    main(n, Path(sys.argv[2]) if len(sys.argv) > 2 else Path(tempfile.mkdtemp(prefix="twendy_demos_")))
