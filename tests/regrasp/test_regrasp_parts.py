"""Seed 000's regrasp pipeline parts: the sensor vector, the size from the grasp, PCA, the networks,
SGD, the preprocessing and the policy files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import HandState, Observation
from handsdk.layouts import load_layout
from handsdk.regrasp.dataset import Samples, Scaling, preprocess
from handsdk.regrasp.features import N_SENSORS, fingertip_skin_sensors, observation_vector, sensor_vector
from handsdk.regrasp.networks import TABLE_I, StackedAutoencoder, encoder_widths
from handsdk.regrasp.pca import Pca
from handsdk.regrasp.policy import InputSpec, RegraspPolicy
from handsdk.regrasp.size import GraspSizeEstimator, size_code
from handsdk.regrasp.training import CONTROLLER_PAPER, SgdSchedule, train_autoencoder, train_controller


def test_the_skin_part_of_the_vector_is_the_two_fingertips_36_sensors_each() -> None:
    layout = load_layout("twendy_one_skin_241")
    rows = fingertip_skin_sensors()
    cells = layout.cells[list(rows)]
    assert len(rows) == 72 and len(set(rows)) == 72
    # index fingertip: atlas block rows 0-5, cols 0-5; thumb fingertip: cols 21-26
    assert np.all(cells[:36, 1] <= 5) and np.all((cells[36:, 1] >= 21) & (cells[36:, 1] <= 26))
    assert np.all(cells[:, 0] <= 5)


def test_sensor_vector_is_seed_000s_93_values_in_order() -> None:
    motors = np.arange(13.0)
    springs = np.arange(6.0) * 10
    wrench = np.arange(12.0).reshape(2, 6) + 100
    skin = np.arange(241.0) + 1000
    v = sensor_vector(motors, springs, wrench, skin)
    assert v.shape == (N_SENSORS,) == (93,)
    assert list(v[:7]) == [motors[i] for i in t1.ACTIVE_MOTORS]
    assert list(v[7:9]) == [0.0, 10.0]  # index MP1 and DIP springs
    assert list(v[9:21]) == list(wrench.ravel())
    assert list(v[21:]) == [1000.0 + r for r in fingertip_skin_sensors()]


def test_an_observation_without_springs_or_skin_is_refused() -> None:
    hand = HandState(0.0, "hand", np.zeros(13), np.zeros(13))
    with pytest.raises(ConfigurationError, match="spring"):
        observation_vector(Observation(0.0, hand))
    sprung = HandState(0.0, "hand", np.zeros(13), np.zeros(13), spring_displacements=np.zeros(6))
    with pytest.raises(ConfigurationError, match="missing"):
        observation_vector(Observation(0.0, sprung))


@pytest.fixture(scope="module")
def estimator() -> GraspSizeEstimator:
    return GraspSizeEstimator()


def test_the_grasp_size_grows_as_the_pinch_opens(estimator: GraspSizeEstimator) -> None:
    q = t1.HOME.copy()
    mp1, cm2 = t1.MOTOR_NAMES.index("index_mp1"), t1.MOTOR_NAMES.index("thumb_cm2")
    sizes = []
    for opening in (0.0, 0.1, 0.2):
        qq = q.copy()
        qq[mp1] -= opening
        qq[cm2] -= opening
        sizes.append(estimator.diameter(qq, np.zeros(6)))
    assert sizes[0] < sizes[1] < sizes[2]


def test_a_spring_displacement_moves_the_fingertip_as_a_joint_angle_does(estimator: GraspSizeEstimator) -> None:
    q = t1.HOME.copy()
    springs = np.zeros(6)
    springs[t1.SPRING_JOINTS.index("index_mp1")] = 0.1  # the joint lags its motor by 0.1 rad
    lagged = q.copy()
    lagged[t1.MOTOR_NAMES.index("index_mp1")] -= 0.1
    a = estimator.pad_centres(q, springs)["index"]
    b = estimator.pad_centres(lagged, np.zeros(6))["index"]
    assert np.allclose(a, b, atol=1e-9)


def test_size_reading_needs_a_twendy_reading(estimator: GraspSizeEstimator) -> None:
    with pytest.raises(ConfigurationError):
        estimator.from_state(HandState(0.0, "hand", np.zeros(16), np.zeros(16)))
    assert size_code(0.02) == pytest.approx(-0.8) and size_code(0.06) == pytest.approx(0.8)


@settings(max_examples=30, deadline=None)
@given(arrays(np.float64, (12, 5), elements=st.floats(-1e3, 1e3)))
def test_scaling_maps_onto_minus_one_one_and_back(values: np.ndarray) -> None:
    s = Scaling.fit(values)
    scaled = s.apply(values)
    assert np.all(scaled >= -1 - 1e-9) and np.all(scaled <= 1 + 1e-9)
    varying = s.high > s.low
    assert np.allclose(s.invert(scaled)[:, varying], values[:, varying], rtol=1e-9, atol=1e-6)


def test_pca_components_are_orthonormal_and_all_of_them_reconstruct() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(50, 6)) @ rng.normal(size=(6, 6))
    full = Pca.fit(x, 6)
    assert np.allclose(full.components @ full.components.T, np.eye(6), atol=1e-9)
    assert np.allclose(full.transform(x) @ full.components + full.mean, x)
    with pytest.raises(ConfigurationError):
        Pca.fit(x, 7)


def test_every_table_i_structure_is_built_and_encodes_to_its_feature_count() -> None:
    for n, structure in TABLE_I.items():
        sae = StackedAutoencoder(93, n)
        assert sae.widths == (93, *encoder_widths(n)) and sae.widths[-1] == n
        assert max(structure) == max(sae.widths[1:])
        x = torch.zeros(3, 93)
        assert sae.encode(x).shape == (3, n) and sae(x).shape == (3, 93)
    with pytest.raises(ConfigurationError):
        encoder_widths(7)


def test_the_momentum_rises_from_half_to_point_nine_at_epoch_2000() -> None:
    s = CONTROLLER_PAPER
    assert s.momentum(0) == 0.5 and s.momentum(1000) == pytest.approx(0.7) and s.momentum(5000) == 0.9
    short = s.shortened(1000)
    assert short.epochs == 1000 and short.momentum_epochs == 200 and short.lr == s.lr
    with pytest.raises(ConfigurationError):
        SgdSchedule(epochs=0, lr=0.1)


def test_the_controller_learns_a_mapping() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, (300, 4))
    y = np.tanh(x @ rng.normal(size=(4, 2)))
    _, history = train_controller(x, y, SgdSchedule(epochs=60, lr=0.05, l2=1e-4))
    assert history[-1] < 0.2 * history[0]


def test_the_autoencoder_reconstructs_better_after_training() -> None:
    rng = np.random.default_rng(0)
    x = np.tanh(rng.normal(size=(200, 3)) @ rng.normal(size=(3, 93)) * 0.5)
    _, history = train_autoencoder(x, 90, SgdSchedule(epochs=5, lr=0.05), SgdSchedule(epochs=40, lr=0.1))
    assert history[-1] < 0.5 * history[0]


def _samples(sensors: np.ndarray, trial: np.ndarray) -> Samples:
    n = len(sensors)
    return Samples(sensors, np.zeros(n), np.zeros(n), np.zeros((n, 7)), trial, np.zeros(n))


def test_preprocessing_cuts_weak_and_repeated_steps() -> None:
    sensors = np.zeros((6, 93))
    sensors[:, 9 + 2] = [0.0, 2.0, 2.0, 2.0, 3.0, 3.0]  # index F/T fz: the first step carries no force
    sensors[:, 0] = [0.0, 0.0, 0.0, 1.0, 2.0, 2.0]  # steps 2 and 5 repeat the one before
    sensors[0, 1] = 1.0  # a second column for the scaling
    trial = np.zeros(6, dtype=int)
    kept = preprocess(_samples(sensors, trial), Scaling.fit(sensors), np.random.default_rng(0), keep_fraction=1.0)
    assert list(kept.sensors[:, 0]) == [0.0, 1.0, 2.0]


@pytest.mark.parametrize("inputs", [InputSpec(), InputSpec(tactile=False, shape=True),
                                    InputSpec(features="sae", n_features=5, size=False),
                                    InputSpec(features="pca", n_features=8)])
def test_a_policy_file_gives_back_the_same_targets(tmp_path: Path, inputs: InputSpec) -> None:
    rng = np.random.default_rng(1)
    sensors = rng.normal(size=(40, 93))
    scaling, targets = Scaling.fit(sensors), Scaling.fit(rng.normal(size=(40, 7)))
    encoder: StackedAutoencoder | Pca | None = None
    if inputs.features == "sae":
        encoder = StackedAutoencoder(93, inputs.n_features)
    elif inputs.features == "pca":
        encoder = Pca.fit(scaling.apply(sensors), inputs.n_features)
    n_in = RegraspPolicy(inputs, scaling, targets, None, encoder).features(  # type: ignore[arg-type]
        scaling.apply(sensors[:1]), [0.0], [0.0]).shape[1]
    from handsdk.regrasp.networks import FeedforwardController

    policy = RegraspPolicy(inputs, scaling, targets, FeedforwardController(n_in, 7), encoder, {"variant": "x"})
    policy.save(tmp_path / "p")
    loaded = RegraspPolicy.load(tmp_path / "p")
    assert loaded.inputs == inputs and loaded.card["variant"] == "x"
    assert np.allclose(loaded.next_targets(sensors[3], 0.2, 0.8), policy.next_targets(sensors[3], 0.2, 0.8))


def test_a_card_of_another_format_is_refused(tmp_path: Path) -> None:
    (tmp_path / "p.safetensors").write_bytes(b"")
    (tmp_path / "p.json").write_text(json.dumps({"format": "handsdk-controller/1"}))
    with pytest.raises(ConfigurationError, match="not a"):
        RegraspPolicy.load(tmp_path / "p")
    with pytest.raises(ConfigurationError, match="needs"):
        RegraspPolicy.load(tmp_path / "missing")
    with pytest.raises(ConfigurationError):
        InputSpec(features="sae", tactile=False)
