"""The forward model, the threshold evaluator and the SVM on data whose answer is known, and
their files (safetensors + JSON card) round trip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.pull.forward_model import ForwardModel, motor_range, subsample, train_forward_model
from handsdk.pull.stability import ThresholdEvaluator, detection_lead, fit_thresholds
from handsdk.pull.svm import Samples, SvmEvaluator, backward_elimination, fit_svm
from handsdk.pull.weights import PullCard, load_arrays

torch.set_num_threads(1)  # small networks: threads only contend
RNG = np.random.default_rng(0)
GAIN = RNG.normal(0.0, 1.0, (14, 7))


def _series(n: int, length: int = 80) -> list[tuple[np.ndarray, np.ndarray]]:
    """Touch that follows the motion: h(t+1) = h(t) + GAIN (theta(t+1) - theta(t))."""
    lo, hi = motor_range()
    out = []
    for _ in range(n):
        a, b = RNG.uniform(lo + 0.3 * (hi - lo), lo + 0.7 * (hi - lo), (2, 7))
        q = a + (b - a) * np.linspace(0, 1, length)[:, None]
        h0 = RNG.normal(0, 0.2, 14)
        out.append((q, h0 + (q - q[0]) @ GAIN.T))
    return out


def test_forward_model_learns_a_known_touch_response_and_round_trips(tmp_path: Path) -> None:
    train, test = _series(40), _series(3)
    model = train_forward_model(train, epochs=20)
    scale = model.scaling
    errors = []
    for q, h in test:
        keep = subsample(q, scale)
        predicted = model.rollout(q[keep], h[keep[0]])
        errors.append(np.abs(scale.touch(predicted) - scale.touch(h[keep])).mean())
    naive = np.mean([np.abs(scale.touch(h) - scale.touch(h[0])).mean() for _, h in test])
    assert np.mean(errors) < 0.25 * naive  # the recurrent prediction tracks the touch state
    model.save(tmp_path / "fm", PullCard(kind="forward_model", task="roll"))
    loaded, card = ForwardModel.load(tmp_path / "fm")
    q, h = test[0]
    np.testing.assert_allclose(loaded.predict(q[:5], q[1:6], h[:5]), model.predict(q[:5], q[1:6], h[:5]), atol=1e-6)
    assert card.kind == "forward_model" and card.settings["hidden"] == model.net.hidden
    with pytest.raises(ConfigurationError, match="not a svm|holds a forward_model"):
        load_arrays(tmp_path / "fm", "svm")
    with pytest.raises(ConfigurationError, match="no seed-004 model"):
        ForwardModel.load(tmp_path / "missing")


def test_subsampling_keeps_states_008_apart() -> None:
    q, _ = _series(1, 400)[0]
    model_scale = train_forward_model(_series(2), epochs=1).scaling
    keep = subsample(q, model_scale)
    gaps = np.linalg.norm(np.diff(model_scale.motors(q[keep]), axis=0), axis=1)
    assert keep[0] == 0 and np.all(gaps >= 0.008) and len(keep) < len(q)


def _drop_series(drop: int | None, length: int = 60) -> tuple[np.ndarray, int]:
    """Features (angle, |F| index, |F| thumb): opposed 2 N forces that collapse at ``drop``."""
    f = np.column_stack([np.full(length, 170.0) + RNG.normal(0, 2, length), np.full(length, 2.0), np.full(length, 2.0)])
    if drop is not None:
        f[drop - 2:, 1:] = np.linspace(1.0, 0.05, length - drop + 2)[:, None]
        f[drop - 2:, 0] = 60.0
    return f, -1 if drop is None else drop


def test_threshold_evaluator_flags_drops_in_time_and_spares_successes(tmp_path: Path) -> None:
    series = [_drop_series(None) for _ in range(10)] + [_drop_series(int(d)) for d in RNG.integers(20, 50, 10)]
    evaluator, right = fit_thresholds(series)
    assert right == 20
    for features, drop in series:
        lead = detection_lead(evaluator.unstable_features(features), drop)
        assert (lead is None) if drop < 0 else (lead is not None and 0 <= lead <= 4)
    evaluator.save(tmp_path / "th", PullCard(kind="thresholds", task="pull"))
    loaded, _ = ThresholdEvaluator.load(tmp_path / "th")
    np.testing.assert_array_equal(loaded.thresholds, evaluator.thresholds)
    np.testing.assert_array_equal(loaded.unstable_above, evaluator.unstable_above)


def _svm_samples(n: int = 300) -> Samples:
    x = RNG.uniform(0, 1, (n, 6))
    stable = (x[:, 0] - 0.5) ** 2 + (x[:, 3] - 0.5) ** 2 < 0.1  # only features 0 and 3 matter
    return Samples(x, stable, np.full(n, 0.03), np.arange(n) // 3)


def test_svm_arrays_reproduce_scikit_learn_and_round_trip(tmp_path: Path) -> None:
    from sklearn.svm import SVC

    samples = _svm_samples()
    svm = fit_svm(samples, [0, 3])
    x = (samples.features[:, [0, 3]] - svm.lo) / svm.span
    reference = SVC(kernel="rbf", C=10.0, gamma="scale").fit(x, samples.stable)
    expected = reference.decision_function(x) * (1 if reference.classes_[1] else -1)
    np.testing.assert_allclose(svm.decision(samples.features), expected, atol=1e-8)
    assert np.mean(svm.stable_features(samples.features) == samples.stable) > 0.95
    svm.save(tmp_path / "svm", PullCard(kind="svm", task="roll"))
    loaded, card = SvmEvaluator.load(tmp_path / "svm")
    np.testing.assert_allclose(loaded.decision(samples.features), svm.decision(samples.features))
    assert card.settings["features"] == svm.feature_names


def test_backward_elimination_keeps_the_informative_features_last() -> None:
    elimination = backward_elimination(_svm_samples(240), batch_above=4, batch=2)
    assert [len(r) for r in elimination.remaining] == [6, 4, 3, 2, 1]
    assert set(elimination.ranking()[:2]) == {0, 3}
    cols, accuracy = elimination.best_of_size(2)
    assert set(cols) == {0, 3} and accuracy > 0.9
    with pytest.raises(ConfigurationError):
        elimination.best_of_size(5)
