"""Seed 000's experiments as library functions: the size table (Sec. V-A), the controller variants
(Tables II and III, Sec. V-B) with the Table I autoencoders (Fig. 10), and their evaluation in
simulation beside interpolation. ``handsdk regrasp`` prints them."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from functools import cache
from pathlib import Path

import numpy as np

from handsdk.data.episode import Episode, episode_paths
from handsdk.regrasp.dataset import load_demonstrations
from handsdk.regrasp.demonstrations import object_label
from handsdk.regrasp.evaluation import Trial, TrialResult, interpolation_skill, placements, run_trials
from handsdk.regrasp.networks import TABLE_I, StackedAutoencoder
from handsdk.regrasp.pca import Pca
from handsdk.regrasp.pipeline import autoencoder_sweep, fit_pca, fit_policy, plot_fig10, split
from handsdk.regrasp.policy import InputSpec, RegraspPolicy
from handsdk.regrasp.size import GraspSizeEstimator
from handsdk.regrasp.training import PRESETS
from handsdk.sim.tasks.twendy_regrasp import RegraspPostures
from handsdk.skills.base import Skill

RAW = InputSpec()  # raw sensors + size: the seed's chosen input (Sec. V-B)
# Table II, Sec. V-B, Table III: name -> (inputs, which samples, encoder ("sae"/"pca"/None))
VARIANTS: dict[str, tuple[InputSpec, str]] = {
    "size": (RAW, "supervised"),
    "no_size": (InputSpec(size=False), "supervised"),
    "size_shape": (InputSpec(shape=True), "supervised"),
    "no_tactile": (InputSpec(tactile=False), "supervised"),
    "raw_small": (RAW, "small"),
    "sae60_small": (InputSpec(features="sae", n_features=60, size=False), "small"),
    "pca60_small": (InputSpec(features="pca", n_features=60, size=False), "small"),
    "pca60_full": (InputSpec(features="pca", n_features=60, size=False), "supervised"),
    "pca80_small": (InputSpec(features="pca", n_features=80, size=False), "small"),
    "pca90_small": (InputSpec(features="pca", n_features=90, size=False), "small"),
}


@dataclass(frozen=True)
class SizeRow:
    object: str
    n: int
    true_mm: float
    estimated_mm: float
    std_mm: float


def size_table(demos: Path) -> list[SizeRow]:
    """Each demonstrated object's size read from its settled initial grasp, against the truth."""
    est = GraspSizeEstimator()
    found: dict[str, list[float]] = {}
    truth: dict[str, float] = {}
    for path in episode_paths(demos, include_partial=False):
        e = Episode.open(path)
        shape, size = str(e.attrs.get("shape", "")).strip('"'), float(e.attrs.get("size_m", np.nan))
        d = est.diameter(e.at_steps("hand", "positions")[0], e.at_steps("hand", "spring_displacements")[0])
        found.setdefault(object_label(shape, size), []).append(d)
        truth[object_label(shape, size)] = size
    return [SizeRow(k, len(v), truth[k] * 1e3, float(np.mean(v)) * 1e3, float(np.std(v)) * 1e3)
            for k, v in sorted(found.items())]


def train_all(demos: Path, out: Path, preset: str = "default", variants: Sequence[str] = tuple(VARIANTS),
              sae_features: Sequence[int] | None = None, seed: int = 0) -> dict[str, object]:
    """Train the Table I autoencoders (``sae_features``, default all; ``()`` none) and the
    controller ``variants``; policies under ``out/policies``, Fig. 10 as ``out/fig10.png``, a
    summary in ``out/training.json`` (also returned)."""
    controller, pretrain, finetune = PRESETS[preset]
    data = split(load_demonstrations(demos), seed)
    wanted = tuple(TABLE_I) if sae_features is None else tuple(sae_features)
    saes = autoencoder_sweep(data, wanted, pretrain, finetune, seed)
    errors = {n: (tr, te) for n, (_, tr, te) in saes.items()}
    if errors:
        plot_fig10(errors, out / "fig10.png")
    summary: dict[str, object] = {
        "preset": preset, "time_steps": len(data.all_steps), "trials": len(np.unique(data.all_steps.trial)),
        "supervised": len(data.supervised), "small": len(data.small), "autoencoder": len(data.autoencoder_rows),
        "fig10": {str(k): v for k, v in errors.items()}, "policies": {}}
    for name in variants:
        inputs, which = VARIANTS[name]
        samples = data.small if which == "small" else data.supervised
        encoder: StackedAutoencoder | Pca | None = None
        if inputs.features == "sae":
            encoder = saes[inputs.n_features][0] if inputs.n_features in saes else None
            if encoder is None:
                continue
        elif inputs.features == "pca":
            encoder = fit_pca(data, samples, inputs.n_features)
        policy = fit_policy(data, inputs, samples, controller, encoder, seed)
        policy.card.update({"variant": name, "preset": preset, "label": inputs.label,
                            "data": {"demonstrations": str(demos), "trials": summary["trials"],
                                     "time_steps": summary["time_steps"], "seed": seed}})
        policy.save(out / "policies" / name)
        summary["policies"][name] = {"samples": len(samples), "final_loss": policy.card["final_loss"]}  # type: ignore[index]
    (out / "training.json").write_text(json.dumps(summary, indent=1))
    return summary


@cache
def _estimator() -> GraspSizeEstimator:
    return GraspSizeEstimator()


def learned_skill(policy: RegraspPolicy) -> object:
    from handsdk.skills.regrasp import Regrasp

    def make(trial: Trial, postures: RegraspPostures) -> Skill:
        return Regrasp(policy, _estimator(), shape=trial.shape)

    return make


# The seed's protocols: name -> (objects, what it measures)
PROTOCOLS: dict[str, tuple[tuple[tuple[str, float], ...], str]] = {
    "table2": ((("sphere", 0.03),), "Table II: untrained 30 mm sphere"),
    "tactile": ((("sphere", 0.03), ("sphere", 0.05)), "Sec. V-B: spheres of 30 and 50 mm"),
    "untrained": ((("sphere", 0.03), ("sphere", 0.05), ("cylinder", 0.03), ("cylinder", 0.05),
                   ("egg", 0.03), ("egg", 0.05), ("cube", 0.03), ("cube", 0.05)), "Sec. V-C: untrained objects"),
    "table3": ((("sphere", 0.04), ("cylinder", 0.04)), "Table III: 40 mm sphere and cylinder"),
}


def evaluate(policies: dict[str, RegraspPolicy | None], protocol: str, trials: int, seed: int = 0
             ) -> dict[str, list[TrialResult]]:
    """``policies``: name -> policy (None: the interpolation baseline), each over the protocol's
    objects at ``trials`` held-out random placements."""
    objects, _ = PROTOCOLS[protocol]
    plan = placements(objects, trials, seed)
    return {name: run_trials(plan, interpolation_skill if p is None else learned_skill(p), seed)  # type: ignore[arg-type]
            for name, p in policies.items()}


def results_json(results: dict[str, list[TrialResult]]) -> dict[str, list[dict[str, object]]]:
    return {k: [asdict(r) for r in v] for k, v in results.items()}
