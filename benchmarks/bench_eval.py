"""What a learned skill adds to a control step and to an evaluation episode.

1. ``LearnedSkill.step`` (gather inputs from an observation, predict, build the 16-joint target)
   against the bare ``ControllerPolicy`` call it wraps, seed002-III at full size: the skill's
   overhead as a ratio.
2. One evaluation episode (fresh rig, grasp, 4.5 s of closed-loop control, judging) with the
   learned skill against the same episode with interpolation control: what the network costs the
   protocols, as a ratio, and episodes per second.
3. A ``ControllerPolicy`` call of a two-network output ensemble (``handsdk average --outputs``)
   against one network's: what the ensemble costs a control step, as a ratio.

Blocks of the two alternate so machine load hits both alike; best block of each is reported.
One torch thread. Run: ``.venv/bin/python benchmarks/bench_eval.py [--steps N] [--episodes N]``
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import torch

from handsdk.config import seed_rig_config
from handsdk.evaluation.protocols import run_trial
from handsdk.evaluation.trials import Trial
from handsdk.models import ControllerPolicy, ModelCard, build
from handsdk.models.ensemble import Ensemble
from handsdk.rig import Rig
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.learned import LearnedSkill
from handsdk.skills.postures import load_postures
from handsdk.skills.postures.cache import ObjectSpec


def best_per_call(fns: list[Callable[[], None]], calls: int, blocks: int) -> list[float]:
    """Best mean seconds per call of each function over alternating blocks."""
    best = [float("inf")] * len(fns)
    for _ in range(blocks):
        for i, fn in enumerate(fns):
            start = time.perf_counter()
            for _ in range(calls):
                fn()
            best[i] = min(best[i], (time.perf_counter() - start) / calls)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=500, help="calls per block")
    parser.add_argument("--episodes", type=int, default=3, help="episodes per block")
    parser.add_argument("--blocks", type=int, default=3)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    net = build("seed002-III")
    policy = ControllerPolicy(net, ModelCard.for_model("seed002-III", net))
    postures = load_postures("sphere_40")
    skill = LearnedSkill(policy, postures)
    with Rig.from_config(seed_rig_config()) as rig:
        obs = rig.observe()
    skill.reset(obs)
    joints, wrench, taxels = skill.inputs(obs)

    def skill_step() -> None:
        if (skill.info.steps + 1) * skill.period > skill.duration:  # past it, the skill holds its
            skill.reset(obs)                                          # last prediction: no network
        skill.step(obs)

    skill_s, policy_s = best_per_call(
        [skill_step, lambda: policy(joints, wrench, taxels, -1.0)], args.steps, args.blocks)
    print(f"LearnedSkill.step vs ControllerPolicy call (seed002-III): {skill_s * 1e6:.0f} vs "
          f"{policy_s * 1e6:.0f} us, ratio {skill_s / policy_s:.2f} (N={args.steps * args.blocks})")

    obj = ObjectSpec("sphere", 0.04)
    trial = Trial("success", "bench", -1.0, obj.name, (0.0025, 0.0, 0.0), 0)
    interpolation = InterpolationSkill(postures)
    learned_ep, interp_ep = best_per_call(
        [lambda: run_trial(trial, skill, postures, obj), lambda: run_trial(trial, interpolation, postures, obj)],
        args.episodes, args.blocks)
    print(f"evaluation episode, learned seed002-III vs interpolation: {learned_ep:.3f} vs {interp_ep:.3f} s, "
          f"ratio {learned_ep / interp_ep:.2f} ({1 / learned_ep:.1f} vs {1 / interp_ep:.1f} episodes/s, "
          f"N={args.episodes * args.blocks})")

    pair = Ensemble([net, build("seed002-III")], [0.5, 0.5])
    pair_card = ModelCard.for_model("seed002-III", net).model_copy(update={"ensemble": [0.5, 0.5]})
    ensemble = ControllerPolicy(pair, pair_card)
    ensemble_s, single_s = best_per_call(
        [lambda: ensemble(joints, wrench, taxels, -1.0), lambda: policy(joints, wrench, taxels, -1.0)],
        args.steps, args.blocks)
    print(f"ControllerPolicy call, ensemble of two seed002-III vs one: {ensemble_s * 1e6:.0f} vs "
          f"{single_s * 1e6:.0f} us, ratio {ensemble_s / single_s:.2f} (N={args.steps * args.blocks})")


if __name__ == "__main__":
    main()
