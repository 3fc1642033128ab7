"""The shipped seed-004 models (``handsdk/models/weights/pull/``) assembled into a planner."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

from handsdk.pull.forward_model import ForwardModel
from handsdk.pull.planner import STEP, Planner
from handsdk.pull.stability import ThresholdEvaluator
from handsdk.pull.tasks import check_task
from handsdk.pull.weights import shipped


def load_models(task: str, folder: Path | None = None) -> tuple[ForwardModel, ThresholdEvaluator]:
    """The task's forward model and threshold evaluator, from ``folder`` (default: the package's).

    Raises:
        ConfigurationError: a model is missing or unreadable.
    """
    t = check_task(task)
    stem = (lambda name: folder / name) if folder is not None else shipped
    model, _ = ForwardModel.load(stem(f"{t}_forward"))
    evaluator, _ = ThresholdEvaluator.load(stem(f"{t}_thresholds"))
    return model, evaluator


def load_planner(task: str, folder: Path | None = None, step: float = STEP, beam: int = 1,
                 max_steps: int = 600) -> Planner:
    """A planner over the task's forward model, keeping the states its threshold evaluator calls stable."""
    model, evaluator = load_models(task, folder)

    def stable(motors: npt.NDArray[np.float64], touch: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
        return evaluator.stable(motors, touch)

    return Planner(model, stable, step=step, beam=beam, max_steps=max_steps)
