"""Rigs built from the in-memory fakes, on a stepped clock, for the data and replay tests."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from data_rigs import fake_rig, record_fake_episodes


@pytest.fixture
def rig():  # type: ignore[no-untyped-def]
    with fake_rig() as r:
        yield r


@pytest.fixture
def recorded(tmp_path: Path) -> Iterator[Path]:
    """A folder with three short episodes (two twist, one push)."""
    record_fake_episodes(tmp_path / "runs", n_episodes=3, n_steps=60)
    yield tmp_path / "runs"
