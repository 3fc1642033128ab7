"""``handsdk pull metrics`` reads every shipped seed-004 model and its card."""

from __future__ import annotations

import pytest

from handsdk.cli import main


def test_pull_metrics_prints_every_shipped_model(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["pull", "metrics"]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = [line.split(":")[0] for line in lines]
    assert names == ["roll_forward", "pull_forward", "roll_thresholds", "pull_thresholds", "roll_svm", "pull_svm"]
    assert all("metrics {" in line for line in lines)  # none missing or unreadable
