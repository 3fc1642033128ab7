"""The tactile dynamics model (seed 003 Sec. 3.3): 16 MLPs under a Gaussian NLL, ensembled.

Each member maps (tactile state, hand state, action) to a diagonal Gaussian over the next
tactile state. Members have their own initialisation and their own shuffling (they are trained
together as one batched network, but nothing is shared between them: each layer's weights are
a stack of 16 independent matrices). Layers: the seed's five, 32 hidden units, ReLU, dropout 0.1.

The angle enters and leaves as two numbers (seed: after Zhou et al. 2019). The contact's axis
has no sign (theta in (-pi/2, pi/2]), so the two numbers are ``sin 2 theta`` and ``cos 2 theta``,
continuous across the +-pi/2 wrap.

Loss (the seed's): a failed next grasp contributes only the strength term, so the model stays
uncertain about the position and angle after a fall. The ensemble's prediction is the mixture's
mean and covariance: ``mean = avg mu_m``, ``cov = avg (diag sigma_m^2 + mu_m mu_m^T) - mean mean^T``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import torch
from torch import nn

from handsdk.interfaces.errors import ConfigurationError
from handsdk.roll_stick.data import Transitions

FloatArray = npt.NDArray[np.float64]

MEMBERS = 16
HIDDEN = 32
LAYERS = 5  # linear layers: input, three hidden-to-hidden, output
DROPOUT = 0.1
OUTPUTS = ("s", "x", "y", "sin2theta", "cos2theta")
MIN_LOG_VAR, MAX_LOG_VAR = -10.0, 4.0


def tactile_features(tactile: FloatArray) -> FloatArray:
    """(..., 4) ``(s, x, y, theta)`` -> (..., 5) ``(s, x, y, sin 2theta, cos 2theta)``."""
    t = np.asarray(tactile, dtype=float)
    return np.concatenate([t[..., :3], np.sin(2 * t[..., 3:4]), np.cos(2 * t[..., 3:4])], axis=-1)


def features(data: Transitions, torques: bool) -> FloatArray:
    """Model inputs of each transition: tactile (5), angles (8), [torques (8)], action (7)."""
    parts = [tactile_features(data.tactile), data.angles] + ([data.torques] if torques else []) + [data.action]
    return np.concatenate(parts, axis=1)


class BatchedLinear(nn.Module):
    """``members`` independent linear layers applied to ``members`` batches at once."""

    def __init__(self, members: int, n_in: int, n_out: int) -> None:
        super().__init__()
        bound = 1.0 / math.sqrt(n_in)  # nn.Linear's default, each member drawn independently
        self.weight = nn.Parameter(torch.empty(members, n_in, n_out).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(members, 1, n_out).uniform_(-bound, bound))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.baddbmm(self.bias, x, self.weight)


class EnsembleMLP(nn.Module):
    """(members, batch, n_in) -> mean and log variance (members, batch, 5), normalised units."""

    def __init__(self, n_in: int, members: int = MEMBERS, hidden: int = HIDDEN, layers: int = LAYERS,
                 dropout: float = DROPOUT) -> None:
        super().__init__()
        sizes = [n_in] + [hidden] * (layers - 1)
        blocks: list[nn.Module] = []
        for a, b in zip(sizes[:-1], sizes[1:]):
            blocks += [BatchedLinear(members, a, b), nn.ReLU(), nn.Dropout(dropout)]
        blocks.append(BatchedLinear(members, hidden, 2 * len(OUTPUTS)))
        self.net = nn.Sequential(*blocks)
        self.members = members

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        out = self.net(x)
        mean, log_var = out.chunk(2, dim=-1)
        return mean, log_var.clamp(MIN_LOG_VAR, MAX_LOG_VAR)


@dataclass(frozen=True)
class Prediction:
    """The ensemble's next-state distribution for a batch, in physical units.

    Attributes:
        mean: (B, 5) s, x mm, y mm, sin 2theta, cos 2theta.
        cov: (B, 5, 5) the mixture's covariance.
    """

    mean: torch.Tensor
    cov: torch.Tensor

    @property
    def angle(self) -> torch.Tensor:
        """(B,) rad, the predicted axis angle."""
        return 0.5 * torch.atan2(self.mean[:, 3], self.mean[:, 4])

    def weak_probability(self, threshold: float) -> torch.Tensor:
        """(B,) Pr(s < threshold) under the Gaussian marginal of s."""
        sd = self.cov[:, 0, 0].clamp_min(1e-12).sqrt()
        return 0.5 * (1.0 + torch.erf((threshold - self.mean[:, 0]) / (sd * math.sqrt(2.0))))


class DynamicsEnsemble(nn.Module):
    """The trained ensemble with its normalisation; :meth:`predict` in physical units."""

    x_mean: torch.Tensor
    x_std: torch.Tensor
    y_mean: torch.Tensor
    y_std: torch.Tensor

    def __init__(self, n_in: int, torques: bool, members: int = MEMBERS) -> None:
        super().__init__()
        self.torques = torques
        self.mlp = EnsembleMLP(n_in, members)
        self.register_buffer("x_mean", torch.zeros(n_in))
        self.register_buffer("x_std", torch.ones(n_in))
        self.register_buffer("y_mean", torch.zeros(len(OUTPUTS)))
        self.register_buffer("y_std", torch.ones(len(OUTPUTS)))

    @property
    def n_in(self) -> int:
        return int(self.x_mean.shape[0])

    def members_output(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, n_in) physical -> each member's mean and variance (M, B, 5), physical units."""
        if x.shape[-1] != self.n_in:
            raise ConfigurationError(f"dynamics model takes {self.n_in} inputs, got {x.shape[-1]}")
        z = ((x - self.x_mean) / self.x_std).expand(self.mlp.members, *x.shape)
        mean, log_var = self.mlp(z)
        return mean * self.y_std + self.y_mean, log_var.exp() * self.y_std**2

    def predict(self, x: torch.Tensor) -> Prediction:
        """The mixture's mean and covariance for inputs ``x`` (B, n_in)."""
        mu, var = self.members_output(x)
        mean = mu.mean(0)
        second = torch.diag_embed(var).mean(0) + torch.einsum("mbi,mbj->bij", mu, mu) / mu.shape[0]
        return Prediction(mean, second - torch.einsum("bi,bj->bij", mean, mean))


def _nll(mean: torch.Tensor, log_var: torch.Tensor, target: torch.Tensor, success: torch.Tensor) -> torch.Tensor:
    """Gaussian NLL per member, the position and angle terms only where the grasp held."""
    per = 0.5 * (log_var + (target - mean) ** 2 / log_var.exp())
    weight = torch.ones_like(per)
    weight[..., 1:] = success[..., None]
    return (per * weight).sum(-1).mean(-1).sum()


@dataclass(frozen=True)
class TrainConfig:
    epochs: int = 300
    batch: int = 64
    lr: float = 3e-3
    weight_decay: float = 1e-5
    seed: int = 0


def train(data: Transitions, torques: bool, config: TrainConfig = TrainConfig(),
          members: int = MEMBERS) -> DynamicsEnsemble:
    """Fit the ensemble to ``data``; each member draws its own minibatches every epoch."""
    torch.manual_seed(config.seed)
    gen = torch.Generator().manual_seed(config.seed)
    x = torch.as_tensor(features(data, torques), dtype=torch.float32)
    y = torch.as_tensor(tactile_features(data.next_tactile), dtype=torch.float32)
    ok = torch.as_tensor(data.success, dtype=torch.float32)
    model = DynamicsEnsemble(x.shape[1], torques, members)
    model.x_mean.copy_(x.mean(0))
    model.x_std.copy_(x.std(0).clamp_min(1e-6))
    # strength over every row; position and angle over the held grasps (the others are masked)
    held = y[ok > 0]
    model.y_mean.copy_(torch.cat([y[:, :1].mean(0), held[:, 1:].mean(0)]))
    model.y_std.copy_(torch.cat([y[:, :1].std(0), held[:, 1:].std(0)]).clamp_min(1e-3))
    xn, yn = (x - model.x_mean) / model.x_std, (y - model.y_mean) / model.y_std
    optimiser = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    n = len(x)
    steps = max(1, n // config.batch)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, T_max=config.epochs * steps)
    model.train()
    for _ in range(config.epochs):
        order = torch.stack([torch.randperm(n, generator=gen) for _ in range(members)])  # (M, n)
        for k in range(steps):
            rows = order[:, k * config.batch:(k + 1) * config.batch]
            mean, log_var = model.mlp(xn[rows])
            loss = _nll(mean, log_var, yn[rows], ok[rows])
            optimiser.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            optimiser.step()
            schedule.step()
    model.eval()
    return model


def angle_error(a: FloatArray | float, b: FloatArray | float) -> FloatArray:
    """|a - b| for axis angles (period pi), rad."""
    d = np.mod(np.asarray(a, dtype=float) - np.asarray(b, dtype=float) + np.pi / 2, np.pi) - np.pi / 2
    return np.asarray(np.abs(d), dtype=float)


def table1_errors(model: DynamicsEnsemble, data: Transitions, threshold: float) -> dict[str, tuple[float, float]]:
    """Table 1's absolute errors on ``data``: (mean, standard error) of the failure and success
    strength, x mm, y mm and angle rad (position and angle on held grasps only)."""
    with torch.no_grad():
        pred = model.predict(torch.as_tensor(features(data, model.torques), dtype=torch.float32))
    mean = pred.mean.numpy().astype(float)
    angle = pred.angle.numpy().astype(float)
    ok = data.success
    truth = data.next_tactile

    def stat(values: FloatArray) -> tuple[float, float]:
        if len(values) == 0:
            return (float("nan"), float("nan"))
        return float(values.mean()), float(values.std() / math.sqrt(len(values)))

    return {
        "failure_strength": stat(np.abs(mean[~ok, 0] - truth[~ok, 0])),
        "success_strength": stat(np.abs(mean[ok, 0] - truth[ok, 0])),
        "x_mm": stat(np.abs(mean[ok, 1] - truth[ok, 1])),
        "y_mm": stat(np.abs(mean[ok, 2] - truth[ok, 2])),
        "angle_rad": stat(angle_error(angle[ok], truth[ok, 3])),
    }
