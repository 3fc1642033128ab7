"""Seed 000's pipeline end to end at the smallest scale: a glove demonstration recorded in the
standard format, read back as samples with the size from its grasp, and the CLI's steps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handsdk.cli import main
from handsdk.data.episode import Episode, episode_paths
from handsdk.regrasp.dataset import STEP_PERIOD, load_demonstrations
from handsdk.regrasp.demonstrations import gather
from handsdk.regrasp.features import N_SENSORS
from handsdk.skills.regrasp import WEIGHTS


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("demos")
    report = gather(out, 1, objects=(("sphere", 0.04),), seed=3)
    assert report.trials == 1
    return out


def test_a_glove_demonstration_is_a_standard_episode_with_its_outcome(demos: Path) -> None:
    (path,) = episode_paths(demos, include_partial=False)
    episode = Episode.open(path)
    assert {"hand", "tactile/skin", "force_torque/index", "force_torque/thumb", "stage"} <= set(episode.streams)
    assert episode.attrs["controller"] == "glove_teleoperation"
    assert "success" in episode.outcome and "turn_end_deg" in episode.outcome
    offset = np.asarray(episode.attrs["stage_offset"], dtype=float)
    assert np.all(np.abs(offset[:2]) <= 0.005) and np.any(offset != 0.0)


def test_demonstrations_become_time_steps_with_the_size_read_from_the_grasp(demos: Path) -> None:
    samples = load_demonstrations(demos, successes_only=False)
    episode = Episode.open(episode_paths(demos, include_partial=False)[0])
    assert samples.sensors.shape[1] == N_SENSORS and samples.targets.shape[1] == 7
    assert abs(len(samples) - episode.duration / STEP_PERIOD) <= 2
    assert np.all(np.abs(samples.size - 0.0) < 0.2)  # 40 mm is code 0; the grasp reads within 5 mm
    assert np.all(samples.true_size == 0.04)


def test_the_cli_prints_the_size_table_and_evaluates_the_shipped_network(demos: Path,
                                                                        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["regrasp", "size", "--demos", str(demos)]) == 0
    assert "sphere 40mm" in capsys.readouterr().out
    assert main(["regrasp", "eval", "--policies", str(WEIGHTS.parent), "--protocol", "table2",
                 "--variants", WEIGHTS.name, "--trials", "1"]) == 0
    out = capsys.readouterr().out
    assert "Table II" in out and "/1" in out
