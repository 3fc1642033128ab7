"""Averaging controllers fine-tuned from one network: their weights (a "model soup") or their
predictions (an output ensemble, :mod:`handsdk.models.ensemble`).

Two fine-tunes of the same network often keep what each learned when their weights are averaged,
because a fine-tune moves the weights only a little (Wortsman et al., "Model soups", ICML 2022;
"Robust fine-tuning of zero-shot models", CVPR 2022). This is how a DAgger round that gains one
task but loses another can be blended with the round before it without data of either.

An ensemble keeps each network whole and averages their predictions at every step instead
(:func:`ensemble_controllers`): nothing is blended inside a network, at the cost of one forward
pass per member.

Averaging only makes sense between networks that read and write the same thing: same
architecture and constructor arguments, same inputs and the same normalisation statistics (a
fine-tune keeps its parent's). Anything else is refused with a :class:`ConfigurationError`
naming what differs.

>>> import tempfile, pathlib
>>> from handsdk.models.registry import build
>>> from handsdk.models.card import ModelCard, save_controller
>>> root = pathlib.Path(tempfile.mkdtemp())
>>> for name in ("a", "b"):
...     net = build("seed001-IV")
...     _ = save_controller(root / name, net, ModelCard.for_model("seed001-IV", net))
>>> model, card = average_controllers([root / "a", root / "b"], [0.75, 0.25])
>>> card.training["average"][0]["weight"]
0.75
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.base import Controller
from handsdk.models.card import DataSummary, Metrics, ModelCard, load_controller
from handsdk.models.ensemble import Ensemble
from handsdk.models.policy import controller_path

# What two cards must share for their weights to be averaged.
_MUST_MATCH = ("architecture", "class_name", "kwargs", "ensemble", "ensemble_push", "inputs", "normalisation")


def mixing_weights(weights: Sequence[float] | None, count: int) -> list[float]:
    """``weights`` scaled to sum to 1 (equal weights when None).

    Raises:
        ConfigurationError: not one weight per controller, or a weight that is negative, not
            finite, or all of them zero.
    """
    if weights is None:
        return [1.0 / count] * count
    if len(weights) != count:
        raise ConfigurationError(f"{len(weights)} weights for {count} controllers: give one each")
    if any(not math.isfinite(w) or w < 0 for w in weights):
        raise ConfigurationError(f"weights must be finite and not negative, got {list(weights)}")
    total = sum(weights)
    if total <= 0:
        raise ConfigurationError("the weights sum to zero")
    return [w / total for w in weights]


def _without_count(entry: str) -> str:
    """``"push x682"`` -> ``"push"``, ``"sphere 40 mm x573"`` -> ``"sphere 40 mm"``: the sources'
    episode counts do not add up in an average, so its card names tasks and objects only."""
    return re.sub(r" x\d+$", "", entry)


def _load_matching(sources: Sequence[str | Path], weights: Sequence[float] | None,
                   ) -> tuple[list[tuple[Controller, ModelCard]], list[float]]:
    """The sources loaded, and their weights scaled to sum to 1.

    Raises:
        ConfigurationError: fewer than two sources, one that does not load, cards that differ in
            what must match, or bad weights.
    """
    if len(sources) < 2:
        raise ConfigurationError("averaging needs at least two controllers")
    mix = mixing_weights(weights, len(sources))
    loaded = [load_controller(controller_path(s)) for s in sources]
    first_card = loaded[0][1]
    for source, (_, card) in zip(sources[1:], loaded[1:]):
        for field in _MUST_MATCH:
            if getattr(card, field) != getattr(first_card, field):
                raise ConfigurationError(
                    f"cannot average {sources[0]} and {source}: their {field} differ"
                    " (only fine-tunes of one network, with its normalisation, can be averaged)")
    return loaded, mix


def _combined_card(sources: Sequence[str | Path], loaded: Sequence[tuple[Controller, ModelCard]],
                   mix: Sequence[float], how: str, **fields: Any) -> ModelCard:
    """The first source's card, with a data summary naming every source and its weight (``how``
    they were combined), no training metrics of its own, and ``fields`` set."""
    parts = [f"{w:.3g} x {s}" for w, s in zip(mix, sources)]
    origins = " ".join(f"[{s}: {c.data.source}]" for s, (_, c) in zip(sources, loaded))
    return loaded[0][1].model_copy(update={
        "data": DataSummary(
            source=f"{how} {' + '.join(parts)}, no training of its own. {origins}",
            tasks=sorted({_without_count(t) for _, c in loaded for t in c.data.tasks}),
            objects=sorted({_without_count(o) for _, c in loaded for o in c.data.objects}),
            notes=" ".join(f"[{s}: {c.data.notes}]" for s, (_, c) in zip(sources, loaded) if c.data.notes)),
        "metrics": Metrics(),
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        **fields,
    })


def _provenance(sources: Sequence[str | Path], loaded: Sequence[tuple[Controller, ModelCard]],
                mix: Sequence[float]) -> list[dict[str, Any]]:
    return [{"controller": str(s), "weight": w, "created_utc": c.created_utc}
            for s, w, (_, c) in zip(sources, mix, loaded)]


def average_controllers(
    sources: Sequence[str | Path], weights: Sequence[float] | None = None, keep: Sequence[str] = ()
) -> tuple[Controller, ModelCard]:
    """The weighted average of saved controllers' weights, with a card saying where it came from.

    Args:
        sources: two or more controllers (stems, files or ``pretrained:NAME``), all fine-tunes
            of one network.
        weights: one per source, scaled to sum to 1; equal when None.
        keep: tensor-name prefixes (e.g. ``"encoder."``) taken unchanged from the first source,
            so one part of the network stays as it was while the rest is blended.

    Returns:
        The averaged network (eval mode, on the CPU) and its card: the first source's
        architecture, inputs and normalisation, a data summary naming every source and its
        weight, and no training metrics of its own.

    Raises:
        ConfigurationError: fewer than two sources, a source that does not load, cards that
            differ in what must match (see the module docstring), bad weights, or a ``keep``
            prefix that names no tensor.
    """
    loaded, mix = _load_matching(sources, weights)
    states = [model.state_dict() for model, _ in loaded]
    unmatched = [p for p in keep if not any(k.startswith(p) for k in states[0])]
    if unmatched:
        layers = sorted({k.split(".")[0] + "." for k in states[0]})
        raise ConfigurationError(f"keep prefixes {unmatched} name no tensor of {loaded[0][1].architecture}"
                                 f" (its tensors start with {layers})")
    averaged = {}
    for key, first in states[0].items():
        # kept layers, and counters and the like (equal in every fine-tune, or meaningless to mix)
        if key.startswith(tuple(keep)) or not first.is_floating_point():
            averaged[key] = first
        else:
            averaged[key] = sum((w * s[key].float() for w, s in zip(mix, states)), torch.zeros_like(first))
    model = loaded[0][0]
    model.load_state_dict(averaged)
    kept = f" ({', '.join(keep)} kept from {sources[0]})" if keep else ""
    card = _combined_card(sources, loaded, mix, f"weight average{kept} of", training={
        "average": _provenance(sources, loaded, mix), "kept_from_first": list(keep)})
    return model.eval(), card


def ensemble_controllers(
    sources: Sequence[str | Path], weights: Sequence[float] | None = None,
    push_weights: Sequence[float] | None = None,
) -> tuple[Controller, ModelCard]:
    """An :class:`~handsdk.models.ensemble.Ensemble` of saved controllers: each network kept
    whole, their predictions averaged with ``weights`` at every step.

    Args and raises as :func:`average_controllers` (without ``keep``), and ``push_weights``:
    when given (scaled to sum to 1 like ``weights``), the mix follows the task parameter, with
    ``weights`` at twist (-1) and these at push (+1). Sources that are ensembles themselves are
    refused, as their members would be weighted unevenly.

    Returns:
        The ensemble (eval mode, on the CPU) and its card: the first source's architecture,
        inputs and normalisation, ``ensemble`` (and ``ensemble_push``) set to the weights, a
        data summary naming every source and its weight, and no training metrics of its own.
    """
    loaded, mix = _load_matching(sources, weights)
    nested = [str(s) for s, (_, c) in zip(sources, loaded) if c.ensemble]
    if nested:
        raise ConfigurationError(f"{nested} are ensembles already: give their member networks instead")
    push_mix = None if push_weights is None else mixing_weights(push_weights, len(sources))
    model = Ensemble([m for m, _ in loaded], mix, push_mix)
    how = "output ensemble of" if push_mix is None else (
        f"output ensemble, at push {' + '.join(f'{w:.3g} x {s}' for w, s in zip(push_mix, sources))}, at twist")
    training: dict[str, Any] = {"ensemble": _provenance(sources, loaded, mix)}
    if push_mix is not None:
        training["ensemble_push"] = _provenance(sources, loaded, push_mix)
    card = _combined_card(sources, loaded, mix, how, ensemble=mix, ensemble_push=push_mix or [],
                          training=training)
    return model.eval(), card
