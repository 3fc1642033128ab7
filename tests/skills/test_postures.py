"""Postures files: the contact-guarded close's force travels with them, and only when set."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from handsdk.interfaces.errors import ConfigurationError
from handsdk.skills.postures import Postures, load_postures

SHIPPED = load_postures("sphere_40")


def test_postures_without_a_grasp_force_keep_their_file_and_digest() -> None:
    assert "grasp_force_n" not in SHIPPED.to_dict()
    assert SHIPPED.grasp_force is None
    guarded = dataclasses.replace(SHIPPED, grasp_force=0.05)
    assert guarded.digest() != SHIPPED.digest()  # a baseline of the solved close is not one of the guarded
    assert dataclasses.replace(guarded, grasp_force=None).digest() == SHIPPED.digest()


@given(st.floats(1e-4, 10.0))
def test_a_grasp_force_survives_its_json(force: float) -> None:
    guarded = dataclasses.replace(SHIPPED, grasp_force=force)
    back = Postures.from_dict(json.loads(guarded.to_json()))
    assert back.grasp_force == force and back.digest() == guarded.digest()


@pytest.mark.parametrize("force", [0.0, -0.05, float("nan"), float("inf")])
def test_a_grasp_force_that_is_not_a_positive_finite_force_is_refused(force: float) -> None:
    with pytest.raises(ConfigurationError, match="grasp_force"):
        dataclasses.replace(SHIPPED, grasp_force=force)
    with pytest.raises(ConfigurationError, match="grasp_force"):
        Postures.from_dict({**SHIPPED.to_dict(), "grasp_force_n": force})


def test_starting_at_moves_the_start_and_keeps_the_goals() -> None:
    start = SHIPPED.start + 0.01
    moved = SHIPPED.starting_at(start)
    np.testing.assert_array_equal(moved.start, start)
    np.testing.assert_array_equal(moved.interpolated(1.0, 0.0), start)
    assert all(np.array_equal(moved.goals[t], SHIPPED.goals[t]) for t in SHIPPED.goals)
