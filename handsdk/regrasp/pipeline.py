"""The regrasp pipeline from demonstrations to policies (seed 000 Sec. IV, VI): the data split, the
controller variants of Tables II and III, the Table I autoencoders and Fig. 10."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from handsdk.regrasp.dataset import Samples, Scaling, preprocess
from handsdk.regrasp.networks import TABLE_I, StackedAutoencoder
from handsdk.regrasp.pca import Pca
from handsdk.regrasp.policy import InputSpec, RegraspPolicy
from handsdk.regrasp.training import (
    CONTROLLER_DEFAULT,
    FINETUNE_DEFAULT,
    PRETRAIN_DEFAULT,
    SgdSchedule,
    reconstruction_error,
    train_autoencoder,
    train_controller,
)

AUTOENCODER_SHARE = 10_000 / 15_000  # seed 000 Sec. IV-C: 10,000 of the 15,000 time steps
SMALL_SHARE = 900 / 4734  # seed 000 Sec. VI-B: 900 of the 4,734 preprocessed samples


@dataclass(frozen=True)
class Split:
    """``all_steps``: every time step (the autoencoder draws its share from them); ``supervised``:
    the preprocessed samples; ``small``: the seed's 900-sample share of them."""

    all_steps: Samples
    supervised: Samples
    small: Samples
    autoencoder_rows: np.ndarray
    scaling: Scaling
    target_scaling: Scaling


def split(samples: Samples, seed: int = 0) -> Split:
    rng = np.random.default_rng(seed)
    scaling = Scaling.fit(samples.sensors)
    supervised = preprocess(samples, scaling, rng)
    small = supervised.take(np.sort(rng.choice(len(supervised), max(1, round(SMALL_SHARE * len(supervised))),
                                               replace=False)))
    ae_rows = np.sort(rng.choice(len(samples), max(1, round(AUTOENCODER_SHARE * len(samples))), replace=False))
    return Split(samples, supervised, small, ae_rows, scaling, Scaling.fit(samples.targets))


def fit_policy(data: Split, inputs: InputSpec, samples: Samples, schedule: SgdSchedule = CONTROLLER_DEFAULT,
               encoder: StackedAutoencoder | Pca | None = None, seed: int = 0) -> RegraspPolicy:
    """A controller for ``inputs`` trained on ``samples`` (features from ``encoder`` where given)."""
    policy = RegraspPolicy(inputs, data.scaling, data.target_scaling, None, encoder)  # type: ignore[arg-type]
    x = policy.features(data.scaling.apply(samples.sensors), samples.size, samples.shape)
    y = data.target_scaling.apply(samples.targets)
    controller, history = train_controller(x, y, schedule, seed=seed)
    policy.controller = controller.eval()
    policy.card = {"samples": len(samples), "epochs": schedule.epochs, "final_loss": history[-1],
                   "loss_history": history[:: max(1, len(history) // 50)]}
    return policy


def fit_pca(data: Split, samples: Samples, n_components: int) -> Pca:
    return Pca.fit(data.scaling.apply(samples.sensors), min(n_components, len(samples)))


def autoencoder_sweep(data: Split, features: Sequence[int] = tuple(TABLE_I), pretrain: SgdSchedule = PRETRAIN_DEFAULT,
                      finetune: SgdSchedule = FINETUNE_DEFAULT, seed: int = 0
                      ) -> dict[int, tuple[StackedAutoencoder, float, float]]:
    """Every Table I autoencoder on the autoencoder's share; features -> (model, training MSE,
    held-out MSE on the other time steps)."""
    x = data.scaling.apply(data.all_steps.sensors)
    train = np.zeros(len(x), dtype=bool)
    train[data.autoencoder_rows] = True
    out = {}
    for n in features:
        sae, _ = train_autoencoder(x[train], n, pretrain, finetune, seed=seed)
        out[n] = (sae.eval(), reconstruction_error(sae, x[train]),
                  reconstruction_error(sae, x[~train]) if (~train).any() else float("nan"))
    return out


def plot_fig10(errors: dict[int, tuple[float, float]], path: Path) -> Path:
    """Seed 000 Fig. 10 as a PNG (OpenCV): reconstruction MSE against the number of features,
    on the training share (solid) and the held-out time steps (dashed as dots)."""
    import cv2

    w, h, m = 640, 400, 60
    img = np.full((h, w, 3), 255, np.uint8)
    n = sorted(errors)
    values = np.array([errors[k] for k in n], dtype=float)
    hi = float(np.nanmax(values)) * 1.1 or 1.0

    def x(k: float) -> int:
        return int(m + k / 93 * (w - 2 * m))

    def y(v: float) -> int:
        return int(h - m - v / hi * (h - 2 * m))

    cv2.rectangle(img, (m, m), (w - m, h - m), (0, 0, 0), 1)
    for k in n:
        cv2.putText(img, str(k), (x(k) - 8, h - m + 18), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    for frac in (0.0, 0.5, 1.0):
        cv2.putText(img, f"{hi * frac:.3g}", (4, y(hi * frac) + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    for col, colour in ((0, (180, 119, 31)), (1, (14, 127, 255))):
        pts = [(x(k), y(v)) for k, v in zip(n, values[:, col]) if np.isfinite(v)]
        for a, b in zip(pts[:-1], pts[1:]):
            cv2.line(img, a, b, colour, 2 if col == 0 else 1, cv2.LINE_AA)
        for p in pts:
            cv2.circle(img, p, 3, colour, -1)
    cv2.putText(img, "SAE reconstruction MSE vs features (seed 000 Fig. 10)", (m, 30), cv2.FONT_HERSHEY_SIMPLEX,
                0.5, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, "blue: training share   orange: held-out steps", (m, 48), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, "features", (w // 2 - 30, h - 15), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), img)
    return path
