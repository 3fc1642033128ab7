"""Seed 004's forward model (Sec. III): h(t+1) = f(theta(t), theta(t+1), h(t)), run recurrently.

theta: the 7 motor angles of index and thumb; h: the 14-value touch state
(:mod:`handsdk.pull.touch`); 28 inputs. "A simple neural network" (the seed gives no layers): two
tanh hidden layers, predicting the change of the touch state, all values scaled to [-1, 1] (the
seed reports its errors in that range: motors over their joint limits, touch values over the
training data's range). Trained on series subsampled as Sec. III-A (a state is used where the
normalised joints moved more than 0.008 since the last used one) and, because the model is used
recurrently ("only the initial time-step was provided from the measurements"), through rollouts
of ``window`` steps from a measured state (backpropagation through the recurrence).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import torch
from torch import nn

from handsdk.data.preprocess import distinct_states
from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.pull.touch import N_MOTORS, N_TOUCH
from handsdk.pull.weights import PullCard, load_arrays, save_arrays
from handsdk.regrasp.features import MOTORS

Array = npt.NDArray[np.float64]
MIN_JOINT_DISTANCE = 0.008  # seed 004 Sec. III-A
HIDDEN = 96
WINDOW = 12  # steps of each training rollout
MOTION_GAIN = 30.0  # the scaled joint step, magnified to order 1 (TouchNet)


def motor_range() -> tuple[Array, Array]:
    spec = t1.twendy_one_spec()
    return np.asarray(spec.lower)[list(MOTORS)], np.asarray(spec.upper)[list(MOTORS)]


@dataclass(frozen=True)
class Scaling:
    """Affine maps of motors (7,) and touch (14,) to [-1, 1] over (lo, hi)."""

    motor_lo: Array
    motor_hi: Array
    touch_lo: Array
    touch_hi: Array

    @classmethod
    def fit(cls, touch: Array) -> Scaling:
        lo, hi = motor_range()
        t_lo, t_hi = touch.min(axis=0), touch.max(axis=0)
        pad = np.maximum(t_hi - t_lo, 1e-6) * 0.05
        return cls(lo, hi, t_lo - pad, t_hi + pad)

    def motors(self, q: npt.ArrayLike) -> Array:
        return np.asarray(2 * (np.asarray(q) - self.motor_lo) / (self.motor_hi - self.motor_lo) - 1)

    def touch(self, h: npt.ArrayLike) -> Array:
        return np.asarray(2 * (np.asarray(h) - self.touch_lo) / (self.touch_hi - self.touch_lo) - 1)

    def touch_back(self, z: npt.ArrayLike) -> Array:
        return np.asarray((np.asarray(z) + 1) / 2 * (self.touch_hi - self.touch_lo) + self.touch_lo)


class TouchNet(nn.Module):
    """28 -> hidden -> hidden -> 14 (tanh), the output added to h(t) (all scaled).

    theta(t+1) enters as its step from theta(t), times ``MOTION_GAIN`` (an invertible linear
    recoding of the same 28 inputs: a used step moves the scaled joints by about 0.01, too
    little for the network to see beside values of order 1); the last layer starts at zero, so
    the untrained model predicts an unchanged touch state.
    """

    def __init__(self, hidden: int = HIDDEN) -> None:
        super().__init__()
        self.hidden = hidden
        self.body = nn.Sequential(nn.Linear(2 * N_MOTORS + N_TOUCH, hidden), nn.Tanh(),
                                  nn.Linear(hidden, hidden), nn.Tanh(), nn.Linear(hidden, N_TOUCH))
        last = self.body[-1]
        if isinstance(last, nn.Linear):
            nn.init.zeros_(last.weight)
            nn.init.zeros_(last.bias)

    def forward(self, theta: torch.Tensor, theta_next: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
        motion = (theta_next - theta) * MOTION_GAIN
        change: torch.Tensor = self.body(torch.cat([theta, motion, h], dim=-1))
        return h + change


class ForwardModel:
    """The trained network with its scaling, in physical units (numpy in, numpy out)."""

    def __init__(self, net: TouchNet, scaling: Scaling) -> None:
        self.net, self.scaling = net.eval(), scaling

    @torch.no_grad()
    def predict(self, theta: npt.ArrayLike, theta_next: npt.ArrayLike, h: npt.ArrayLike) -> Array:
        """h(t+1) (..., 14) for theta(t), theta(t+1) (..., 7) rad and h(t) (..., 14); batched."""
        s = self.scaling
        z = self.net(*(torch.as_tensor(x, dtype=torch.float32) for x in
                       (s.motors(theta), s.motors(theta_next), s.touch(h))))
        return s.touch_back(z.numpy().astype(np.float64))

    def rollout(self, motors: npt.ArrayLike, h0: npt.ArrayLike) -> Array:
        """(T, 14): h0, then each next state from the previous prediction (Sec. III, Fig. 4)."""
        q = np.asarray(motors, dtype=float)
        out = [np.asarray(h0, dtype=float)]
        for k in range(len(q) - 1):
            out.append(self.predict(q[k], q[k + 1], out[-1]))
        return np.stack(out)

    def save(self, path: str | Path, card: PullCard) -> tuple[Path, Path]:
        s = self.scaling
        arrays = {f"net.{k}": v.detach().numpy() for k, v in self.net.state_dict().items()}
        arrays |= {"motor_lo": s.motor_lo, "motor_hi": s.motor_hi, "touch_lo": s.touch_lo, "touch_hi": s.touch_hi}
        return save_arrays(path, arrays, card.model_copy(update={"settings": {**card.settings,
                                                                              "hidden": self.net.hidden}}))

    @classmethod
    def load(cls, path: str | Path) -> tuple[ForwardModel, PullCard]:
        arrays, card = load_arrays(path, "forward_model")
        net = TouchNet(int(card.settings.get("hidden", HIDDEN)))
        try:
            net.load_state_dict({k[4:]: torch.from_numpy(v.astype(np.float32)) for k, v in arrays.items()
                                 if k.startswith("net.")})
            scaling = Scaling(*(arrays[k].astype(np.float64) for k in ("motor_lo", "motor_hi", "touch_lo", "touch_hi")))
        except (KeyError, RuntimeError) as err:
            raise ConfigurationError(f"{path}: forward-model arrays do not fit the network: {err}") from err
        return cls(net, scaling), card


def subsample(motors: Array, scaling: Scaling, min_distance: float = MIN_JOINT_DISTANCE) -> npt.NDArray[np.int64]:
    """Sec. III-A's steps: each kept where the normalised joints moved ``min_distance`` since the last."""
    return distinct_states(scaling.motors(motors), np.arange(len(motors), dtype=np.int64), min_distance)


def _windows(series: Sequence[tuple[Array, Array]], scaling: Scaling, window: int) -> tuple[torch.Tensor, ...]:
    qs, hs = [], []
    for motors, touch in series:
        keep = subsample(motors, scaling)
        q, h = scaling.motors(motors[keep]), scaling.touch(touch[keep])
        for s in range(0, max(1, len(keep) - window), max(1, window // 3)):
            if s + window + 1 <= len(keep):
                qs.append(q[s:s + window + 1])
                hs.append(h[s:s + window + 1])
    if not qs:
        raise ConfigurationError(f"no series has {window + 1} distinct states to train on")
    return torch.tensor(np.stack(qs), dtype=torch.float32), torch.tensor(np.stack(hs), dtype=torch.float32)


def train_forward_model(series: Sequence[tuple[Array, Array]], epochs: int = 60, window: int = WINDOW,
                        hidden: int = HIDDEN, seed: int = 0, batch: int = 64) -> ForwardModel:
    """Fit on ``series`` of (measured motors (T, 7) rad, touch (T, 14)), each subsampled."""
    torch.manual_seed(seed)
    scaling = Scaling.fit(np.concatenate([t for _, t in series]))
    q, h = _windows(series, scaling, window)
    net = TouchNet(hidden)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, epochs)
    gen = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        order = torch.randperm(len(q), generator=gen)
        for first in range(0, len(q), batch):
            idx = order[first:first + batch]
            qb, hb = q[idx], h[idx]
            state, loss = hb[:, 0], torch.zeros(())
            for k in range(window):
                state = net(qb[:, k], qb[:, k + 1], state)
                loss = loss + torch.mean((state - hb[:, k + 1]) ** 2)
            opt.zero_grad()
            (loss / window).backward()  # type: ignore[no-untyped-call]
            opt.step()
        sched.step()
    return ForwardModel(net, scaling)


def rollout_error(model: ForwardModel, motors: Array, touch: Array, until: int | None = None) -> Array:
    """|predicted - measured| (n, 14) in the scaled units, over the subsampled steps up to ``until``
    (the drop; None: all), the prediction run recurrently from the first measured state."""
    keep = subsample(motors[:until], model.scaling)
    predicted = model.rollout(motors[keep], touch[keep[0]])
    return np.asarray(np.abs(model.scaling.touch(predicted) - model.scaling.touch(touch[keep])))
