"""One control step of a trained controller, in physical units.

:class:`ControllerPolicy` wraps a loaded network and its card's normalisation. Each call takes
one un-normalised observation (joints in rad, F/T in N and N*m, taxel forces in N, the task
parameter) and returns the next joint targets in rad, keeping an LSTM's state between calls;
:meth:`ControllerPolicy.reset` starts a new trial. Skills call it every 10 ms and send the result
through the safety layer; the policy itself commands nothing.

>>> import numpy as np
>>> from handsdk.models.registry import build
>>> from handsdk.models.card import ModelCard
>>> net = build("seed002-III")
>>> policy = ControllerPolicy(net, ModelCard.for_model("seed002-III", net))
>>> policy(np.zeros(8), np.zeros(12), np.zeros((2, 24, 3)), task=-1.0).shape
(8,)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.base import Controller, State
from handsdk.models.card import ModelCard, load_controller, shipped_path
from handsdk.models.contract import joint_part, taxels_to_grid

PRETRAINED_PREFIX = "pretrained:"  # how the command line names shipped weights


def controller_path(spec: str | Path) -> Path:
    """The stem a command-line controller names: ``pretrained:NAME`` is the shipped ``NAME``,
    anything else a saved controller's stem or file.

    Raises:
        ConfigurationError: no controller of that name ships (the message lists those that do).
    """
    name = str(spec).removeprefix(PRETRAINED_PREFIX)
    return shipped_path(name) if name != str(spec) else Path(spec)


class ControllerPolicy:
    """Normalise, predict, denormalise; the LSTM state lives here.

    Args:
        model: a trained controller (put in eval mode here).
        card: its card (normalisation statistics, input layout).
        device: where to run; the CPU is fastest for these small networks at batch size 1.
    """

    def __init__(self, model: Controller, card: ModelCard, device: str | torch.device = "cpu") -> None:
        self.model = model.to(device).eval()
        self.card = card
        self.device = torch.device(device)
        self.norm = card.normalisation
        self._joint_key = card.inputs.joint_output if self.predicts_correction else "joints"
        if self.norm.bounds(self._joint_key) is None and self.norm.bounds("joints") is not None:
            raise ConfigurationError(
                f"{card.architecture}: the card says its joint outputs are {self._joint_key} but holds"
                f" no {self._joint_key!r} normalisation")
        self._state: State = None

    @classmethod
    def from_file(cls, path: str | Path, device: str | torch.device = "cpu") -> ControllerPolicy:
        """Load ``<stem>.safetensors`` + ``<stem>.json`` (see :mod:`handsdk.models.card`)."""
        model, card = load_controller(path, device=device)
        return cls(model, card, device)

    @classmethod
    def pretrained(cls, name: str, device: str | torch.device = "cpu") -> ControllerPolicy:
        """A controller shipped in the package (``handsdk/models/weights/<name>.*``).

        Raises:
            ConfigurationError: none of that name ships (the message lists those that do).
        """
        return cls.from_file(shipped_path(name), device)

    @classmethod
    def load(cls, spec: str, device: str | torch.device = "cpu") -> ControllerPolicy:
        """``pretrained:NAME`` (shipped weights, :meth:`pretrained`) or a saved controller's stem
        or file (:meth:`from_file`), as the command line names them.

        Raises:
            ConfigurationError: nothing loadable there.
        """
        return cls.from_file(controller_path(spec), device)

    @property
    def predicts_correction(self) -> bool:
        """True when the joint outputs are corrections to posture interpolation's targets (the
        skill adds the designed motion), or to its goal (:attr:`predicts_goal_correction`); False
        when they are joint angles."""
        return self.card.inputs.joint_output in ("correction", "goal_correction")

    @property
    def predicts_goal_correction(self) -> bool:
        """True when the joint outputs correct the goal posture: the skill interpolates towards
        the corrected goal, so a prediction acts in proportion to the motion's progress."""
        return self.card.inputs.joint_output == "goal_correction"

    @property
    def reads_taxels(self) -> bool:
        """True when the network takes the tactile arrays as input (seed001-IV does not)."""
        return "tactile" in self.card.inputs.keys

    @property
    def is_recurrent(self) -> bool:
        return self.model.is_recurrent

    def reset(self) -> None:
        """Forget the recurrent state: the next call starts a new trial."""
        self._state = None

    def inputs(
        self, joints: npt.ArrayLike, wrench: npt.ArrayLike, taxel_forces: npt.ArrayLike, task: float
    ) -> dict[str, torch.Tensor]:
        """The normalised network inputs for one observation, shaped (1, ...) or (1, 1, ...)."""
        raw = {
            "joints": np.asarray(joints, dtype=float),
            "wrench": np.asarray(wrench, dtype=float),
            "tactile": np.asarray(taxel_forces, dtype=float),
        }
        for key, shape in (("joints", (8,)), ("wrench", (12,)), ("tactile", (2, 24, 3))):
            if raw[key].shape != shape:
                raise ConfigurationError(f"policy input {key!r} has shape {raw[key].shape}, expected {shape}")
            if not np.all(np.isfinite(raw[key])):
                raise ConfigurationError(f"policy input {key!r} is not finite")
        if not np.isfinite(task):
            raise ConfigurationError(f"task parameter {task!r} is not finite")
        values: dict[str, np.ndarray] = {
            "joints": self.norm.normalise("joints", raw["joints"]),
            "wrench": self.norm.normalise("wrench", raw["wrench"]),
            "tactile": taxels_to_grid(self.norm.normalise("tactile", raw["tactile"])),
            "task": np.array([task]),
        }
        lead = (1, 1) if self.is_recurrent else (1,)
        return {
            k: torch.as_tensor(np.asarray(v, dtype=np.float32), device=self.device).reshape(*lead, *v.shape)
            for k, v in values.items()
        }

    @torch.inference_mode()
    def __call__(
        self, joints: npt.ArrayLike, wrench: npt.ArrayLike, taxel_forces: npt.ArrayLike, task: float = -1.0
    ) -> npt.NDArray[np.float64]:
        """Next joint targets.

        Args:
            joints: (8,) rad, index j0-j3 then thumb j0-j3.
            wrench: (12,) index then thumb fx fy fz (N) tx ty tz (N*m), in each sensor's frame.
            taxel_forces: (2, 24, 3) N, index then thumb, x y z per taxel in layout order.
            task: task parameter, twist -1, push +1, values between for motions between.

        Returns:
            (8,) rad, the predicted joint angles one control period ahead (or, for a controller
            that :attr:`predicts_correction`, how far they should differ from posture
            interpolation's).

        Raises:
            ConfigurationError: on a wrong shape or a non-finite value (nothing is predicted).
        """
        batch = self.inputs(joints, wrench, taxel_forces, task)
        prediction, state = self.model(batch, self._state)
        if self.is_recurrent:
            self._state = state
        joints_norm = joint_part(prediction).reshape(-1).double().cpu().numpy()
        return self.norm.denormalise(self._joint_key, joints_norm)
