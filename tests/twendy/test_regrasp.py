"""Seed 000's regrasp by interpolation on the simulated TWENDY-ONE, and its demo."""

import numpy as np
import pytest

from handsdk.demo_twendy import run_twendy_demo
from handsdk.hands import twendy_one as t1
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks.twendy_regrasp import interpolation, regrasp_postures, regrasp_rig, run_regrasp_trial


@pytest.fixture(scope="module")
def sphere40():
    postures = regrasp_postures("sphere", 0.04)
    rig = regrasp_rig(ObjectConfig(shape="sphere", size=0.04, mass=0.02))
    rig.connect()
    yield rig, postures
    rig.close()


def test_the_postures_pinch_from_below_then_from_the_side():
    p = regrasp_postures("sphere", 0.04)
    assert np.all(p.start >= t1.twendy_one_spec().lower) and np.all(p.goal <= t1.twendy_one_spec().upper)
    moved = np.abs(p.goal - p.start)
    assert moved[list(t1.ACTIVE_MOTORS)].max() > 0.5 and moved[[3, 4, 5, 6, 7, 8]].max() == 0


def test_centred_interpolation_turns_the_fingertips_and_holds_the_sphere(sphere40):
    rig, postures = sphere40
    springs, forces, skin = [], [], []

    def sense(r, k):
        springs.append(r.hand.read().spring_displacements)
        forces.append([np.linalg.norm(r.force_torque[f].read().force) for f in ("index", "thumb")])
        skin.append(r.tactile["skin"].read().counts[:, 2].sum())

    outcome = run_regrasp_trial(rig, postures, (0.0, 0.0, 0.0), interpolation, on_step=sense)
    assert outcome.turn_start_deg < 20 and outcome.turn_end_deg > 70
    assert outcome.held and outcome.success
    assert np.max(np.abs(springs)) > 0.02  # the pinch loads the index springs
    assert np.min(np.max(forces, axis=0)) > 0.2  # both fingertip F/T sensors feel the pinch, N
    assert np.max(skin) > 10  # and the skin does, counts


def test_interpolation_fails_from_an_off_centre_grasp(sphere40):
    """It reads no sensor: the seeds' baseline fails from off-centre starts (seed 000 Sec. I)."""
    rig, postures = sphere40
    outcome = run_regrasp_trial(rig, postures, (0.005, 0.0, 0.0), interpolation)
    assert not outcome.success


def test_the_demo_prints_a_row_per_object_and_draws_the_skin(tmp_path, capsys):
    rows = run_twendy_demo(tmp_path, objects=[("sphere", 0.04)], offsets=[(0.0, 0.0, 0.0)])
    assert len(rows) == 1 and rows[0][0].success
    assert "sphere 40mm" in capsys.readouterr().out
    assert (tmp_path / "twendy_regrasp.png").stat().st_size > 1000
