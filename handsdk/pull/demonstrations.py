"""Seed 004's demonstrations: glove-driven trials of the roll and the pull, successful and failed.

Seed 004 Sec. III-A: a dataglove drives the hand master-slave; "some of the failure motion
patterns are close to successful motion patterns. At other times, the motion was intentionally
not successful, like just opening the hand." The simulated operator
(:class:`handsdk.sim.glove_operator.SimulatedOperator`, seed 000's glove mapping) performs one of:

* ``nominal``: the task's motion with a human's trial-to-trial variability;
* ``close``: a near miss: the motion overshot or cut short (its goal ``CLOSE_SCALE`` of the way)
  with three times the scatter of where each joint ends;
* ``open``: intentionally unsuccessful: the index and thumb open away from the sphere.

The stage places the sphere at the centre of the start pinch or 6 mm to either side (Sec. V).
Every 10 ms step is kept as arrays (motors, the commanded motors, the 14-value touch state, the
skin sums, whether both fingertips hold the sphere); each trial's outcome is judged by ground
truth (:func:`handsdk.pull.tasks.succeeded`), and where the sphere fell, the step it began to.
Saved as one ``.npz`` (no pickles): per-step arrays concatenated, trial boundaries and a JSON
list of the trials' metadata.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Iterator, Sequence
from contextlib import ExitStack
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.glove import cyberglove_22
from handsdk.pull.tasks import START_OFFSETS, Task, check_task, held, succeeded, task_postures
from handsdk.pull.touch import read_hand
from handsdk.regrasp.features import MOTORS
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.glove_operator import OperatorVariability, SimulatedOperator
from handsdk.sim.tasks.twendy_regrasp import RegraspPostures, regrasp_rig, run_regrasp_trial
from handsdk.teleop.skill import GloveTeleoperation
from handsdk.teleop.twendy_glove import SEED000_MAPPING

MODES = ("nominal", "close", "open")
OBJECT_MASS = 0.02  # kg, as the TWENDY-ONE regrasp's objects
OPERATOR_DURATION = 3.0  # s of the operator's motion (seed 000 Sec. VI-B: "about 3 seconds")
CLOSE_SCALE = (0.55, 1.6)  # a near miss goes this fraction of the way, uniform
CLOSE_VARIABILITY = OperatorVariability(goal_jitter=0.15, duration_jitter=0.3)
OPEN_BY = 0.6  # rad the index MP1 and thumb CM1 open in an intentional failure
FALL = 0.02  # m below its start: the sphere was dropped (a sphere wedged off the fingertips is not)
STEP_ARRAYS = ("motors", "commanded", "touch", "skin", "held", "object")


@dataclass(frozen=True)
class TrialInfo:
    task: str
    size: float
    offset: tuple[float, float, float]
    mode: str
    seed: int
    success: bool
    drop_step: int  # first step of the sphere's fall (:func:`drop_step`); -1: never


@dataclass(frozen=True)
class Trial:
    info: TrialInfo
    motors: np.ndarray  # (T, 7) rad, measured
    commanded: np.ndarray  # (T, 7) rad, sent
    touch: np.ndarray  # (T, 14)
    skin: np.ndarray  # (T, 2) summed counts, index then thumb
    held: np.ndarray  # (T,) bool
    object: np.ndarray  # (T, 3) m, world (ground truth, for judging only)


def operator_goal(mode: str, postures: RegraspPostures, rng: np.random.Generator) -> np.ndarray:
    """Where the operator means the motion to end (13,) rad, for one trial of ``mode``."""
    if mode == "nominal":
        return postures.goal
    if mode == "close":
        return np.asarray(postures.start + (postures.goal - postures.start) * rng.uniform(*CLOSE_SCALE))
    if mode == "open":
        goal = postures.start.copy()
        for motor in ("index_mp1", "thumb_cm1"):
            goal[t1.MOTOR_NAMES.index(motor)] -= OPEN_BY
        return goal
    raise ConfigurationError(f"unknown demonstration mode {mode!r}; known: {', '.join(MODES)}")


def drop_step(object_height: np.ndarray, fall: float = FALL) -> int:
    """The first step from which the sphere stays ``fall`` m or more below where it started
    (it was dropped); -1 where it never falls (held, or wedged off the fingertips)."""
    below = object_height <= object_height[0] - fall if object_height.size else np.zeros(0, dtype=bool)
    if not below.size or not below[-1]:
        return -1
    above = np.flatnonzero(~below)
    return int(above[-1] + 1) if above.size else 0


def with_drop_steps(trials: Sequence[Trial]) -> list[Trial]:
    """The trials with their drop steps computed again from the recorded object heights."""
    return [dataclasses.replace(t, info=dataclasses.replace(t.info, drop_step=drop_step(t.object[:, 2])))
            for t in trials]


def run_trial(rig: Rig, task: Task, size: float, offset: tuple[float, float, float], mode: str,
              seed: int) -> Trial:
    """One glove-teleoperated trial on a TWENDY-ONE MuJoCo rig holding a sphere of ``size`` m."""
    rng = np.random.default_rng(seed)
    postures = task_postures(task, size)
    world = rig.hand.world  # type: ignore[attr-defined]
    variability = CLOSE_VARIABILITY if mode == "close" else OperatorVariability()
    operator = SimulatedOperator("glove", cyberglove_22(), rig.hand.spec, SEED000_MAPPING, postures.start,
                                 operator_goal(mode, postures, rng), OPERATOR_DURATION, clock=world,
                                 variability=variability, seed=seed)
    operator.connect()
    steps: dict[str, list[np.ndarray]] = {k: [] for k in STEP_ARRAYS}

    def teleoperation(p: RegraspPostures) -> GloveTeleoperation:
        operator.new_trial()
        return GloveTeleoperation(operator, SEED000_MAPPING, rig.hand.spec, p.start,
                                  duration=operator.delay + operator.trial_duration + 0.5)

    def record(r: Rig, k: int) -> None:
        reading = read_hand(r.observe())
        steps["motors"].append(reading.motors)
        sent = r.hand.last_sent
        steps["commanded"].append(np.asarray(sent.positions)[list(MOTORS)] if sent is not None else reading.motors)
        steps["touch"].append(reading.touch)
        steps["skin"].append(reading.skin)
        steps["held"].append(np.array(held(world)))
        steps["object"].append(world.object_position())

    try:
        run_regrasp_trial(rig, postures, offset, teleoperation, on_step=record)
    finally:
        operator.close()
    arrays = {k: np.array(v) for k, v in steps.items()}
    info = TrialInfo(task, size, offset, mode, seed, succeeded(task, world, arrays["object"][0]),
                     drop_step(arrays["object"][:, 2]))
    return Trial(info, **arrays)


def gather(task: str, sizes: Sequence[float], per_cell: int, modes: Sequence[tuple[str, float]],
           offsets: Sequence[tuple[float, float, float]] = START_OFFSETS, seed: int = 0,
           budget_s: float | None = None) -> list[Trial]:
    """``per_cell`` trials for each size and start offset, each of a mode drawn with the given
    weights ((mode, weight), ...); rounds go over every cell in turn, so a wall-clock
    ``budget_s`` cuts every cell alike."""
    names, weights = zip(*modes)
    p = np.asarray(weights, dtype=float) / np.sum(weights)
    rng = np.random.default_rng(seed)
    started = time.monotonic()
    trials: list[Trial] = []
    with ExitStack() as stack:
        rigs = {size: stack.enter_context(regrasp_rig(ObjectConfig(shape="sphere", size=size, mass=OBJECT_MASS),
                                                      seed=seed)) for size in sizes}
        for _ in range(per_cell):
            if budget_s is not None and time.monotonic() - started > budget_s:
                break
            for size in sizes:
                for offset in offsets:
                    mode = str(rng.choice(names, p=p))
                    trials.append(run_trial(rigs[size], check_task(task), size, offset, mode,
                                            int(rng.integers(2**31))))
    return trials


def save_trials(path: Path, trials: Sequence[Trial]) -> None:
    if not trials:
        raise ConfigurationError("no trials to save")
    bounds = np.cumsum([0] + [len(t.motors) for t in trials])
    arrays = {k: np.concatenate([getattr(t, k) for t in trials]) for k in STEP_ARRAYS}
    arrays["bounds"] = bounds
    arrays["meta"] = np.array(json.dumps([asdict(t.info) for t in trials]))
    np.savez_compressed(path, allow_pickle=False, **arrays)


def load_trials(path: Path) -> list[Trial]:
    """Trials saved by :func:`save_trials`.

    Raises:
        ConfigurationError: the file lacks an array of the format.
    """
    with np.load(path, allow_pickle=False) as data:
        missing = [k for k in ("bounds", "meta", *STEP_ARRAYS) if k not in data]
        if missing:
            raise ConfigurationError(f"{path} is not a seed-004 trial set: missing {missing}")
        bounds, meta = data["bounds"], json.loads(str(data["meta"]))
        arrays = {k: data[k] for k in STEP_ARRAYS}
    return [Trial(TrialInfo(**{**m, "offset": tuple(m["offset"])}),
                  **{k: v[bounds[i]:bounds[i + 1]] for k, v in arrays.items()}) for i, m in enumerate(meta)]


def summary(trials: Sequence[Trial]) -> Iterator[str]:
    """One line per (task, mode): successes over trials."""
    cells: dict[tuple[str, str], list[int]] = {}
    for t in trials:
        c = cells.setdefault((t.info.task, t.info.mode), [0, 0])
        c[0] += t.info.success
        c[1] += 1
    for (task, mode), (ok, n) in sorted(cells.items()):
        yield f"{task} {mode}: {ok}/{n} successful"
