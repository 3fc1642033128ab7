"""The replay tests reuse the data tests' fake rigs and recorded episodes."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1] / "data"))

import pytest
from data_rigs import record_fake_episodes


@pytest.fixture
def episode(tmp_path: Path) -> Path:
    """One 60-step episode of the fake rig (sine policy, F/T at 50 Hz)."""
    return record_fake_episodes(tmp_path / "runs", n_episodes=1, n_steps=60)[0]
