"""Interpolation control's episodes from an earlier evaluation, reused as the baseline.

The goal's measure (:func:`handsdk.evaluation.report.hard_summary`: success where interpolation
control fails) needs interpolation's trial at every offset a controller ran from. Those
episodes are the same from one candidate network to the next, so ``handsdk eval --baseline-from
RUN`` takes them from an earlier run's ``outcomes.jsonl`` instead of running them again: a
screen of one candidate then runs half the episodes.

A trial is reused only where the earlier run ran that very trial: the same protocol, object,
task and trial seed, the same offset, the same postures (their digest, which every episode
records) and the same simulated encoder error. Anything else is an error before any episode
runs, as a baseline from other offsets or postures would count the wrong trials.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

from handsdk.evaluation.trials import BASELINE, TaskSpec, Trial, task_label
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.tasks import ENCODER_ERROR, Outcome

OUTCOMES = "outcomes.jsonl"  # what handsdk eval writes under --out, one episode per line


def load_baseline(run: str | Path) -> list[Outcome]:
    """Interpolation control's outcomes in ``run`` (a ``handsdk eval --out`` folder, or its
    ``outcomes.jsonl``).

    Raises:
        ConfigurationError: no such file, a line that is not an outcome, or no interpolation
            episodes in it (a run with ``--no-baseline``).
    """
    path = Path(run)
    path = path / OUTCOMES if path.is_dir() else path
    if not path.is_file():
        raise ConfigurationError(f"{run}: no {OUTCOMES} (the --out folder of an earlier handsdk eval)")
    outcomes = []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        try:
            record = json.loads(line)
            if record.get("controller") == BASELINE:
                outcomes.append(Outcome.from_record(record))
        except (json.JSONDecodeError, AttributeError, KeyError, TypeError) as err:
            raise ConfigurationError(f"{path}:{number}: not an episode's outcome ({err})") from err
    if not outcomes:
        raise ConfigurationError(f"{path}: no {BASELINE} episodes (was it run with --no-baseline?)")
    return outcomes


def reuse_baseline(trials: Sequence[Trial], baseline: Sequence[Outcome],
                   digests: Mapping[tuple[str, TaskSpec], str], encoder_error: float = 0.0) -> dict[Trial, Outcome]:
    """The earlier outcome of each of interpolation's planned ``trials``.

    Args:
        trials: interpolation control's trials, as :func:`handsdk.evaluation.protocols.plan`
            makes them.
        baseline: from :func:`load_baseline`.
        digests: the postures' :meth:`~handsdk.skills.postures.Postures.digest` by (object, task)
            this evaluation runs on.
        encoder_error: the simulated joints' error this evaluation runs with (rad).

    Raises:
        ConfigurationError: a trial the baseline did not run, or ran on other postures or
            another encoder error; it names the first and what to change.
    """
    ran = {_key(o.extra.get("protocol"), o.extra.get("object"), o.extra.get("task"), o.extra.get("seed"), o.offset): o
           for o in baseline}
    reused: dict[Trial, Outcome] = {}
    missing: list[Trial] = []
    elsewhere: list[Trial] = []
    other_world: list[tuple[Trial, float]] = []  # with the error the baseline ran it at
    for trial in trials:
        earlier = ran.get(_key(trial.protocol, trial.object, trial.task, trial.seed, trial.offset))
        if earlier is None:
            missing.append(trial)
        elif earlier.extra.get("postures") != digests[trial.object, trial.task]:
            elsewhere.append(trial)
        elif earlier.extra.get(ENCODER_ERROR, 0.0) != encoder_error:
            other_world.append((trial, earlier.extra.get(ENCODER_ERROR, 0.0)))
        else:
            reused[trial] = earlier
    if missing:
        raise ConfigurationError(
            f"the baseline lacks {len(missing)} of interpolation's {len(trials)} trials (first: {_name(missing[0])});"
            " run it with the same --objects, --tasks, --trials, --seed, --half-width, --centre-mm, --grid and"
            " --sweep, or evaluate without --baseline-from")
    if elsewhere:
        raise ConfigurationError(
            f"the baseline ran {len(elsewhere)} of interpolation's {len(trials)} trials on other postures"
            f" (first: {_name(elsewhere[0])}), or before episodes recorded their postures;"
            " give both runs the same --postures, or evaluate without --baseline-from")
    if other_world:
        raise ConfigurationError(
            f"the baseline ran {len(other_world)} of interpolation's {len(trials)} trials with another"
            f" --encoder-error (first: {_name(other_world[0][0])}, at {other_world[0][1]} rad"
            f" against {encoder_error}); give both runs the same --encoder-error, or evaluate without --baseline-from")
    return reused


def _key(protocol: object, obj: object, task: object, seed: object, offset: Sequence[float]) -> tuple[object, ...]:
    """What names one trial. The offset is part of it: the grid runs the same trial seeds at
    every position. Rounded to the micrometre, so that an offset read back from JSON matches."""
    return protocol, obj, task, seed, tuple(round(float(x) * 1e6) for x in offset)


def _name(trial: Trial) -> str:
    x, y, _ = trial.offset
    return (f"{trial.protocol} {trial.object} {task_label(trial.task)} at ({x * 1e3:+.2f}, {y * 1e3:+.2f}) mm,"
            f" trial seed {trial.seed}")
