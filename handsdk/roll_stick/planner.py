"""A multi-step planner through the ensemble (beyond seed 003, its Sec. 5: horizon 1 there).

Beam search over sequences of filtered actions: each beam's state is rolled forward with the
ensemble's mean (the next tactile state; the next joint angles are the action's posture, which
the position-controlled fingers hold), every action is tried from every beam, and the ``width``
cheapest sequences are kept. A step costs its predicted distance to the goal, plus
``uncertainty`` times the predicted position spread (sqrt of the covariance's trace over x, y),
plus ``weak`` for a step whose grasp is not 95 % safe. The first action of the cheapest
sequence is executed, then the plan is made again (receding horizon). The model must not read
torques (their future is unknown).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.roll_stick.choice import WEAK_PROBABILITY, ActionChooser
from handsdk.roll_stick.model import tactile_features
from handsdk.roll_stick.scene import INDEX_BASE

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class PlannerConfig:
    horizon: int = 3
    width: int = 8
    uncertainty: float = 0.5  # cost per mm of predicted spread
    weak: float = 100.0  # cost of a step that risks the grasp
    discount: float = 0.7  # later steps weigh less: the model's error compounds


class BeamPlanner:
    """Plans ``horizon`` steps with the chooser's model and action set."""

    def __init__(self, chooser: ActionChooser, config: PlannerConfig = PlannerConfig()) -> None:
        if chooser.model.torques:
            raise ConfigurationError("the planner needs a dynamics model without torque inputs")
        self.chooser = chooser
        self.config = config

    def plan(self, tactile: FloatArray, angles: FloatArray, goal_xy: tuple[float, float]) -> tuple[int, float]:
        """(index of the first action, the plan's cost) from this state."""
        model, actions, cfg = self.chooser.model, self.chooser.actions, self.config
        k = len(actions)
        goal = torch.as_tensor(goal_xy, dtype=torch.float32)
        state = torch.as_tensor(np.concatenate([tactile_features(np.asarray(tactile, dtype=float)),
                                                np.asarray(angles, dtype=float)]), dtype=torch.float32)[None]
        cost = torch.zeros(1)
        first = torch.zeros(1, dtype=torch.long)
        base = torch.full((k, 1), INDEX_BASE)
        with torch.no_grad():
            for depth in range(cfg.horizon):
                b = len(state)
                x = torch.cat([state.repeat_interleave(k, 0), actions.repeat(b, 1)], dim=1)
                pred = model.predict(x)
                distance = torch.linalg.vector_norm(pred.mean[:, 1:3] - goal, dim=1)
                spread = pred.cov[:, 1:3, 1:3].diagonal(dim1=1, dim2=2).sum(1).clamp_min(0).sqrt()
                weak = (pred.weak_probability(self.chooser.grasp_strength) > WEAK_PROBABILITY).float()
                step = distance + cfg.uncertainty * spread + cfg.weak * weak
                total = cost.repeat_interleave(k) + cfg.discount**depth * step
                firsts = torch.arange(k).repeat(b) if depth == 0 else first.repeat_interleave(k)
                keep = torch.topk(-total, min(cfg.width, len(total))).indices
                angle = 0.5 * torch.atan2(pred.mean[keep, 3], pred.mean[keep, 4])
                tactile_next = torch.stack([pred.mean[keep, 0], pred.mean[keep, 1], pred.mean[keep, 2],
                                            torch.sin(2 * angle), torch.cos(2 * angle)], dim=1)
                chosen = actions.repeat(b, 1)[keep]
                state = torch.cat([tactile_next, base[: len(keep)], chosen], dim=1)
                cost, first = total[keep], firsts[keep]
        best = int(torch.argmin(cost))
        return int(first[best]), float(cost[best])
