"""Action choice through the ensemble (seed 003 Sec. 4.3, 4.5).

* :meth:`ActionChooser.evaluate`: every filtered action's predicted next state, the ones whose
  strength falls below the grasp threshold with more than 5 % probability removed (where that
  removes all, the least risky one stays: from a state the model knows little, holding on the
  safest predicted grasp beats having no move);
* :func:`heat_map`: ``M(x, y) = max_a Pr(x, y | a)`` over the remaining actions, normalised to
  0..1 (the relative probability ratio);
* :meth:`ActionChooser.at_ratio`: the action whose most likely place has a given ratio;
* :meth:`ActionChooser.towards`: the action whose mean contact lands nearest a goal (pose
  regulation), and :meth:`ActionChooser.refine`: that action improved by gradient descent of the
  same distance through the ensemble (Adam, 100 iterations, learning rate 5e-4; Fig. 5 right).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import torch

from handsdk.hands import allegro
from handsdk.interfaces.errors import ConfigurationError
from handsdk.roll_stick.model import DynamicsEnsemble, Prediction, tactile_features
from handsdk.roll_stick.scene import MOVING

FloatArray = npt.NDArray[np.float64]

WEAK_PROBABILITY = 0.05  # seed 003 Sec. 4.3: removed if Pr(s < threshold) > 5 %
REFINE_ITERATIONS = 100  # seed 003 Sec. 4.5
REFINE_LR = 5e-4
TRUST = 0.05  # rad: ours, the model saw only grid postures, 0.1 rad apart; it interpolates, not extrapolates
GRASP_PENALTY = 10.0  # mm per unit of strength below the safe margin
LOWER = torch.as_tensor(allegro.LOWER[list(MOVING)], dtype=torch.float32)
UPPER = torch.as_tensor(allegro.UPPER[list(MOVING)], dtype=torch.float32)


@dataclass(frozen=True)
class Evaluation:
    """Every action's prediction from one state, and which of them are safe."""

    actions: torch.Tensor  # (K, 7)
    prediction: Prediction
    safe: npt.NDArray[np.bool_]  # (K,)

    def peak_density(self) -> FloatArray:
        """(K,) each action's density of (x, y) at its own mean: its brightest point on M."""
        cov = self.prediction.cov[:, 1:3, 1:3].double()
        det = torch.linalg.det(cov).clamp_min(1e-18)
        return np.asarray((1.0 / (2 * math.pi * det.sqrt())).numpy(), dtype=float)


def model_inputs(model: DynamicsEnsemble, tactile: FloatArray, angles: FloatArray, torques: FloatArray | None,
                 actions: torch.Tensor) -> torch.Tensor:
    """(K, n_in) inputs: one state, every action."""
    state = [tactile_features(np.asarray(tactile, dtype=float)), np.asarray(angles, dtype=float)]
    if model.torques:
        if torques is None:
            raise ConfigurationError("this dynamics model reads joint torques; pass them")
        state.append(np.asarray(torques, dtype=float))
    row = torch.as_tensor(np.concatenate(state), dtype=torch.float32)
    return torch.cat([row.expand(len(actions), -1), actions], dim=1)


class ActionChooser:
    """The ensemble over a fixed action set (K, 7)."""

    def __init__(self, model: DynamicsEnsemble, actions: FloatArray, grasp_strength: float) -> None:
        self.model = model
        self.actions = torch.as_tensor(np.asarray(actions), dtype=torch.float32)
        self.grasp_strength = grasp_strength

    def predict(self, tactile: FloatArray, angles: FloatArray, actions: FloatArray,
                torques: FloatArray | None = None) -> Prediction:
        """The prediction for ``actions`` (B, 7) from one state."""
        batch = torch.as_tensor(np.asarray(actions), dtype=torch.float32)
        with torch.no_grad():
            return self.model.predict(model_inputs(self.model, tactile, angles, torques, batch))

    def evaluate(self, tactile: FloatArray, angles: FloatArray, torques: FloatArray | None = None) -> Evaluation:
        pred = self.predict(tactile, angles, self.actions.numpy(), torques)
        weak = pred.weak_probability(self.grasp_strength).numpy()
        safe = weak <= WEAK_PROBABILITY
        if not safe.any():  # the model doubts every grasp: the least risky one is the only candidate
            safe[np.argmin(weak)] = True
        return Evaluation(self.actions, pred, safe)

    def at_ratio(self, evaluation: Evaluation, ratio: float) -> int:
        """The safe action whose peak on the normalised heat map is nearest ``ratio``."""
        safe = np.flatnonzero(evaluation.safe)
        if len(safe) == 0:
            raise ConfigurationError("no action keeps the grasp with 95 % confidence from this state")
        peak = evaluation.peak_density()[safe]
        return int(safe[np.argmin(np.abs(peak / peak.max() - ratio))])

    def towards(self, evaluation: Evaluation, goal_xy: tuple[float, float]) -> int:
        """The safe action whose mean contact is nearest ``goal_xy`` (mm)."""
        safe = np.flatnonzero(evaluation.safe)
        if len(safe) == 0:
            raise ConfigurationError("no action keeps the grasp with 95 % confidence from this state")
        mean = evaluation.prediction.mean[safe, 1:3].numpy()
        return int(safe[np.argmin(np.linalg.norm(mean - np.asarray(goal_xy), axis=1))])

    def refine(self, tactile: FloatArray, angles: FloatArray, start: FloatArray, goal_xy: tuple[float, float],
               torques: FloatArray | None = None, iterations: int = REFINE_ITERATIONS,
               lr: float = REFINE_LR, keep_grasp: bool = True) -> FloatArray:
        """``start`` (7,) improved by Adam on |mean contact - goal| through the ensemble (the
        seed's loss; with ``keep_grasp``, plus a hinge that keeps the predicted strength two
        standard deviations above the threshold), kept within :data:`TRUST` of ``start``."""
        action = torch.as_tensor(np.asarray(start), dtype=torch.float32).clone().requires_grad_(True)
        low = torch.maximum(LOWER, action.detach() - TRUST)
        high = torch.minimum(UPPER, action.detach() + TRUST)
        goal = torch.as_tensor(goal_xy, dtype=torch.float32)
        optimiser = torch.optim.Adam([action], lr=lr)
        for _ in range(iterations):
            x = model_inputs(self.model, tactile, angles, torques, action[None])
            mu, var = self.model.members_output(x)
            mean = mu.mean(0)[0]
            loss = torch.linalg.vector_norm(mean[1:3] - goal)
            if keep_grasp:  # ours: the step leaves the filtered set, so keep its grasp predicted safe
                sd = (var.mean(0)[0, 0] + mu[:, 0, 0].var(0)).sqrt()
                loss = loss + GRASP_PENALTY * torch.relu(self.grasp_strength + 2.0 * sd - mean[0])
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            with torch.no_grad():  # within the joint limits and half a grid step of the start
                action.copy_(torch.minimum(torch.maximum(action, low), high))
        return action.detach().numpy().astype(float)


def heat_map(evaluation: Evaluation, extent: tuple[float, float] = (10.0, 15.0),
             resolution: float = 0.1) -> tuple[FloatArray, FloatArray, FloatArray]:
    """M(x, y) over the gel (mm, +-extent), normalised to 0..1: (M (ny, nx), xs, ys)."""
    xs = np.arange(-extent[0], extent[0] + 1e-9, resolution)
    ys = np.arange(-extent[1], extent[1] + 1e-9, resolution)
    safe = np.flatnonzero(evaluation.safe)
    grid = np.zeros((len(ys), len(xs)))
    if len(safe) == 0:
        return grid, xs, ys
    mean = evaluation.prediction.mean[safe, 1:3].double().numpy()
    cov = evaluation.prediction.cov[safe, 1:3, 1:3].double().numpy()
    inv = np.linalg.inv(cov)
    norm = 1.0 / (2 * math.pi * np.sqrt(np.linalg.det(cov)))
    gx, gy = np.meshgrid(xs, ys)
    points = np.stack([gx.ravel(), gy.ravel()], axis=1)
    for k in range(len(safe)):
        d = points - mean[k]
        density = norm[k] * np.exp(-0.5 * np.einsum("ni,ij,nj->n", d, inv[k], d))
        np.maximum(grid.ravel(), density, out=grid.reshape(-1))
    return grid / grid.max(), xs, ys
