"""Datasets against an independent computation from the raw HDF5 files."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.data.datasets import SequenceDataset, TransitionDataset
from handsdk.data.episode import episode_paths
from handsdk.data.normalize import Normalizer, normalizer_from_dict
from handsdk.data.preprocess import Preprocessing, distinct_states, split_by_trial, task_labels

torch.set_num_threads(1)
JOINT_COLUMNS = [0, 1, 2, 3, 12, 13, 14, 15]


def _raw(path: Path) -> dict[str, np.ndarray]:
    """The per-step quantities read with h5py and numpy only."""
    with h5py.File(path, "r") as f:
        steps = f["steps"]

        def seen(stream: str, field: str) -> np.ndarray:
            return f[f"streams/{stream}/{field}"][:][steps[f"index/{stream}"][:]]

        joints = seen("hand", "positions")[:, JOINT_COLUMNS]
        wrench = np.hstack([np.hstack([seen(f"force_torque/{s}", "force"), seen(f"force_torque/{s}", "torque")])
                            for s in ("index", "thumb")])
        tactile = np.stack([seen(f"tactile/{s}", "forces") for s in ("index", "thumb")], axis=1)
        layout = json.loads(f["streams/tactile/index"].attrs["layout"])
    return {"joints": joints, "wrench": wrench, "tactile": tactile, "cells": np.array(layout["cells"])}


def test_statistics_and_samples_match_an_independent_computation(recorded: Path) -> None:
    paths = episode_paths(recorded)
    ds = TransitionDataset(paths)
    raw = [_raw(p) for p in paths]
    joints = np.concatenate([r["joints"] for r in raw])
    low, high = joints.min(axis=0), joints.max(axis=0)
    stats = ds.normalizer.to_dict()["ranges"]
    np.testing.assert_allclose(stats["joints"]["low"], low)
    np.testing.assert_allclose(stats["joints"]["high"], high)
    tactile = np.concatenate([r["tactile"] for r in raw])
    np.testing.assert_allclose(stats["tactile"]["high"], tactile.max(axis=0))

    # sample 70 = episode 1, step 11 (59 pairs per 60-step episode)
    sample = ds[70]
    expect = 2 * (raw[1]["joints"][11] - low) / (high - low) - 1
    np.testing.assert_allclose(sample["joints"].numpy(), expect, atol=1e-6)
    np.testing.assert_allclose(sample["next_joints"].numpy(), 2 * (raw[1]["joints"][12] - low) / (high - low) - 1,
                               atol=1e-6)
    assert sample["task"].item() == 1.0  # episode 1 is a push
    row, col = raw[1]["cells"][7]
    t_low, t_high = tactile.min(axis=0), tactile.max(axis=0)
    z = 2 * (raw[1]["tactile"][11, 1, 7, 2] - t_low[1, 7, 2]) / (t_high[1, 7, 2] - t_low[1, 7, 2]) - 1
    assert sample["tactile"][1, 2, row, col].item() == pytest.approx(z, abs=1e-5)
    assert sample["tactile"][0, 0, 0, 0].item() == 0.0  # no taxel in that cell
    assert all(v.dtype == torch.float32 for v in sample.values())
    assert sample["tactile"].shape == (2, 3, 6, 5) and sample["wrench"].shape == (12,)
    assert float(ds.tensors["joints"].min()) == -1.0 and float(ds.tensors["joints"].max()) == 1.0


def test_validation_set_uses_the_training_statistics_and_they_round_trip(recorded: Path) -> None:
    paths = episode_paths(recorded)
    train, val = split_by_trial(paths, 0.4, seed=1, groups=task_labels(paths))
    tr = TransitionDataset(train)
    va = TransitionDataset(val, normalizer=tr.normalizer)
    shipped = normalizer_from_dict(json.loads(json.dumps(tr.normalizer.to_dict())))
    assert shipped == tr.normalizer and va.normalizer is tr.normalizer


def test_split_is_by_trial_and_per_task() -> None:
    trials = [f"ep{i}" for i in range(60)]
    tasks = ["twist"] * 30 + ["push"] * 30
    train, val = split_by_trial(trials, 0.4, seed=3, groups=tasks)
    assert len(train) == 36 and len(val) == 24 and not set(train) & set(val)
    assert sum(t in trials[:30] for t in val) == 12  # 12 of 30 of each task, as seed 002


def test_euclidean_subsampling_matches_a_direct_loop(recorded: Path) -> None:
    paths = episode_paths(recorded)
    full = TransitionDataset(paths)
    sub = TransitionDataset(paths, normalizer=full.normalizer,
                            preprocessing=Preprocessing(min_joint_distance=0.008))
    assert 0 < len(sub) < len(full)
    q = full.tensors["joints"].double().numpy()[:60]  # episode 0, normalised
    kept, last = [], None
    for k in range(59):
        if last is None or np.sqrt(((q[k] - last) ** 2).sum()) >= 0.008:
            kept.append(k)
            last = q[k]
    assert sub.steps[: len(kept)].tolist() == kept


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=2, max_size=40), st.floats(0.001, 0.5))
def test_kept_states_are_all_far_enough_apart_in_sequence(values: list[float], d: float) -> None:
    q = np.array(values)[:, None]
    kept = distinct_states(q, np.arange(len(values)), d)
    assert kept[0] == 0
    assert np.all(np.abs(np.diff(q[kept, 0])) >= d - 1e-12)


def test_low_force_steps_are_removed(recorded: Path) -> None:
    paths = episode_paths(recorded)
    raw = _raw(paths[0])
    resultant = np.linalg.norm(raw["wrench"][:, 0:3], axis=1) + np.linalg.norm(raw["wrench"][:, 6:9], axis=1)
    threshold = float(np.median(resultant))
    ds = TransitionDataset(paths[:1], preprocessing=Preprocessing(min_force=threshold))
    expect = [k for k in range(59) if resultant[k] >= threshold]
    assert ds.steps.tolist() == expect


def test_random_downsampling_is_seeded(recorded: Path) -> None:
    paths = episode_paths(recorded)
    a = TransitionDataset(paths, preprocessing=Preprocessing(keep_fraction=0.5, seed=4))
    b = TransitionDataset(paths, preprocessing=Preprocessing(keep_fraction=0.5, seed=4))
    assert len(a) == 90 and a.steps.tolist() == b.steps.tolist()


def test_sequences_are_padded_with_a_mask(recorded: Path) -> None:
    paths = episode_paths(recorded)
    whole = SequenceDataset(paths)
    assert len(whole) == 3
    s = whole[0]
    assert s["joints"].shape == (59, 8) and s["tactile"].shape == (59, 2, 3, 6, 5)
    assert s["mask"].sum().item() == 59 and s["trial"].item() == 0
    windows = SequenceDataset(paths, length=25, stride=25, normalizer=whole.normalizer)
    assert len(windows) == 6
    torch.testing.assert_close(windows[1]["joints"], whole[0]["joints"][25:50])
    torch.testing.assert_close(windows[1]["next_joints"][0], whole[0]["joints"][26])


def test_normalizer_is_the_inverse_of_denormalise() -> None:
    n = Normalizer.fit({"wrench": np.random.default_rng(0).normal(size=(50, 12))})
    x = np.linspace(-3, 3, 12)
    np.testing.assert_allclose(n.denormalise("wrench", n.normalise("wrench", x)), x)


def test_statistics_are_read_by_the_models_normalisation(recorded: Path) -> None:
    from handsdk.models.normalisation import Normalisation

    ds = TransitionDataset(episode_paths(recorded))
    card = Normalisation.model_validate(json.loads(json.dumps(ds.normalizer.to_dict())))
    raw = ds.arrays[0]
    for key, values in (("joints", raw.joints[5]), ("wrench", raw.wrench[5]), ("tactile", raw.tactile[5])):
        np.testing.assert_allclose(card.normalise(key, values), ds.normalizer.normalise(key, values))
    assert normalizer_from_dict(card.model_dump()) == ds.normalizer
