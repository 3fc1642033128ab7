"""The training loop: Adam on the next-step MSE, validation, early stopping, checkpoints.

:func:`fit` takes any map-style ``torch.utils.data.Dataset`` whose items follow the contract of
:mod:`handsdk.models.contract` (steps or trials), so it works with the recorded datasets of
``handsdk.data`` and with the synthetic ones of :mod:`handsdk.training.synthetic` alike.

- Feed-forward networks (seed 001) train on steps; a dataset of trials is viewed step by step.
- Recurrent networks (seed 002) train on random windows of trials from a zero state, and are
  validated on whole trials, as they run in closed loop.
- The loss is the MSE over every predicted part (joints, F/T, taxels), masked over padding.
- The best weights (lowest validation loss, or training loss without validation data) are kept
  and, with ``out_dir``, written as ``best.safetensors`` + ``best.json``; ``last`` every
  ``checkpoint_every`` epochs and at the end.
- Deterministic for a seed on the CPU (data order, windows, dropout, initialisation when the
  caller seeds before building the network: :func:`seed_everything`).
- Progress per run (epochs, losses): a bar on a terminal, a line per epoch in a log file
  (:mod:`handsdk.progress`).
"""

from __future__ import annotations

import copy
import logging
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from torch.utils.data import DataLoader, Dataset

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.base import Controller
from handsdk.models.card import DataSummary, Metrics, ModelCard, save_controller
from handsdk.models.contract import build_target, part_slices
from handsdk.models.normalisation import Normalisation
from handsdk.progress import progress
from handsdk.training.batches import Collator, Item, RepeatDataset, StepsView, flatten_steps, is_sequence_item, iterate
from handsdk.training.config import TrainConfig

logger = logging.getLogger(__name__)


@dataclass
class TrainResult:
    """A trained network (best weights loaded, eval mode), its card and the files written."""

    model: Controller
    card: ModelCard
    paths: dict[str, Path] = field(default_factory=dict)


def seed_everything(seed: int) -> None:
    """Seed torch's global generator (initialisation, dropout) on every device."""
    torch.manual_seed(seed)


def resolve_device(name: str) -> torch.device:
    """``auto`` -> CUDA when available, else the CPU."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise ConfigurationError("device 'cuda' requested but torch sees no CUDA device; use 'auto' or 'cpu'")
    return torch.device(name)


def masked_mse(
    prediction: torch.Tensor, target: torch.Tensor, mask: torch.Tensor | None, weights: torch.Tensor | None = None
) -> torch.Tensor:
    """Mean over steps of the per-step MSE; ``mask`` (B, T) drops padded steps; ``weights``
    (out,) weighs each output element (a weighted mean over elements)."""
    squared = (prediction - target) ** 2
    per_step = squared.mean(dim=-1) if weights is None else (squared * weights).sum(-1) / weights.sum()
    if mask is None:
        return per_step.mean()
    return (per_step * mask).sum() / mask.sum().clamp(min=1.0)


def summarise(train: Dataset[Item], val: Dataset[Item] | None) -> DataSummary:
    """Counts and tasks of the data, for the card."""

    def count(ds: Dataset[Item] | None) -> tuple[int, int, set[float]]:
        if ds is None:
            return 0, 0, set()
        n_steps, tasks = 0, set()
        for item in iterate(ds):
            joints = torch.as_tensor(item["joints"])
            n_steps += int(torch.as_tensor(item["mask"]).sum()) if "mask" in item else (joints.shape[0] if joints.dim() == 2 else 1)
            if "task" in item:
                tasks.add(round(float(torch.as_tensor(item["task"]).reshape(-1)[0]), 3))
        return len(ds), n_steps, tasks  # type: ignore[arg-type]

    n_train, s_train, tasks = count(train)
    n_val, s_val, _ = count(val)
    names = {-1.0: "twist", 1.0: "push"}
    return DataSummary(
        source=str(getattr(train, "source", type(train).__name__)),
        n_train=n_train, n_val=n_val, n_train_steps=s_train, n_val_steps=s_val,
        tasks=sorted(names.get(t, f"task={t}") for t in tasks),
        objects=[str(o) for o in getattr(train, "objects", [])],
    )


def _normalisation(given: object, train: Dataset[Item]) -> Normalisation:
    """The card's statistics: given, or the dataset's (``normalisation`` or ``handsdk.data``'s
    ``normalizer``); a ``Normalisation``, anything with ``to_dict()`` in its JSON form, or a
    key -> (low, high) mapping."""
    norm = given
    for attr in ("normalisation", "normalizer"):
        norm = norm if norm is not None else getattr(train, attr, None)
    if norm is None:
        logger.warning("no normalisation statistics given or on the dataset; the card will have none")
        return Normalisation()
    if isinstance(norm, Normalisation):
        return norm
    to_dict = getattr(norm, "to_dict", None)
    if callable(to_dict):
        return Normalisation.model_validate(to_dict())
    if isinstance(norm, Mapping):
        return Normalisation.from_arrays(**{k: (v[0], v[1]) for k, v in norm.items()})
    raise ConfigurationError(f"normalisation must be a Normalisation or a key -> (low, high) mapping, got {type(norm)}")


def _check_trials(model: Controller, train: Dataset[Item]) -> None:
    """A per-trial PB table must have a row for every training trial."""
    if getattr(model, "conditioning", None) != "pb" or getattr(model, "pb_mode", None) != "trial":
        return
    n_pb = int(model.pb.shape[0])  # type: ignore[index]
    trials = [int(item["trial"]) for item in iterate(train) if "trial" in item]
    if len(trials) != len(train) or not trials or max(trials) >= n_pb or min(trials) < 0:  # type: ignore[arg-type]
        raise ConfigurationError(
            f"per-trial parametric bias needs every training item to carry 'trial' in [0, {n_pb});"
            " build the network with n_pb = the number of training trials"
        )


def _unfrozen(model: Controller, frozen: Sequence[str]) -> list[tuple[str, torch.nn.Parameter]]:
    """The named parameters that learn; the others (names starting with a ``frozen`` prefix) stop
    taking gradients until :func:`fit` returns, so neither the optimiser nor gradient clipping
    sees them.

    Raises:
        ConfigurationError: a prefix that names no parameter, or prefixes that freeze them all.
    """
    named = list(model.named_parameters())
    unmatched = [p for p in frozen if not any(n.startswith(p) for n, _ in named)]
    if unmatched:
        layers = sorted({n.split(".")[0] + "." for n, _ in named})
        raise ConfigurationError(f"frozen prefixes {unmatched} name no parameter (they start with {layers})")
    for name, param in named:
        param.requires_grad_(not name.startswith(tuple(frozen)))
    learning = [(n, p) for n, p in named if p.requires_grad]
    if not learning:
        raise ConfigurationError(f"frozen prefixes {list(frozen)} freeze every parameter: nothing would learn")
    return learning


class _Run:
    """One training run; :func:`fit` is its public face."""

    def __init__(self, model: Controller, config: TrainConfig, device: torch.device) -> None:
        self.model, self.config, self.device = model.to(device), config, device
        self.generator = torch.Generator().manual_seed(config.seed)
        learning = _unfrozen(model, config.frozen)
        pb = [p for n, p in learning if n == "pb"]
        groups: list[dict[str, Any]] = [{"params": [p for n, p in learning if n != "pb"]}]
        if pb:
            groups.append({"params": pb, "lr": config.pb_learning_rate or config.learning_rate})
        self.optimiser: torch.optim.Optimizer
        if config.optimiser == "sgd":
            self.optimiser = torch.optim.SGD(groups, lr=config.learning_rate, momentum=config.momentum,
                                             weight_decay=config.weight_decay)
        else:
            self.optimiser = torch.optim.Adam(
                groups, lr=config.learning_rate, betas=config.betas, eps=config.eps, weight_decay=config.weight_decay
            )
        self.steps = 0
        # L2-SP's anchor: the learning weights as the fine-tune found them
        self.anchor = [(p, p.detach().clone()) for _, p in learning] if config.anchor > 0 else []
        self.weights: torch.Tensor | None = None
        if config.part_weights:
            unknown = set(config.part_weights) - set(model.output_parts)
            if unknown:
                raise ConfigurationError(f"part_weights names {sorted(unknown)}, not outputs of this network {model.output_parts}")
            w = torch.ones(model.output_size)
            for part, sl in part_slices(model.output_parts).items():
                w[sl] = config.part_weights.get(part, 1.0)
            self.weights = w.to(device)
        # the task of each per-trial PB, from which the twist and push PBs for control are chosen;
        # a PB per task (pb_mode "task") needs no such record
        per_trial = bool(pb) and getattr(model, "pb_mode", None) == "trial"
        self.trial_task = torch.full((int(pb[0].shape[0]) if per_trial else 0,), math.nan)

    def loaders(self, train: Dataset[Item], val: Dataset[Item] | None) -> tuple[DataLoader[Item], DataLoader[Item] | None]:
        cfg, sequences = self.config, is_sequence_item(train[0])
        if self.model.is_recurrent and not sequences:
            raise ConfigurationError(f"{type(self.model).__name__} is recurrent and needs a dataset of trials, not steps")
        if not self.model.is_recurrent and sequences:
            train, val = StepsView(train), (StepsView(val) if val is not None else None)
        if self.model.is_recurrent:
            train = RepeatDataset(train, cfg.windows_per_item)
        window = cfg.window if self.model.is_recurrent else None
        train_loader = DataLoader(
            train, batch_size=cfg.batch_size, shuffle=True, generator=self.generator,
            collate_fn=Collator(window, self.generator, cfg.start_windows), drop_last=False,
        )
        val_loader = None if val is None else DataLoader(val, batch_size=cfg.val_batch_size, collate_fn=Collator())
        return train_loader, val_loader

    def loss(self, batch: Mapping[str, torch.Tensor]) -> tuple[torch.Tensor, float]:
        batch = {k: v.to(self.device, non_blocking=True) for k, v in batch.items()}
        if not self.model.is_recurrent:
            batch = flatten_steps(batch)
        self.model.check_batch(batch)
        prediction, _ = self.model(batch)
        mask = batch.get("mask") if self.model.is_recurrent else None
        weight = float(mask.sum()) if mask is not None else float(prediction.shape[0])
        target = build_target(batch, self.model.output_parts)
        return masked_mse(prediction, target, mask, self.weights), weight

    def train_epoch(self, loader: DataLoader[Item]) -> float:
        self.model.train()
        total, weight = 0.0, 0.0
        for i, batch in enumerate(loader):
            if self.config.steps_per_epoch is not None and i >= self.config.steps_per_epoch:
                break
            if "trial" in batch and len(self.trial_task):
                self.trial_task[batch["trial"].long()] = batch["task"].reshape(len(batch["trial"]), -1)[:, 0].cpu()
            loss, w = self.loss(batch)
            self.optimiser.zero_grad(set_to_none=True)
            torch.autograd.backward(loss + self.anchor_penalty())
            if self.config.grad_clip is not None:
                torch.nn.utils.clip_grad_norm_(self.model.parameters(), self.config.grad_clip)
            self.optimiser.step()
            self.steps += 1
            total, weight = total + float(loss.detach()) * w, weight + w
        update = getattr(self.model, "update_task_pb", None)
        if update is not None and len(self.trial_task):
            update(self.trial_task.to(self.device))
        return total / max(weight, 1.0)

    def anchor_penalty(self) -> torch.Tensor:
        """``anchor``/2 times the squared distance of the learning weights from their start (the
        reported losses leave it out, so they compare across anchors)."""
        if not self.anchor:
            return torch.zeros((), device=self.device)
        distance = torch.stack([((p - start) ** 2).sum() for p, start in self.anchor]).sum()
        return 0.5 * self.config.anchor * distance

    @torch.no_grad()
    def evaluate(self, loader: DataLoader[Item]) -> float:
        self.model.eval()
        total, weight = 0.0, 0.0
        for batch in loader:
            loss, w = self.loss(batch)
            total, weight = total + float(loss.detach()) * w, weight + w
        return total / max(weight, 1.0)


def fit(
    model: Controller,
    train: Dataset[Item],
    val: Dataset[Item] | None = None,
    config: TrainConfig | None = None,
    *,
    architecture: str,
    normalisation: object | None = None,
    data: DataSummary | None = None,
    out_dir: str | Path | None = None,
    quiet: bool = False,
) -> TrainResult:
    """Train ``model`` and return it with its best weights and card.

    Args:
        model: a freshly built network (see :func:`handsdk.models.registry.build`).
        train: training items (steps or trials).
        val: validation items, split by trial (never by step); None = stop on the training loss.
        config: training settings (default: the quick preset's values).
        architecture: the registry name the model was built as (goes in the card).
        normalisation: statistics used to normalise the data (default: ``train.normalisation``).
        data: the card's data summary (default: counted from the datasets).
        out_dir: where to write ``best`` and ``last`` checkpoints (None: nothing written).
        quiet: no progress bar.

    Raises:
        ConfigurationError: data that does not fit the network (steps for a recurrent network,
            missing keys, wrong shapes), or an unavailable device.
    """
    config = config or TrainConfig()
    device = resolve_device(config.device)
    try:
        run = _Run(model, config, device)
        _check_trials(model, train)
        train_loader, val_loader = run.loaders(train, val)
        card = ModelCard.for_model(
            architecture, model, joint_output=getattr(train, "joint_target", "measured"),
            normalisation=_normalisation(normalisation, train),
            data=data or summarise(train, val), training=config.model_dump(mode="json"),
        )
        out = Path(out_dir) if out_dir is not None else None
        paths: dict[str, Path] = {}
        best_loss, best_epoch, best_state, stale = math.inf, 0, copy.deepcopy(model.state_dict()), 0
        history: list[dict[str, float]] = []
        start = time.perf_counter()
        logger.info("training %s on %s: %d parameters", architecture, device, sum(p.numel() for p in model.parameters()))
        bar = progress(config.epochs, architecture, "epochs", quiet=quiet, interval_s=0)  # a line per epoch
        epoch = 0
        for epoch in range(1, config.epochs + 1):
            train_loss = run.train_epoch(train_loader)
            val_loss = run.evaluate(val_loader) if val_loader is not None else train_loss
            history.append({"epoch": epoch, "train_loss": train_loss, "val_loss": val_loss, "seconds": time.perf_counter() - start})
            bar.set_postfix(train=f"{train_loss:.4g}", val=f"{val_loss:.4g}")
            bar.update()
            if not math.isfinite(train_loss):
                logger.warning("training loss is %s at epoch %d; stopping", train_loss, epoch)
                break
            if val_loss < best_loss - config.min_delta:
                best_loss, best_epoch, stale = val_loss, epoch, 0
                best_state = copy.deepcopy(model.state_dict())
                if out is not None:
                    paths["best"] = _checkpoint(out / "best", model, card, run, history, best_epoch, start, device)
            else:
                stale += 1
            if out is not None and epoch % config.checkpoint_every == 0:
                paths["last"] = _checkpoint(out / "last", model, card, run, history, best_epoch, start, device)
            if config.patience is not None and stale >= config.patience:
                logger.info("early stop at epoch %d: no improvement for %d epochs", epoch, stale)
                break
        bar.close()
        if out is not None:
            paths["last"] = _checkpoint(out / "last", model, card, run, history, best_epoch, start, device)
        model.load_state_dict(best_state)
        card = card.model_copy(update={"metrics": _metrics(history, best_epoch, run, start, device, epoch < config.epochs)})
        logger.info("trained %s: best val %.5g at epoch %d of %d", architecture, best_loss, best_epoch, epoch)
        return TrainResult(model.eval(), card, paths)
    finally:
        model.requires_grad_(True)  # frozen parameters are frozen for this run only


def _metrics(
    history: list[dict[str, float]], best_epoch: int, run: _Run, start: float, device: torch.device, stopped: bool
) -> Metrics:
    best = history[best_epoch - 1] if best_epoch else {}
    return Metrics(
        train_loss=best.get("train_loss"), val_loss=best.get("val_loss"), best_epoch=best_epoch or None,
        epochs_run=len(history), optimiser_steps=run.steps, stopped_early=stopped,
        wall_time_s=time.perf_counter() - start, device=str(device), history=history,
    )


def _checkpoint(
    stem: Path, model: Controller, card: ModelCard, run: _Run, history: list[dict[str, float]],
    best_epoch: int, start: float, device: torch.device,
) -> Path:
    metrics = _metrics(history, best_epoch, run, start, device, stopped=False)
    weights, _ = save_controller(stem, model, card.model_copy(update={"metrics": metrics}))
    return weights
