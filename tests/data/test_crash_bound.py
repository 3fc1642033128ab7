"""The crash bound is hard: a SIGKILL at any moment loses at most ``flush_every_s`` of recording,
in episode time on a simulated rig and in wall time on a real-time (hardware) one."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.data import Episode
from handsdk.data.writer import EpisodeWriter, StreamLayout

HERE = Path(__file__).parent
ROOT = HERE.parents[1]
FLUSH_EVERY = 1.0

CHILD = textwrap.dedent(
    """
    import sys
    sys.path[:0] = [{here!r}, {root!r}]
    from data_rigs import fake_rig, sine_policy
    from handsdk.config import seed_rig_config
    from handsdk.data import Recorder
    from handsdk.rig import Rig
    with {rig} as rig, Recorder(rig, sys.argv[1], progress=False, flush_every_s={flush}) as rec:
        with rec.episode(task="push") as ep:
            policy = sine_policy()
            while True:                       # until killed
                obs = rig.observe()
                k = ep.record(obs, rig.hand.command(policy(obs)))
                print(k, repr(obs.time), flush=True)
                rig.tick()
    """
)


RIGS = {
    "fake-sim-time": "fake_rig(with_camera=True)",  # a stepped clock, as fast as the CPU goes
    "fake-wall-clock": "fake_rig(with_camera=True, wall_clock=True)",  # hardware's real-time timebase
    "mujoco": "Rig.from_config(seed_rig_config())",  # the seeds' sim rig
}


def record_and_kill(out: Path, rig: str, kill_after_lines: int) -> tuple[list[float], Path, Episode]:
    """Run a recording child, read its file while it writes, SIGKILL it once it has printed
    ``kill_after_lines`` steps plus a random fraction of a step's time; return the step times it
    reported as recorded, the file, and what the read while it was alive gave."""
    script = out / "child.py"
    script.write_text(CHILD.format(here=str(HERE), root=str(ROOT), rig=RIGS[rig], flush=FLUSH_EVERY))
    child = subprocess.Popen([sys.executable, str(script), str(out / "runs")], stdout=subprocess.PIPE, text=True)
    assert child.stdout is not None
    times: list[float] = []
    try:
        for line in child.stdout:
            times.append(float(line.split()[1]))
            if len(times) >= kill_after_lines:
                break
        partial = out / "runs" / "episode_000000.partial.h5"
        live = Episode.open(partial)
        threading.Event().wait(random.Random(kill_after_lines).uniform(0.0, 0.01))
        os.kill(child.pid, signal.SIGKILL)
        times += [float(line.split()[1]) for line in child.stdout.read().splitlines() if line.count(" ") == 1]
    finally:
        child.kill()
        child.wait(timeout=30)
    assert child.returncode == -signal.SIGKILL
    return times, partial, live


@pytest.mark.timeout(300)
@pytest.mark.parametrize(("rig", "seed"), [(rig, seed) for rig in RIGS for seed in range(3 if "fake" in rig else 1)])
def test_sigkill_at_a_random_moment_loses_at_most_the_bound(tmp_path: Path, rig: str, seed: int) -> None:
    kill_after = random.Random(f"{rig}{seed}").randrange(120, 420)
    recorded, partial, live = record_and_kill(tmp_path, rig, kill_after)
    assert live.writer_alive is True and live.state.startswith("still recording (writer pid")
    episode = Episode.open(partial)
    assert len(live.steps) <= len(episode.steps)
    n = len(episode.steps)
    assert episode.writer_alive is False and 0 < n <= len(recorded)
    np.testing.assert_array_equal(episode.steps.time, recorded[:n])  # what is there is what was recorded
    lost = recorded[n:]
    if lost:  # every step lost was recorded within the bound of the last one recorded
        assert recorded[-1] - lost[0] < FLUSH_EVERY
    assert len(lost) * 0.01 <= FLUSH_EVERY + 1e-9  # at 100 Hz: at most 100 steps


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    steps=st.lists(st.tuples(st.floats(0.001, 0.3), st.floats(0.0, 0.4)), min_size=1, max_size=200),
    flush_every=st.sampled_from([0.05, 0.2, 1.0]),
)
def test_after_every_step_all_older_than_the_bound_is_on_disk(
    tmp_path_factory: pytest.TempPathFactory, steps: list[tuple[float, float]], flush_every: float
) -> None:
    """Irregular steps and stalls (episode time and wall time each jump at random): whenever a
    step has been appended, each step not yet durable is younger than the bound, by both."""
    wall = _Clock()
    path = tmp_path_factory.mktemp("bound") / "episode_000000.h5"
    stream = StreamLayout({"counts": np.zeros((24, 3))}, compress=True)
    writer = EpisodeWriter(path, {}, {"tactile/index": stream}, (16,), flush_every_s=flush_every,
                           wall_clock=wall, step_period_s=0.01)
    t, times, walls = 0.0, [], []
    for dt, stall in steps:
        t += dt
        wall.t += dt * 0.5 + stall
        row = writer.append_sample("tactile/index", t, {"counts": np.full((24, 3), t)})
        writer.append_step(t, np.zeros(16), t, {"tactile/index": row})
        times.append(t)
        walls.append(wall.t)
        held = slice(writer.durable_steps, None)
        assert all(times[-1] - s < flush_every for s in times[held])
        assert all(walls[-1] - s < flush_every for s in walls[held])
    writer.close()
