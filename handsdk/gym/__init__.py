"""Gymnasium environments of the rig and its tasks (``pip install 'handsdk[gym]'``).

Importing this package registers one environment per task (:data:`TASK_ENVS`)::

    import gymnasium
    import handsdk.gym  # registers handsdk/Twist-v0, handsdk/Push-v0, handsdk/Translate-v0

    env = gymnasium.make("handsdk/Twist-v0", object="sphere_40")
    envs = gymnasium.make_vec("handsdk/Push-v0", num_envs=4, vectorization_mode="async")

A later skill's task registers the same way: :func:`register_task` with a name and the
keyword arguments of its environment's entry point. What an episode, an action, a reward and an
end are: :mod:`handsdk.gym.env`; the observations: :mod:`handsdk.gym.spaces`.
"""

from __future__ import annotations

from typing import Any

from handsdk.extras import missing_extra

try:
    import gymnasium
except ModuleNotFoundError as err:
    raise missing_extra("gymnasium", "the gym environments") from err

from handsdk.gym.env import HandEnv, PinchEnv
from handsdk.gym.spaces import observation_of, observation_space

NAMESPACE = "handsdk"
VERSION = 0
PINCH_ENTRY_POINT = "handsdk.gym.env:PinchEnv"

# environment name -> the keyword arguments its entry point is made with
TASK_ENVS: dict[str, dict[str, Any]] = {
    "Twist": {"task": "twist"},  # seed 002: the object from the top of the index fingertip to its side
    "Push": {"task": "push"},  # seed 002: from the top of both fingertips to their bottom
    "Translate": {"task": "translate"},  # seed 001: sideways across both pads
}


def env_id(name: str) -> str:
    """``"Twist"`` -> ``"handsdk/Twist-v0"``."""
    return f"{NAMESPACE}/{name}-v{VERSION}"


def register_task(name: str, entry_point: str = PINCH_ENTRY_POINT, **kwargs: Any) -> str:
    """Register ``handsdk/<name>-v0`` (made by ``entry_point`` with ``kwargs``, which
    ``gymnasium.make`` may override); returns its id. Registering an id again replaces it."""
    ident = env_id(name)
    gymnasium.register(id=ident, entry_point=entry_point, kwargs=kwargs, disable_env_checker=False)
    return ident


ENV_IDS = tuple(register_task(name, **kwargs) for name, kwargs in TASK_ENVS.items())

__all__ = ["ENV_IDS", "TASK_ENVS", "HandEnv", "PinchEnv", "env_id", "observation_of", "observation_space",
           "register_task"]
